from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="TwistSegment")


@_attrs_define
class TwistSegment:
    """One time-stamped segment of a piecewise-constant twist.

    Attributes:
        start (float): Start time, s, in [0, 1e9] (the first segment starts at 0; strictly increasing).
        angular (list[float] | Unset): Angular velocity from `start` on, rad/s, each component within ±1e3.
        linear (list[float] | Unset): Velocity of the body origin from `start` on, m/s, each component within ±1e3.
    """

    start: float
    angular: list[float] | Unset = UNSET
    linear: list[float] | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        start = self.start

        angular: list[float] | Unset = UNSET
        if not isinstance(self.angular, Unset):
            angular = self.angular

        linear: list[float] | Unset = UNSET
        if not isinstance(self.linear, Unset):
            linear = self.linear

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "start": start,
            }
        )
        if angular is not UNSET:
            field_dict["angular"] = angular
        if linear is not UNSET:
            field_dict["linear"] = linear

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        start = d.pop("start")

        angular = cast(list[float], d.pop("angular", UNSET))

        linear = cast(list[float], d.pop("linear", UNSET))

        twist_segment = cls(
            start=start,
            angular=angular,
            linear=linear,
        )

        return twist_segment
