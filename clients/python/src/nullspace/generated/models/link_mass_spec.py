from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

T = TypeVar("T", bound="LinkMassSpec")


@_attrs_define
class LinkMassSpec:
    """One link: rigidly attached to DH frame i.

    Attributes:
        com (list[float]): Centre of mass in DH frame i, m, each coordinate within ±1e4.
        inertia (list[list[float]]): Inertia tensor about the CoM, frame-i axes, kg·m² (rows, entries within ±1e18;
            symmetric, positive definite, triangle inequality).
        mass (float): Mass, kg, in (0, 1e15].
    """

    com: list[float]
    inertia: list[list[float]]
    mass: float

    def to_dict(self) -> dict[str, Any]:
        com = self.com

        inertia = []
        for inertia_item_data in self.inertia:
            inertia_item = inertia_item_data

            inertia.append(inertia_item)

        mass = self.mass

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "com": com,
                "inertia": inertia,
                "mass": mass,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        com = cast(list[float], d.pop("com"))

        inertia = []
        _inertia = d.pop("inertia")
        for inertia_item_data in _inertia:
            inertia_item = cast(list[float], inertia_item_data)

            inertia.append(inertia_item)

        mass = d.pop("mass")

        link_mass_spec = cls(
            com=com,
            inertia=inertia,
            mass=mass,
        )

        return link_mass_spec
