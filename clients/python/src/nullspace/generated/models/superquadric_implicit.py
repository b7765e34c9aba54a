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

T = TypeVar("T", bound="SuperquadricImplicit")


@_attrs_define
class SuperquadricImplicit:
    """S = |x/h₁|^e₁ + |y/h₂|^e₂ + |z/h₃|^e₃ − 1.

    Attributes:
        exponents (list[float]): e₁ e₂ e₃ (each ≥ 2).
        kind (Literal['superquadric']):
        semi_axes (list[float]): h₁ h₂ h₃, m.
    """

    exponents: list[float]
    kind: Literal["superquadric"]
    semi_axes: list[float]

    def to_dict(self) -> dict[str, Any]:
        exponents = self.exponents

        kind = self.kind

        semi_axes = self.semi_axes

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "exponents": exponents,
                "kind": kind,
                "semi_axes": semi_axes,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        exponents = cast(list[float], d.pop("exponents"))

        kind = cast(Literal["superquadric"], d.pop("kind"))
        if kind != "superquadric":
            raise ValueError(f"kind must match const 'superquadric', got '{kind}'")

        semi_axes = cast(list[float], d.pop("semi_axes"))

        superquadric_implicit = cls(
            exponents=exponents,
            kind=kind,
            semi_axes=semi_axes,
        )

        return superquadric_implicit
