from __future__ import annotations

from collections.abc import Mapping
from typing import (
    Any,
    Literal,
    Self,
    TypeVar,
    cast,
)

from attrs import define as _attrs_define

T = TypeVar("T", bound="ShapeSphere")


@_attrs_define
class ShapeSphere:
    """Ball.

    Attributes:
        radius (float): Radius, m, in (0, 1e4].
        type_ (Literal['sphere']):
    """

    radius: float
    type_: Literal["sphere"]

    def to_dict(self) -> dict[str, Any]:
        radius = self.radius

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "radius": radius,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        radius = d.pop("radius")

        type_ = cast(Literal["sphere"], d.pop("type"))
        if type_ != "sphere":
            raise ValueError(f"type must match const 'sphere', got '{type_}'")

        shape_sphere = cls(
            radius=radius,
            type_=type_,
        )

        return shape_sphere
