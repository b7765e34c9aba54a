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

T = TypeVar("T", bound="ShapeCylinder")


@_attrs_define
class ShapeCylinder:
    """Cylinder along z.

    Attributes:
        half_height (float): Half-height, m, in (0, 1e4].
        radius (float): Radius, m, in (0, 1e4].
        type_ (Literal['cylinder']):
    """

    half_height: float
    radius: float
    type_: Literal["cylinder"]

    def to_dict(self) -> dict[str, Any]:
        half_height = self.half_height

        radius = self.radius

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "half_height": half_height,
                "radius": radius,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        half_height = d.pop("half_height")

        radius = d.pop("radius")

        type_ = cast(Literal["cylinder"], d.pop("type"))
        if type_ != "cylinder":
            raise ValueError(f"type must match const 'cylinder', got '{type_}'")

        shape_cylinder = cls(
            half_height=half_height,
            radius=radius,
            type_=type_,
        )

        return shape_cylinder
