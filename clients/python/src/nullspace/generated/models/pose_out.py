from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.quaternion_out import QuaternionOut


T = TypeVar("T", bound="PoseOut")


@_attrs_define
class PoseOut:
    """A pose as a Frame reports it: a position and a unit quaternion, without the bounds a scenario's
    inputs must keep (a body moving on its twist may leave that region). Schema only.

        Attributes:
            orientation (QuaternionOut): `{"quaternion": {w, x, y, z}}`: a unit quaternion. Schema only.
            position (list[float]): Position, m.
    """

    orientation: QuaternionOut
    position: list[float]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        orientation = self.orientation.to_dict()

        position = self.position

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "orientation": orientation,
                "position": position,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.quaternion_out import QuaternionOut

        d = dict(src_dict)
        orientation = QuaternionOut.from_dict(d.pop("orientation"))

        position = cast(list[float], d.pop("position"))

        pose_out = cls(
            orientation=orientation,
            position=position,
        )

        pose_out.additional_properties = d
        return pose_out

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
