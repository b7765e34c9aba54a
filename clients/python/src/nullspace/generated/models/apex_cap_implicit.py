from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="ApexCapImplicit")


@_attrs_define
class ApexCapImplicit:
    """A cone's apex cap: the ball |p − (0, 0, z)| ≤ radius.

    Attributes:
        radius (float): ρ, m.
        z (float): Centre on the axis, m (primitive frame).
    """

    radius: float
    z: float

    def to_dict(self) -> dict[str, Any]:
        radius = self.radius

        z = self.z

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "radius": radius,
                "z": z,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        radius = d.pop("radius")

        z = d.pop("z")

        apex_cap_implicit = cls(
            radius=radius,
            z=z,
        )

        return apex_cap_implicit
