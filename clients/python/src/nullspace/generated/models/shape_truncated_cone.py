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

T = TypeVar("T", bound="ShapeTruncatedCone")


@_attrs_define
class ShapeTruncatedCone:
    """r(z) = r_mid + slope·z, |z| ≤ half_height.

    Attributes:
        half_height (float): Half-height, m, in (0, 1e4].
        r_mid (float): Radius at z = 0, m, in [-1e4, 1e4] (r_mid + |slope|·half_height > 0: a positive
            radius somewhere).
        slope (float): dr/dz (negative narrows toward +z), in [-1e3, 1e3].
        type_ (Literal['truncated_cone']):
    """

    half_height: float
    r_mid: float
    slope: float
    type_: Literal["truncated_cone"]

    def to_dict(self) -> dict[str, Any]:
        half_height = self.half_height

        r_mid = self.r_mid

        slope = self.slope

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "half_height": half_height,
                "r_mid": r_mid,
                "slope": slope,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        half_height = d.pop("half_height")

        r_mid = d.pop("r_mid")

        slope = d.pop("slope")

        type_ = cast(Literal["truncated_cone"], d.pop("type"))
        if type_ != "truncated_cone":
            raise ValueError(f"type must match const 'truncated_cone', got '{type_}'")

        shape_truncated_cone = cls(
            half_height=half_height,
            r_mid=r_mid,
            slope=slope,
            type_=type_,
        )

        return shape_truncated_cone
