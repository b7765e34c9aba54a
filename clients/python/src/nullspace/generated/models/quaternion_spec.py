from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="QuaternionSpec")


@_attrs_define
class QuaternionSpec:
    """A unit quaternion (normalised on input; any size up to 1e6 a component, not zero).

    Attributes:
        w (float): Scalar part.
        x (float): x of the vector part.
        y (float): y of the vector part.
        z (float): z of the vector part.
    """

    w: float
    x: float
    y: float
    z: float

    def to_dict(self) -> dict[str, Any]:
        w = self.w

        x = self.x

        y = self.y

        z = self.z

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "w": w,
                "x": x,
                "y": y,
                "z": z,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        w = d.pop("w")

        x = d.pop("x")

        y = d.pop("y")

        z = d.pop("z")

        quaternion_spec = cls(
            w=w,
            x=x,
            y=y,
            z=z,
        )

        return quaternion_spec
