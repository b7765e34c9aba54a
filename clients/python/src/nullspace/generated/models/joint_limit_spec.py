from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="JointLimitSpec")


@_attrs_define
class JointLimitSpec:
    """The position limits of one joint, rad.

    Attributes:
        lower (float): q⁻, rad, within ±100.
        upper (float): q⁺, rad, within ±100 and above `lower`.
    """

    lower: float
    upper: float

    def to_dict(self) -> dict[str, Any]:
        lower = self.lower

        upper = self.upper

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "lower": lower,
                "upper": upper,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        lower = d.pop("lower")

        upper = d.pop("upper")

        joint_limit_spec = cls(
            lower=lower,
            upper=upper,
        )

        return joint_limit_spec
