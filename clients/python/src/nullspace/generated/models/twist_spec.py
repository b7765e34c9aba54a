from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="TwistSpec")


@_attrs_define
class TwistSpec:
    """Linear (m/s) and angular (rad/s) velocity, both in the base frame.

    Attributes:
        angular (list[float] | Unset): Angular velocity, rad/s, each component within ±1e3. Default 0.
        linear (list[float] | Unset): Velocity of the body origin, m/s, each component within ±1e3. Default 0.
    """

    angular: list[float] | Unset = UNSET
    linear: list[float] | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        angular: list[float] | Unset = UNSET
        if not isinstance(self.angular, Unset):
            angular = self.angular

        linear: list[float] | Unset = UNSET
        if not isinstance(self.linear, Unset):
            linear = self.linear

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if angular is not UNSET:
            field_dict["angular"] = angular
        if linear is not UNSET:
            field_dict["linear"] = linear

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        angular = cast(list[float], d.pop("angular", UNSET))

        linear = cast(list[float], d.pop("linear", UNSET))

        twist_spec = cls(
            angular=angular,
            linear=linear,
        )

        return twist_spec
