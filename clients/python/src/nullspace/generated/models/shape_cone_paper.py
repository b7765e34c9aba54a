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

T = TypeVar("T", bound="ShapeConePaper")


@_attrs_define
class ShapeConePaper:
    """The paper's cone [10]: r(z) = z + d, |z| ≤ c.

    Attributes:
        c (float): Half-height, m, in (0, 1e4].
        d (float): Radius at z = 0, m, in [-1e4, 1e4] (d + c > 0: a positive radius somewhere).
        type_ (Literal['cone_paper']):
    """

    c: float
    d: float
    type_: Literal["cone_paper"]

    def to_dict(self) -> dict[str, Any]:
        c = self.c

        d = self.d

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "c": c,
                "d": d,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        c = d.pop("c")

        d = d.pop("d")

        type_ = cast(Literal["cone_paper"], d.pop("type"))
        if type_ != "cone_paper":
            raise ValueError(f"type must match const 'cone_paper', got '{type_}'")

        shape_cone_paper = cls(
            c=c,
            d=d,
            type_=type_,
        )

        return shape_cone_paper
