from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.safety_state_name import SafetyStateName
from ..types import UNSET, Unset

T = TypeVar("T", bound="SafetyFrame")


@_attrs_define
class SafetyFrame:
    """The supervisor's state in a Frame: `ok`, `avoiding`, `decelerating`, `halted` or `collision`,
    the task scale α, and the threat that set it.

        Attributes:
            state (SafetyStateName): The safety supervisor's state, as it reads in JSON.

                - `ok`: Nothing inside the band.
                - `avoiding`: Avoidance active, the task at full speed.
                - `decelerating`: The task is scaled down.
                - `halted`: The task is suspended; the arm only evades.
                - `collision`: Some clearance is ≤ 0.
            task_scale (float): α applied to the primary task (1 = full).
            clearance (float | None | Unset): Its clearance, m.
            closing_speed (float | None | Unset): How fast it closes in, m/s (> 0 approaching).
            link (None | str | Unset): The link segment it is closest to.
            obstacle (None | str | Unset): The limiting threat's obstacle; null when nothing is near.
            reason (None | str | Unset): A sentence for operators (null when `ok`).
    """

    state: SafetyStateName
    task_scale: float
    clearance: float | None | Unset = UNSET
    closing_speed: float | None | Unset = UNSET
    link: None | str | Unset = UNSET
    obstacle: None | str | Unset = UNSET
    reason: None | str | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        state = self.state.value

        task_scale = self.task_scale

        clearance: float | None | Unset
        if isinstance(self.clearance, Unset):
            clearance = UNSET
        else:
            clearance = self.clearance

        closing_speed: float | None | Unset
        if isinstance(self.closing_speed, Unset):
            closing_speed = UNSET
        else:
            closing_speed = self.closing_speed

        link: None | str | Unset
        if isinstance(self.link, Unset):
            link = UNSET
        else:
            link = self.link

        obstacle: None | str | Unset
        if isinstance(self.obstacle, Unset):
            obstacle = UNSET
        else:
            obstacle = self.obstacle

        reason: None | str | Unset
        if isinstance(self.reason, Unset):
            reason = UNSET
        else:
            reason = self.reason

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "state": state,
                "task_scale": task_scale,
            }
        )
        if clearance is not UNSET:
            field_dict["clearance"] = clearance
        if closing_speed is not UNSET:
            field_dict["closing_speed"] = closing_speed
        if link is not UNSET:
            field_dict["link"] = link
        if obstacle is not UNSET:
            field_dict["obstacle"] = obstacle
        if reason is not UNSET:
            field_dict["reason"] = reason

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        state = SafetyStateName(d.pop("state"))

        task_scale = d.pop("task_scale")

        def _parse_clearance(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        clearance = _parse_clearance(d.pop("clearance", UNSET))

        def _parse_closing_speed(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        closing_speed = _parse_closing_speed(d.pop("closing_speed", UNSET))

        def _parse_link(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        link = _parse_link(d.pop("link", UNSET))

        def _parse_obstacle(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        obstacle = _parse_obstacle(d.pop("obstacle", UNSET))

        def _parse_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        reason = _parse_reason(d.pop("reason", UNSET))

        safety_frame = cls(
            state=state,
            task_scale=task_scale,
            clearance=clearance,
            closing_speed=closing_speed,
            link=link,
            obstacle=obstacle,
            reason=reason,
        )

        safety_frame.additional_properties = d
        return safety_frame

    @property
    def additional_keys(self) -> list[str]:
        return list(self.additional_properties.keys())

    def __getitem__(self, key: str) -> Any:
        return self.additional_properties[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self.additional_properties[key] = value

    def __delitem__(self, key: str) -> None:
        del self.additional_properties[key]

    def __contains__(self, key: str) -> bool:
        return key in self.additional_properties
