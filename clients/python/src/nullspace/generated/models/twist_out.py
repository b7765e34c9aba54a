from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="TwistOut")


@_attrs_define
class TwistOut:
    """A twist as a Frame reports it, unbounded. Schema only.

    Attributes:
        angular (list[float]): Angular velocity, rad/s.
        linear (list[float]): Velocity, m/s.
    """

    angular: list[float]
    linear: list[float]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        angular = self.angular

        linear = self.linear

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "angular": angular,
                "linear": linear,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angular = cast(list[float], d.pop("angular"))

        linear = cast(list[float], d.pop("linear"))

        twist_out = cls(
            angular=angular,
            linear=linear,
        )

        twist_out.additional_properties = d
        return twist_out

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
