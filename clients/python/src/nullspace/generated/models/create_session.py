from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..models.mode import Mode
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.scenario import Scenario


T = TypeVar("T", bound="CreateSession")


@_attrs_define
class CreateSession:
    """`POST /sessions`.

    Attributes:
        scenario (Scenario): A whole simulation: the arm, its start, the target, the obstacles, the planner and the
            duration.
        mode (Mode | Unset): How a session advances.
        paused (bool | Unset): Start paused (realtime). Default false.
        speed (float | Unset): Wall-clock speed factor in (0, 100]. Default 1.
    """

    scenario: Scenario
    mode: Mode | Unset = UNSET
    paused: bool | Unset = UNSET
    speed: float | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        scenario = self.scenario.to_dict()

        mode: str | Unset = UNSET
        if not isinstance(self.mode, Unset):
            mode = self.mode.value

        paused = self.paused

        speed = self.speed

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "scenario": scenario,
            }
        )
        if mode is not UNSET:
            field_dict["mode"] = mode
        if paused is not UNSET:
            field_dict["paused"] = paused
        if speed is not UNSET:
            field_dict["speed"] = speed

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.scenario import Scenario

        d = dict(src_dict)
        scenario = Scenario.from_dict(d.pop("scenario"))

        _mode = d.pop("mode", UNSET)
        mode: Mode | Unset
        if isinstance(_mode, Unset):
            mode = UNSET
        else:
            mode = Mode(_mode)

        paused = d.pop("paused", UNSET)

        speed = d.pop("speed", UNSET)

        create_session = cls(
            scenario=scenario,
            mode=mode,
            paused=paused,
            speed=speed,
        )

        return create_session
