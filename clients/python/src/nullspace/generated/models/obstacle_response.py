from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.obstacle_spec import ObstacleSpec


T = TypeVar("T", bound="ObstacleResponse")


@_attrs_define
class ObstacleResponse:
    """An obstacle as it is now configured.

    Attributes:
        obstacle (ObstacleSpec): An obstacle: a rigid body of primitives [11] with its motion, margin and weight.
    """

    obstacle: ObstacleSpec
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        obstacle = self.obstacle.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "obstacle": obstacle,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.obstacle_spec import ObstacleSpec

        d = dict(src_dict)
        obstacle = ObstacleSpec.from_dict(d.pop("obstacle"))

        obstacle_response = cls(
            obstacle=obstacle,
        )

        obstacle_response.additional_properties = d
        return obstacle_response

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
