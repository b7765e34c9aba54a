from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.envelope_spec import EnvelopeSpec
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.motion_piecewise import MotionPiecewise
    from ..models.motion_static import MotionStatic
    from ..models.motion_twist import MotionTwist
    from ..models.motion_waypoints import MotionWaypoints
    from ..models.pose_spec import PoseSpec
    from ..models.primitive_spec import PrimitiveSpec


T = TypeVar("T", bound="ObstacleSpec")


@_attrs_define
class ObstacleSpec:
    """An obstacle: a rigid body of primitives [11] with its motion, margin and weight.

    Attributes:
        id (str): Unique id, `[A-Za-z0-9_.-]{1,64}` (it names CSV columns).
        primitives (list[PrimitiveSpec]): 1 to 64 primitives.
        envelope (EnvelopeSpec | None | Unset): Envelope of this obstacle's superquadrics; default: the planner's.
        margin (float | Unset): Security margin d_s subtracted from S [31], m, in [0, 999]. Default 0.1. Default: 0.1.
        motion (MotionPiecewise | MotionStatic | MotionTwist | MotionWaypoints | Unset): How a body (obstacle or target)
            moves from its `pose`.
        pose (None | PoseSpec | Unset): Pose of the body frame at t = 0 (required unless `motion` is waypoints).
        weight (float | Unset): Normalising weight w [32], in (0, 1e6]. Default 1. Default: 1.0.
    """

    id: str
    primitives: list[PrimitiveSpec]
    envelope: EnvelopeSpec | None | Unset = UNSET
    margin: float | Unset = 0.1
    motion: MotionPiecewise | MotionStatic | MotionTwist | MotionWaypoints | Unset = (
        UNSET
    )
    pose: None | PoseSpec | Unset = UNSET
    weight: float | Unset = 1.0

    def to_dict(self) -> dict[str, Any]:
        from ..models.motion_piecewise import MotionPiecewise
        from ..models.motion_static import MotionStatic
        from ..models.motion_twist import MotionTwist
        from ..models.pose_spec import PoseSpec

        id = self.id

        primitives = []
        for primitives_item_data in self.primitives:
            primitives_item = primitives_item_data.to_dict()
            primitives.append(primitives_item)

        envelope: None | str | Unset
        if isinstance(self.envelope, Unset):
            envelope = UNSET
        elif isinstance(self.envelope, EnvelopeSpec):
            envelope = self.envelope.value
        else:
            envelope = self.envelope

        margin = self.margin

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

        weight = self.weight

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "id": id,
                "primitives": primitives,
            }
        )
        if envelope is not UNSET:
            field_dict["envelope"] = envelope
        if margin is not UNSET:
            field_dict["margin"] = margin
        if motion is not UNSET:
            field_dict["motion"] = motion
        if pose is not UNSET:
            field_dict["pose"] = pose
        if weight is not UNSET:
            field_dict["weight"] = weight

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.motion_piecewise import MotionPiecewise
        from ..models.motion_static import MotionStatic
        from ..models.motion_twist import MotionTwist
        from ..models.motion_waypoints import MotionWaypoints
        from ..models.pose_spec import PoseSpec
        from ..models.primitive_spec import PrimitiveSpec

        d = dict(src_dict)
        id = d.pop("id")

        primitives = []
        _primitives = d.pop("primitives")
        for primitives_item_data in _primitives:
            primitives_item = PrimitiveSpec.from_dict(primitives_item_data)

            primitives.append(primitives_item)

        def _parse_envelope(data: object) -> EnvelopeSpec | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                envelope_type_0 = EnvelopeSpec(data)

                return envelope_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(EnvelopeSpec | None | Unset, data)

        envelope = _parse_envelope(d.pop("envelope", UNSET))

        margin = d.pop("margin", UNSET)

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

        weight = d.pop("weight", UNSET)

        obstacle_spec = cls(
            id=id,
            primitives=primitives,
            envelope=envelope,
            margin=margin,
            motion=motion,
            pose=pose,
            weight=weight,
        )

        return obstacle_spec
