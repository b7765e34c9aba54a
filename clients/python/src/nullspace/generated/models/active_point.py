from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="ActivePoint")


@_attrs_define
class ActivePoint:
    """The active pair of the objective: the obstacle with the least d̂ and its closest key point.

    Attributes:
        key_point (str):
        obstacle (str):
    """

    key_point: str
    obstacle: str
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        key_point = self.key_point

        obstacle = self.obstacle

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "key_point": key_point,
                "obstacle": obstacle,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        key_point = d.pop("key_point")

        obstacle = d.pop("obstacle")

        active_point = cls(
            key_point=key_point,
            obstacle=obstacle,
        )

        active_point.additional_properties = d
        return active_point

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
