from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.pose_spec import PoseSpec
    from ..models.twist_spec import TwistSpec


T = TypeVar("T", bound="ObstaclePatch")


@_attrs_define
class ObstaclePatch:
    """`PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time `t`.

    Attributes:
        pose (None | PoseSpec | Unset):
        t (float | None | Unset): Session time of the pose, s, in [0, 1e9] (default: the session's current time).
        twist (None | TwistSpec | Unset):
    """

    pose: None | PoseSpec | Unset = UNSET
    t: float | None | Unset = UNSET
    twist: None | TwistSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.pose_spec import PoseSpec
        from ..models.twist_spec import TwistSpec

        pose: dict[str, Any] | None | Unset
        if isinstance(self.pose, Unset):
            pose = UNSET
        elif isinstance(self.pose, PoseSpec):
            pose = self.pose.to_dict()
        else:
            pose = self.pose

        t: float | None | Unset
        if isinstance(self.t, Unset):
            t = UNSET
        else:
            t = self.t

        twist: dict[str, Any] | None | Unset
        if isinstance(self.twist, Unset):
            twist = UNSET
        elif isinstance(self.twist, TwistSpec):
            twist = self.twist.to_dict()
        else:
            twist = self.twist

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if pose is not UNSET:
            field_dict["pose"] = pose
        if t is not UNSET:
            field_dict["t"] = t
        if twist is not UNSET:
            field_dict["twist"] = twist

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.pose_spec import PoseSpec
        from ..models.twist_spec import TwistSpec

        d = dict(src_dict)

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

        def _parse_t(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        t = _parse_t(d.pop("t", UNSET))

        def _parse_twist(data: object) -> None | TwistSpec | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                twist_type_0 = TwistSpec.from_dict(data)

                return twist_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | TwistSpec | Unset, data)

        twist = _parse_twist(d.pop("twist", UNSET))

        obstacle_patch = cls(
            pose=pose,
            t=t,
            twist=twist,
        )

        return obstacle_patch
