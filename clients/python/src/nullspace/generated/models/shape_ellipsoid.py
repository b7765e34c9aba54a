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

T = TypeVar("T", bound="ShapeEllipsoid")


@_attrs_define
class ShapeEllipsoid:
    """Ellipsoid.

    Attributes:
        semi_axes (list[float]): Semi-axes along x, y, z, m, each in (0, 1e4].
        type_ (Literal['ellipsoid']):
    """

    semi_axes: list[float]
    type_: Literal["ellipsoid"]

    def to_dict(self) -> dict[str, Any]:
        semi_axes = self.semi_axes

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "semi_axes": semi_axes,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        semi_axes = cast(list[float], d.pop("semi_axes"))

        type_ = cast(Literal["ellipsoid"], d.pop("type"))
        if type_ != "ellipsoid":
            raise ValueError(f"type must match const 'ellipsoid', got '{type_}'")

        shape_ellipsoid = cls(
            semi_axes=semi_axes,
            type_=type_,
        )

        return shape_ellipsoid
