from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.safety_mode import SafetyMode
from ..types import UNSET, Unset

T = TypeVar("T", bound="SafetySpec")


@_attrs_define
class SafetySpec:
    """Beyond the paper: the predictive guard or the supervisor, and acceleration bounds.

    Attributes:
        alarm_horizon (float | Unset): Predictive: how far ahead an unavoidable contact is announced, s. Default 10.
            Default: 10.0.
        enabled (bool | Unset): Whether either acts. Default true (false = the paper's behaviour). Default: True.
        horizon (float | Unset): Predictive: the horizon T over which the clearance is predicted, s. Default 2. Default:
            2.0.
        lookahead (float | Unset): Predictive: how far ahead the self-motion is rolled out to take the null space's
            better
            side early, s; 0 = off. Default 40: the null space at the default rate
            limits needs tens of seconds to carry a link out of a trap. Default: 40.0.
        max_joint_acceleration (float | None | Unset): Bound on every joint acceleration, rad/s²; null = unbounded.
            Default 0.5. Default: 0.5.
        mode (SafetyMode | Unset): How the clearance is kept beyond the paper's null-space term.

            - `predictive`: Velocity dampers on the clearance predicted `horizon` ahead, held by the null space first and by
            the task only where the null space cannot; the alarm as soon as a contact is unavoidable.
            - `supervisor`: The earlier default: the task slowed and halted by the closing speed.
        recovery_rate (float | Unset): How fast the task scale may rise again, 1/s. Default 0.25. Default: 0.25.
        slow_margin (float | Unset): Slowing starts this far beyond the stop distance, m. Default 0.25. Default: 0.25.
        slow_time (float | Unset): ... and farther by closing speed × this, s. Default 8. Default: 8.0.
        stop_distance (float | Unset): The clearance kept (predictive), or at which the task halts while an obstacle
            still closes
            (supervisor), m. Default 0.05. Default: 0.05.
    """

    alarm_horizon: float | Unset = 10.0
    enabled: bool | Unset = True
    horizon: float | Unset = 2.0
    lookahead: float | Unset = 40.0
    max_joint_acceleration: float | None | Unset = 0.5
    mode: SafetyMode | Unset = UNSET
    recovery_rate: float | Unset = 0.25
    slow_margin: float | Unset = 0.25
    slow_time: float | Unset = 8.0
    stop_distance: float | Unset = 0.05

    def to_dict(self) -> dict[str, Any]:
        alarm_horizon = self.alarm_horizon

        enabled = self.enabled

        horizon = self.horizon

        lookahead = self.lookahead

        max_joint_acceleration: float | None | Unset
        if isinstance(self.max_joint_acceleration, Unset):
            max_joint_acceleration = UNSET
        else:
            max_joint_acceleration = self.max_joint_acceleration

        mode: str | Unset = UNSET
        if not isinstance(self.mode, Unset):
            mode = self.mode.value

        recovery_rate = self.recovery_rate

        slow_margin = self.slow_margin

        slow_time = self.slow_time

        stop_distance = self.stop_distance

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if alarm_horizon is not UNSET:
            field_dict["alarm_horizon"] = alarm_horizon
        if enabled is not UNSET:
            field_dict["enabled"] = enabled
        if horizon is not UNSET:
            field_dict["horizon"] = horizon
        if lookahead is not UNSET:
            field_dict["lookahead"] = lookahead
        if max_joint_acceleration is not UNSET:
            field_dict["max_joint_acceleration"] = max_joint_acceleration
        if mode is not UNSET:
            field_dict["mode"] = mode
        if recovery_rate is not UNSET:
            field_dict["recovery_rate"] = recovery_rate
        if slow_margin is not UNSET:
            field_dict["slow_margin"] = slow_margin
        if slow_time is not UNSET:
            field_dict["slow_time"] = slow_time
        if stop_distance is not UNSET:
            field_dict["stop_distance"] = stop_distance

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        alarm_horizon = d.pop("alarm_horizon", UNSET)

        enabled = d.pop("enabled", UNSET)

        horizon = d.pop("horizon", UNSET)

        lookahead = d.pop("lookahead", UNSET)

        def _parse_max_joint_acceleration(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        max_joint_acceleration = _parse_max_joint_acceleration(
            d.pop("max_joint_acceleration", UNSET)
        )

        _mode = d.pop("mode", UNSET)
        mode: SafetyMode | Unset
        if isinstance(_mode, Unset):
            mode = UNSET
        else:
            mode = SafetyMode(_mode)

        recovery_rate = d.pop("recovery_rate", UNSET)

        slow_margin = d.pop("slow_margin", UNSET)

        slow_time = d.pop("slow_time", UNSET)

        stop_distance = d.pop("stop_distance", UNSET)

        safety_spec = cls(
            alarm_horizon=alarm_horizon,
            enabled=enabled,
            horizon=horizon,
            lookahead=lookahead,
            max_joint_acceleration=max_joint_acceleration,
            mode=mode,
            recovery_rate=recovery_rate,
            slow_margin=slow_margin,
            slow_time=slow_time,
            stop_distance=stop_distance,
        )

        return safety_spec
