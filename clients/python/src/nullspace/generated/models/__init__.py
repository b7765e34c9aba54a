"""Contains all the data models used in inputs/outputs"""

from .action import Action
from .active_point import ActivePoint
from .apex_cap_implicit import ApexCapImplicit
from .arm_spec import ArmSpec
from .base_body_spec import BaseBodySpec
from .base_frame import BaseFrame
from .base_mode import BaseMode
from .base_spec import BaseSpec
from .cone_implicit import ConeImplicit
from .contact import Contact
from .control_request import ControlRequest
from .coverage_spec import CoverageSpec
from .create_session import CreateSession
from .dh_row_spec import DhRowSpec
from .ee_error import EeError
from .empty import Empty
from .envelope_spec import EnvelopeSpec
from .error_body import ErrorBody
from .error_detail import ErrorDetail
from .example_info import ExampleInfo
from .example_list import ExampleList
from .frame import Frame
from .frame_clearance import FrameClearance
from .frame_clearance_link import FrameClearanceLink
from .frame_d_hat import FrameDHat
from .frame_d_hat_point import FrameDHatPoint
from .frame_obstacles import FrameObstacles
from .health import Health
from .implicits_response import ImplicitsResponse
from .implicits_response_implicits import ImplicitsResponseImplicits
from .joint_limit_frame import JointLimitFrame
from .joint_limit_spec import JointLimitSpec
from .joints_request import JointsRequest
from .link_mass_spec import LinkMassSpec
from .mass_properties_spec import MassPropertiesSpec
from .memory_figures import MemoryFigures
from .mode import Mode
from .motion_piecewise import MotionPiecewise
from .motion_static import MotionStatic
from .motion_twist import MotionTwist
from .motion_waypoints import MotionWaypoints
from .objective_spec import ObjectiveSpec
from .obstacle_body import ObstacleBody
from .obstacle_implicit import ObstacleImplicit
from .obstacle_patch import ObstaclePatch
from .obstacle_response import ObstacleResponse
from .obstacle_spec import ObstacleSpec
from .obstacle_summary import ObstacleSummary
from .openapi_json_response_200 import OpenapiJsonResponse200
from .orientation_euler_xyz import OrientationEulerXyz
from .orientation_euler_zyx import OrientationEulerZyx
from .orientation_quaternion import OrientationQuaternion
from .planner_patch import PlannerPatch
from .planner_spec import PlannerSpec
from .pose_out import PoseOut
from .pose_spec import PoseSpec
from .prediction_spec import PredictionSpec
from .primitive_spec import PrimitiveSpec
from .quaternion_out import QuaternionOut
from .quaternion_spec import QuaternionSpec
from .run_state import RunState
from .safety_frame import SafetyFrame
from .safety_mode import SafetyMode
from .safety_spec import SafetySpec
from .safety_state_name import SafetyStateName
from .sampling_paper import SamplingPaper
from .sampling_per_segment import SamplingPerSegment
from .scenario import Scenario
from .session import Session
from .session_history import SessionHistory
from .session_implicits import SessionImplicits
from .session_list import SessionList
from .session_summary import SessionSummary
from .shape_cone_paper import ShapeConePaper
from .shape_cuboid import ShapeCuboid
from .shape_cylinder import ShapeCylinder
from .shape_ellipsoid import ShapeEllipsoid
from .shape_sphere import ShapeSphere
from .shape_superquadric import ShapeSuperquadric
from .shape_truncated_cone import ShapeTruncatedCone
from .simulate_header import SimulateHeader
from .simulate_response import SimulateResponse
from .singularity_spec import SingularitySpec
from .step_cancel_response import StepCancelResponse
from .step_progress import StepProgress
from .step_request import StepRequest
from .step_response import StepResponse
from .step_stopped import StepStopped
from .summary import Summary
from .summary_obstacles import SummaryObstacles
from .superquadric_implicit import SuperquadricImplicit
from .target_spec import TargetSpec
from .tracking_record import TrackingRecord
from .tracking_spec import TrackingSpec
from .twist_out import TwistOut
from .twist_segment import TwistSegment
from .twist_spec import TwistSpec
from .urdf_spec import UrdfSpec
from .waypoint import Waypoint

__all__ = (
    "Action",
    "ActivePoint",
    "ApexCapImplicit",
    "ArmSpec",
    "BaseBodySpec",
    "BaseFrame",
    "BaseMode",
    "BaseSpec",
    "ConeImplicit",
    "Contact",
    "ControlRequest",
    "CoverageSpec",
    "CreateSession",
    "DhRowSpec",
    "EeError",
    "Empty",
    "EnvelopeSpec",
    "ErrorBody",
    "ErrorDetail",
    "ExampleInfo",
    "ExampleList",
    "Frame",
    "FrameClearance",
    "FrameClearanceLink",
    "FrameDHat",
    "FrameDHatPoint",
    "FrameObstacles",
    "Health",
    "ImplicitsResponse",
    "ImplicitsResponseImplicits",
    "JointLimitFrame",
    "JointLimitSpec",
    "JointsRequest",
    "LinkMassSpec",
    "MassPropertiesSpec",
    "MemoryFigures",
    "Mode",
    "MotionPiecewise",
    "MotionStatic",
    "MotionTwist",
    "MotionWaypoints",
    "ObjectiveSpec",
    "ObstacleBody",
    "ObstacleImplicit",
    "ObstaclePatch",
    "ObstacleResponse",
    "ObstacleSpec",
    "ObstacleSummary",
    "OpenapiJsonResponse200",
    "OrientationEulerXyz",
    "OrientationEulerZyx",
    "OrientationQuaternion",
    "PlannerPatch",
    "PlannerSpec",
    "PoseOut",
    "PoseSpec",
    "PredictionSpec",
    "PrimitiveSpec",
    "QuaternionOut",
    "QuaternionSpec",
    "RunState",
    "SafetyFrame",
    "SafetyMode",
    "SafetySpec",
    "SafetyStateName",
    "SamplingPaper",
    "SamplingPerSegment",
    "Scenario",
    "Session",
    "SessionHistory",
    "SessionImplicits",
    "SessionList",
    "SessionSummary",
    "ShapeConePaper",
    "ShapeCuboid",
    "ShapeCylinder",
    "ShapeEllipsoid",
    "ShapeSphere",
    "ShapeSuperquadric",
    "ShapeTruncatedCone",
    "SimulateHeader",
    "SimulateResponse",
    "SingularitySpec",
    "StepCancelResponse",
    "StepProgress",
    "StepRequest",
    "StepResponse",
    "StepStopped",
    "Summary",
    "SummaryObstacles",
    "SuperquadricImplicit",
    "TargetSpec",
    "TrackingRecord",
    "TrackingSpec",
    "TwistOut",
    "TwistSegment",
    "TwistSpec",
    "UrdfSpec",
    "Waypoint",
)
