from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

if TYPE_CHECKING:
    from ..models.pose_spec import PoseSpec


T = TypeVar("T", bound="Waypoint")


@_attrs_define
class Waypoint:
    """A time-stamped pose.

    Attributes:
        pose (PoseSpec): A pose: position (m) and orientation, in the base frame unless said otherwise.
        t (float): Time, s, in [0, 1e9] (strictly increasing).
    """

    pose: PoseSpec
    t: float

    def to_dict(self) -> dict[str, Any]:
        pose = self.pose.to_dict()

        t = self.t

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "pose": pose,
                "t": t,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.pose_spec import PoseSpec

        d = dict(src_dict)
        pose = PoseSpec.from_dict(d.pop("pose"))

        t = d.pop("t")

        waypoint = cls(
            pose=pose,
            t=t,
        )

        return waypoint
