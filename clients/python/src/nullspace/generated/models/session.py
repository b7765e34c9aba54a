from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.mode import Mode
from ..models.run_state import RunState
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.frame import Frame
    from ..models.scenario import Scenario
    from ..models.session_implicits import SessionImplicits
    from ..models.step_progress import StepProgress


T = TypeVar("T", bound="Session")


@_attrs_define
class Session:
    """A session: configuration, state and latest frame.

    Attributes:
        id (UUID): UUID v4.
        implicits (SessionImplicits): Per obstacle id (scenario order), the implicit surfaces the planner evaluates
            under the
            envelope in force, one per primitive; derived, so no request takes it.
        key_points (list[str]): Key point names, in the order of `Frame.key_points`.
        link_radii (list[float]): The capsule radius of each link segment, m (`arm.link_radii`, or a URDF arm's
            capsules).
        links (list[str]): Link segment names (O-S, S-E1, E1-E2, E2-W, W-T): `Frame.link_points` consecutive pairs.
        memory_bytes (int): The estimate of the memory it holds once its history is full, bytes: what it reserves
            under the memory budget (docs/server.md "Memory budget").
        mode (Mode): How a session advances.
        name (str): The scenario's name ("demo" for the demo session).
        scenario (Scenario): A whole simulation: the arm, its start, the target, the obstacles, the planner and the
            duration.
        speed (float): Speed factor.
        state (RunState): Where a session is.
        steps (int): Ticks taken.
        subscribers (int): WebSocket subscribers now.
        t (float): Session time of the next tick, s.
        frame (Frame | None | Unset):
        stepping (None | StepProgress | Unset):
    """

    id: UUID
    implicits: SessionImplicits
    key_points: list[str]
    link_radii: list[float]
    links: list[str]
    memory_bytes: int
    mode: Mode
    name: str
    scenario: Scenario
    speed: float
    state: RunState
    steps: int
    subscribers: int
    t: float
    frame: Frame | None | Unset = UNSET
    stepping: None | StepProgress | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.frame import Frame
        from ..models.step_progress import StepProgress

        id = str(self.id)

        implicits = self.implicits.to_dict()

        key_points = self.key_points

        link_radii = self.link_radii

        links = self.links

        memory_bytes = self.memory_bytes

        mode = self.mode.value

        name = self.name

        scenario = self.scenario.to_dict()

        speed = self.speed

        state = self.state.value

        steps = self.steps

        subscribers = self.subscribers

        t = self.t

        frame: dict[str, Any] | None | Unset
        if isinstance(self.frame, Unset):
            frame = UNSET
        elif isinstance(self.frame, Frame):
            frame = self.frame.to_dict()
        else:
            frame = self.frame

        stepping: dict[str, Any] | None | Unset
        if isinstance(self.stepping, Unset):
            stepping = UNSET
        elif isinstance(self.stepping, StepProgress):
            stepping = self.stepping.to_dict()
        else:
            stepping = self.stepping

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "id": id,
                "implicits": implicits,
                "key_points": key_points,
                "link_radii": link_radii,
                "links": links,
                "memory_bytes": memory_bytes,
                "mode": mode,
                "name": name,
                "scenario": scenario,
                "speed": speed,
                "state": state,
                "steps": steps,
                "subscribers": subscribers,
                "t": t,
            }
        )
        if frame is not UNSET:
            field_dict["frame"] = frame
        if stepping is not UNSET:
            field_dict["stepping"] = stepping

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.frame import Frame
        from ..models.scenario import Scenario
        from ..models.session_implicits import SessionImplicits
        from ..models.step_progress import StepProgress

        d = dict(src_dict)
        id = UUID(d.pop("id"))

        implicits = SessionImplicits.from_dict(d.pop("implicits"))

        key_points = cast(list[str], d.pop("key_points"))

        link_radii = cast(list[float], d.pop("link_radii"))

        links = cast(list[str], d.pop("links"))

        memory_bytes = d.pop("memory_bytes")

        mode = Mode(d.pop("mode"))

        name = d.pop("name")

        scenario = Scenario.from_dict(d.pop("scenario"))

        speed = d.pop("speed")

        state = RunState(d.pop("state"))

        steps = d.pop("steps")

        subscribers = d.pop("subscribers")

        t = d.pop("t")

        def _parse_frame(data: object) -> Frame | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                frame_type_0 = Frame.from_dict(data)

                return frame_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(Frame | None | Unset, data)

        frame = _parse_frame(d.pop("frame", UNSET))

        def _parse_stepping(data: object) -> None | StepProgress | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                stepping_type_0 = StepProgress.from_dict(data)

                return stepping_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | StepProgress | Unset, data)

        stepping = _parse_stepping(d.pop("stepping", UNSET))

        session = cls(
            id=id,
            implicits=implicits,
            key_points=key_points,
            link_radii=link_radii,
            links=links,
            memory_bytes=memory_bytes,
            mode=mode,
            name=name,
            scenario=scenario,
            speed=speed,
            state=state,
            steps=steps,
            subscribers=subscribers,
            t=t,
            frame=frame,
            stepping=stepping,
        )

        session.additional_properties = d
        return session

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
