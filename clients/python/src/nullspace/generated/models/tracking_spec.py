from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="TrackingSpec")


@_attrs_define
class TrackingSpec:
    """The primary task ẋₑ = target twist + K·(pose error), with speed limits.

    Attributes:
        max_angular_speed (float | Unset): Largest |ω| of ẋₑ, rad/s. Default 1. Default: 1.0.
        max_linear_speed (float | Unset): Largest |v| of ẋₑ, m/s. Default 1. Default: 1.0.
        position_gain (float | Unset): K on the position error, 1/s. Default 0.5. Default: 0.5.
        rotation_gain (float | Unset): K on the rotation error (log map), 1/s. Default 0.5. Default: 0.5.
    """

    max_angular_speed: float | Unset = 1.0
    max_linear_speed: float | Unset = 1.0
    position_gain: float | Unset = 0.5
    rotation_gain: float | Unset = 0.5

    def to_dict(self) -> dict[str, Any]:
        max_angular_speed = self.max_angular_speed

        max_linear_speed = self.max_linear_speed

        position_gain = self.position_gain

        rotation_gain = self.rotation_gain

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if max_angular_speed is not UNSET:
            field_dict["max_angular_speed"] = max_angular_speed
        if max_linear_speed is not UNSET:
            field_dict["max_linear_speed"] = max_linear_speed
        if position_gain is not UNSET:
            field_dict["position_gain"] = position_gain
        if rotation_gain is not UNSET:
            field_dict["rotation_gain"] = rotation_gain

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        max_angular_speed = d.pop("max_angular_speed", UNSET)

        max_linear_speed = d.pop("max_linear_speed", UNSET)

        position_gain = d.pop("position_gain", UNSET)

        rotation_gain = d.pop("rotation_gain", UNSET)

        tracking_spec = cls(
            max_angular_speed=max_angular_speed,
            max_linear_speed=max_linear_speed,
            position_gain=position_gain,
            rotation_gain=rotation_gain,
        )

        return tracking_spec
