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

from ..types import UNSET, Unset

T = TypeVar("T", bound="MotionTwist")


@_attrs_define
class MotionTwist:
    """A constant twist (the paper's case).

    Attributes:
        type_ (Literal['twist']):
        angular (list[float] | Unset): rad/s, base frame, each component within ±1e3.
        linear (list[float] | Unset): m/s, base frame, each component within ±1e3.
    """

    type_: Literal["twist"]
    angular: list[float] | Unset = UNSET
    linear: list[float] | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        type_ = self.type_

        angular: list[float] | Unset = UNSET
        if not isinstance(self.angular, Unset):
            angular = self.angular

        linear: list[float] | Unset = UNSET
        if not isinstance(self.linear, Unset):
            linear = self.linear

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "type": type_,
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
        type_ = cast(Literal["twist"], d.pop("type"))
        if type_ != "twist":
            raise ValueError(f"type must match const 'twist', got '{type_}'")

        angular = cast(list[float], d.pop("angular", UNSET))

        linear = cast(list[float], d.pop("linear", UNSET))

        motion_twist = cls(
            type_=type_,
            angular=angular,
            linear=linear,
        )

        return motion_twist
