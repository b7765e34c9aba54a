from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.mode import Mode
from ..models.run_state import RunState

T = TypeVar("T", bound="SessionSummary")


@_attrs_define
class SessionSummary:
    """A session without its scenario and frame.

    Attributes:
        id (UUID): UUID v4.
        key_points (list[str]): Key point names.
        links (list[str]): Link segment names.
        memory_bytes (int): Its reservation under the memory budget, bytes (as `Session.memory_bytes`).
        mode (Mode): How a session advances.
        name (str): Name.
        speed (float): Speed factor.
        state (RunState): Where a session is.
        steps (int): Ticks taken.
        subscribers (int): WebSocket subscribers now.
        t (float): Session time, s.
    """

    id: UUID
    key_points: list[str]
    links: list[str]
    memory_bytes: int
    mode: Mode
    name: str
    speed: float
    state: RunState
    steps: int
    subscribers: int
    t: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        id = str(self.id)

        key_points = self.key_points

        links = self.links

        memory_bytes = self.memory_bytes

        mode = self.mode.value

        name = self.name

        speed = self.speed

        state = self.state.value

        steps = self.steps

        subscribers = self.subscribers

        t = self.t

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "id": id,
                "key_points": key_points,
                "links": links,
                "memory_bytes": memory_bytes,
                "mode": mode,
                "name": name,
                "speed": speed,
                "state": state,
                "steps": steps,
                "subscribers": subscribers,
                "t": t,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        id = UUID(d.pop("id"))

        key_points = cast(list[str], d.pop("key_points"))

        links = cast(list[str], d.pop("links"))

        memory_bytes = d.pop("memory_bytes")

        mode = Mode(d.pop("mode"))

        name = d.pop("name")

        speed = d.pop("speed")

        state = RunState(d.pop("state"))

        steps = d.pop("steps")

        subscribers = d.pop("subscribers")

        t = d.pop("t")

        session_summary = cls(
            id=id,
            key_points=key_points,
            links=links,
            memory_bytes=memory_bytes,
            mode=mode,
            name=name,
            speed=speed,
            state=state,
            steps=steps,
            subscribers=subscribers,
            t=t,
        )

        session_summary.additional_properties = d
        return session_summary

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
