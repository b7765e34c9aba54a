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

T = TypeVar("T", bound="ShapeSuperquadric")


@_attrs_define
class ShapeSuperquadric:
    """|x/h₁|^(2m) + |y/h₂|^(2n) + |z/h₃|^(2p) ≤ 1.

    Attributes:
        half_exponents (list[float]): (m, n, p), each in [1, MAX_EXPONENT/2].
        semi_axes (list[float]): h₁ h₂ h₃, m, each in (0, 1e4].
        type_ (Literal['superquadric']):
    """

    half_exponents: list[float]
    semi_axes: list[float]
    type_: Literal["superquadric"]

    def to_dict(self) -> dict[str, Any]:
        half_exponents = self.half_exponents

        semi_axes = self.semi_axes

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "half_exponents": half_exponents,
                "semi_axes": semi_axes,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        half_exponents = cast(list[float], d.pop("half_exponents"))

        semi_axes = cast(list[float], d.pop("semi_axes"))

        type_ = cast(Literal["superquadric"], d.pop("type"))
        if type_ != "superquadric":
            raise ValueError(f"type must match const 'superquadric', got '{type_}'")

        shape_superquadric = cls(
            half_exponents=half_exponents,
            semi_axes=semi_axes,
            type_=type_,
        )

        return shape_superquadric
