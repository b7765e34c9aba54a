from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

T = TypeVar("T", bound="OrientationEulerZyx")


@_attrs_define
class OrientationEulerZyx:
    """Z-Y-X Euler angles (z, y, x): R = Rz(z)·Ry(y)·Rx(x); each in [-100, 100] rad.

    Attributes:
        euler_zyx (list[float]):
    """

    euler_zyx: list[float]

    def to_dict(self) -> dict[str, Any]:
        euler_zyx = self.euler_zyx

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "euler_zyx": euler_zyx,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        euler_zyx = cast(list[float], d.pop("euler_zyx"))

        orientation_euler_zyx = cls(
            euler_zyx=euler_zyx,
        )

        return orientation_euler_zyx
