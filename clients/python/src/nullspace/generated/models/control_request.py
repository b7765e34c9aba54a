from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.action import Action
from ..types import UNSET, Unset

T = TypeVar("T", bound="ControlRequest")


@_attrs_define
class ControlRequest:
    """`POST /sessions/{id}/control`.

    Attributes:
        action (Action): A control action.
        speed (float | None | Unset): A new speed factor, (0, 100].
    """

    action: Action
    speed: float | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        action = self.action.value

        speed: float | None | Unset
        if isinstance(self.speed, Unset):
            speed = UNSET
        else:
            speed = self.speed

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "action": action,
            }
        )
        if speed is not UNSET:
            field_dict["speed"] = speed

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        action = Action(d.pop("action"))

        def _parse_speed(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        speed = _parse_speed(d.pop("speed", UNSET))

        control_request = cls(
            action=action,
            speed=speed,
        )

        return control_request
