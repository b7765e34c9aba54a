from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

T = TypeVar("T", bound="OrientationEulerXyz")


@_attrs_define
class OrientationEulerXyz:
    """X-Y-Z Euler angles (α, β, γ): R = Rx(α)·Ry(β)·Rz(γ); each in [-100, 100] rad.

    Attributes:
        euler_xyz (list[float]):
    """

    euler_xyz: list[float]

    def to_dict(self) -> dict[str, Any]:
        euler_xyz = self.euler_xyz

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "euler_xyz": euler_xyz,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        euler_xyz = cast(list[float], d.pop("euler_xyz"))

        orientation_euler_xyz = cls(
            euler_xyz=euler_xyz,
        )

        return orientation_euler_xyz
