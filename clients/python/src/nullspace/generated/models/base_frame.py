from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.pose_out import PoseOut
    from ..models.twist_out import TwistOut


T = TypeVar("T", bound="BaseFrame")


@_attrs_define
class BaseFrame:
    """A free-floating base in a Frame.

    Attributes:
        pose (PoseOut): A pose as a Frame reports it: a position and a unit quaternion, without the bounds a scenario's
            inputs must keep (a body moving on its twist may leave that region). Schema only.
        twist (TwistOut): A twist as a Frame reports it, unbounded. Schema only.
    """

    pose: PoseOut
    twist: TwistOut
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        pose = self.pose.to_dict()

        twist = self.twist.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "pose": pose,
                "twist": twist,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.pose_out import PoseOut
        from ..models.twist_out import TwistOut

        d = dict(src_dict)
        pose = PoseOut.from_dict(d.pop("pose"))

        twist = TwistOut.from_dict(d.pop("twist"))

        base_frame = cls(
            pose=pose,
            twist=twist,
        )

        base_frame.additional_properties = d
        return base_frame

    @property
    def additional_keys(self) -> list[str]:
        return list(self.additional_properties.keys())

    def __getitem__(self, key: str) -> Any:
        return self.additional_properties[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self.additional_properties[key] = value

    def __delitem__(self, key: str) -> None:
        del self.additional_properties[key]

    def __contains__(self, key: str) -> bool:
        return key in self.additional_properties
