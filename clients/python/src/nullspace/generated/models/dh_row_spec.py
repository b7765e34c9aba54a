from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="DhRowSpec")


@_attrs_define
class DhRowSpec:
    """One standard DH row (m, rad).

    Attributes:
        a (float | Unset): Link length a, m, within ±1e4. Default: 0.0.
        alpha (float | Unset): Link twist α, rad, within ±100. Default: 0.0.
        d (float | Unset): Link offset d, m, within ±1e4. Default: 0.0.
        offset (float | Unset): Joint angle offset, rad, within ±100. Default: 0.0.
    """

    a: float | Unset = 0.0
    alpha: float | Unset = 0.0
    d: float | Unset = 0.0
    offset: float | Unset = 0.0

    def to_dict(self) -> dict[str, Any]:
        a = self.a

        alpha = self.alpha

        d = self.d

        offset = self.offset

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if a is not UNSET:
            field_dict["a"] = a
        if alpha is not UNSET:
            field_dict["alpha"] = alpha
        if d is not UNSET:
            field_dict["d"] = d
        if offset is not UNSET:
            field_dict["offset"] = offset

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        a = d.pop("a", UNSET)

        alpha = d.pop("alpha", UNSET)

        d_field = d.pop("d", UNSET)

        offset = d.pop("offset", UNSET)

        dh_row_spec = cls(
            a=a,
            alpha=alpha,
            d=d_field,
            offset=offset,
        )

        return dh_row_spec
