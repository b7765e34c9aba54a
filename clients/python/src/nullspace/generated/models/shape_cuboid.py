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

T = TypeVar("T", bound="ShapeCuboid")


@_attrs_define
class ShapeCuboid:
    """Box.

    Attributes:
        half_extents (list[float]): Half-extents, m, each in (0, 1e4].
        type_ (Literal['cuboid']):
    """

    half_extents: list[float]
    type_: Literal["cuboid"]

    def to_dict(self) -> dict[str, Any]:
        half_extents = self.half_extents

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "half_extents": half_extents,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        half_extents = cast(list[float], d.pop("half_extents"))

        type_ = cast(Literal["cuboid"], d.pop("type"))
        if type_ != "cuboid":
            raise ValueError(f"type must match const 'cuboid', got '{type_}'")

        shape_cuboid = cls(
            half_extents=half_extents,
            type_=type_,
        )

        return shape_cuboid
