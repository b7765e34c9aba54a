from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.motion_piecewise import MotionPiecewise
    from ..models.motion_static import MotionStatic
    from ..models.motion_twist import MotionTwist
    from ..models.motion_waypoints import MotionWaypoints
    from ..models.pose_spec import PoseSpec


T = TypeVar("T", bound="TargetSpec")


@_attrs_define
class TargetSpec:
    """What the end-effector follows: a pose that moves (constant twist, piecewise, or waypoints).

    Attributes:
        motion (MotionPiecewise | MotionStatic | MotionTwist | MotionWaypoints | Unset): How a body (obstacle or target)
            moves from its `pose`.
        pose (None | PoseSpec | Unset): The pose at t = 0 (required unless `motion` is waypoints).
    """

    motion: MotionPiecewise | MotionStatic | MotionTwist | MotionWaypoints | Unset = (
        UNSET
    )
    pose: None | PoseSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.motion_piecewise import MotionPiecewise
        from ..models.motion_static import MotionStatic
        from ..models.motion_twist import MotionTwist
        from ..models.pose_spec import PoseSpec

        motion: dict[str, Any] | Unset
        if isinstance(self.motion, Unset):
            motion = UNSET
        elif (
            isinstance(self.motion, MotionStatic)
            or isinstance(self.motion, MotionTwist)
            or isinstance(self.motion, MotionPiecewise)
        ):
            motion = self.motion.to_dict()
        else:
            motion = self.motion.to_dict()

        pose: dict[str, Any] | None | Unset
        if isinstance(self.pose, Unset):
            pose = UNSET
        elif isinstance(self.pose, PoseSpec):
            pose = self.pose.to_dict()
        else:
            pose = self.pose

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if motion is not UNSET:
            field_dict["motion"] = motion
        if pose is not UNSET:
            field_dict["pose"] = pose

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.motion_piecewise import MotionPiecewise
        from ..models.motion_static import MotionStatic
        from ..models.motion_twist import MotionTwist
        from ..models.motion_waypoints import MotionWaypoints
        from ..models.pose_spec import PoseSpec

        d = dict(src_dict)

        def _parse_motion(
            data: object,
        ) -> MotionPiecewise | MotionStatic | MotionTwist | MotionWaypoints | Unset:
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_motion_spec_motion_static = MotionStatic.from_dict(
                    data
                )

                return componentsschemas_motion_spec_motion_static
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_motion_spec_motion_twist = MotionTwist.from_dict(data)

                return componentsschemas_motion_spec_motion_twist
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_motion_spec_motion_piecewise = (
                    MotionPiecewise.from_dict(data)
                )

                return componentsschemas_motion_spec_motion_piecewise
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_motion_spec_motion_waypoints = MotionWaypoints.from_dict(
                data
            )

            return componentsschemas_motion_spec_motion_waypoints

        motion = _parse_motion(d.pop("motion", UNSET))

        def _parse_pose(data: object) -> None | PoseSpec | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                pose_type_0 = PoseSpec.from_dict(data)

                return pose_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | PoseSpec | Unset, data)

        pose = _parse_pose(d.pop("pose", UNSET))

        target_spec = cls(
            motion=motion,
            pose=pose,
        )

        return target_spec
