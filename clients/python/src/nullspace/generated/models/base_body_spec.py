from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

T = TypeVar("T", bound="BaseBodySpec")


@_attrs_define
class BaseBodySpec:
    """The base body: its frame is its centre-of-mass frame.

    Attributes:
        inertia (list[list[float]]): Inertia tensor about the CoM, base axes, kg·m² (rows, entries within ±1e18;
            symmetric,
            positive definite, triangle inequality).
        mass (float): Mass, kg, in (0, 1e15].
    """

    inertia: list[list[float]]
    mass: float

    def to_dict(self) -> dict[str, Any]:
        inertia = []
        for inertia_item_data in self.inertia:
            inertia_item = inertia_item_data

            inertia.append(inertia_item)

        mass = self.mass

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "inertia": inertia,
                "mass": mass,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        inertia = []
        _inertia = d.pop("inertia")
        for inertia_item_data in _inertia:
            inertia_item = cast(list[float], inertia_item_data)

            inertia.append(inertia_item)

        mass = d.pop("mass")

        base_body_spec = cls(
            inertia=inertia,
            mass=mass,
        )

        return base_body_spec
