from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.contact import Contact
    from ..models.ee_error import EeError
    from ..models.summary_obstacles import SummaryObstacles
    from ..models.tracking_record import TrackingRecord


T = TypeVar("T", bound="Summary")


@_attrs_define
class Summary:
    """What `summary.json` holds.

    Attributes:
        alarm_steps (int): Ticks with the alarm raised.
        avoidance (bool): Whether the null-space avoidance was on.
        dt (float): Δt, s.
        engaged_steps (int): Ticks with k > 0 (avoidance engaged).
        final_ee_error (EeError): Norms of the tracking error.
        max_ee_error_position (float): Largest position tracking error, m.
        name (str): Scenario name.
        obstacles (SummaryObstacles): Per obstacle.
        prediction_fallbacks (int): Ticks where the paper's Euler prediction fell back to the exact rule.
        simulated_time (float): Simulated time, s.
        steps (int): Ticks simulated.
        steps_per_s (float): Ticks per wall-clock second.
        tracking (TrackingRecord): The tracking record of a run so far: how far and how long the end-effector was off
            its target.
        wall_time_s (float): Wall-clock time of the loop (and the writing), s.
        first_alarm_reason (None | str | Unset): Why the alarm was first raised.
        first_alarm_t (float | None | Unset): First time the alarm was raised, s.
        first_contact (Contact | None | Unset): First tick with clearance ≤ 0, if any.
        min_d_min (float | None | Unset): Least d̂_min over the run (null without obstacles).
    """

    alarm_steps: int
    avoidance: bool
    dt: float
    engaged_steps: int
    final_ee_error: EeError
    max_ee_error_position: float
    name: str
    obstacles: SummaryObstacles
    prediction_fallbacks: int
    simulated_time: float
    steps: int
    steps_per_s: float
    tracking: TrackingRecord
    wall_time_s: float
    first_alarm_reason: None | str | Unset = UNSET
    first_alarm_t: float | None | Unset = UNSET
    first_contact: Contact | None | Unset = UNSET
    min_d_min: float | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.contact import Contact

        alarm_steps = self.alarm_steps

        avoidance = self.avoidance

        dt = self.dt

        engaged_steps = self.engaged_steps

        final_ee_error = self.final_ee_error.to_dict()

        max_ee_error_position = self.max_ee_error_position

        name = self.name

        obstacles = self.obstacles.to_dict()

        prediction_fallbacks = self.prediction_fallbacks

        simulated_time = self.simulated_time

        steps = self.steps

        steps_per_s = self.steps_per_s

        tracking = self.tracking.to_dict()

        wall_time_s = self.wall_time_s

        first_alarm_reason: None | str | Unset
        if isinstance(self.first_alarm_reason, Unset):
            first_alarm_reason = UNSET
        else:
            first_alarm_reason = self.first_alarm_reason

        first_alarm_t: float | None | Unset
        if isinstance(self.first_alarm_t, Unset):
            first_alarm_t = UNSET
        else:
            first_alarm_t = self.first_alarm_t

        first_contact: dict[str, Any] | None | Unset
        if isinstance(self.first_contact, Unset):
            first_contact = UNSET
        elif isinstance(self.first_contact, Contact):
            first_contact = self.first_contact.to_dict()
        else:
            first_contact = self.first_contact

        min_d_min: float | None | Unset
        if isinstance(self.min_d_min, Unset):
            min_d_min = UNSET
        else:
            min_d_min = self.min_d_min

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "alarm_steps": alarm_steps,
                "avoidance": avoidance,
                "dt": dt,
                "engaged_steps": engaged_steps,
                "final_ee_error": final_ee_error,
                "max_ee_error_position": max_ee_error_position,
                "name": name,
                "obstacles": obstacles,
                "prediction_fallbacks": prediction_fallbacks,
                "simulated_time": simulated_time,
                "steps": steps,
                "steps_per_s": steps_per_s,
                "tracking": tracking,
                "wall_time_s": wall_time_s,
            }
        )
        if first_alarm_reason is not UNSET:
            field_dict["first_alarm_reason"] = first_alarm_reason
        if first_alarm_t is not UNSET:
            field_dict["first_alarm_t"] = first_alarm_t
        if first_contact is not UNSET:
            field_dict["first_contact"] = first_contact
        if min_d_min is not UNSET:
            field_dict["min_d_min"] = min_d_min

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.contact import Contact
        from ..models.ee_error import EeError
        from ..models.summary_obstacles import SummaryObstacles
        from ..models.tracking_record import TrackingRecord

        d = dict(src_dict)
        alarm_steps = d.pop("alarm_steps")

        avoidance = d.pop("avoidance")

        dt = d.pop("dt")

        engaged_steps = d.pop("engaged_steps")

        final_ee_error = EeError.from_dict(d.pop("final_ee_error"))

        max_ee_error_position = d.pop("max_ee_error_position")

        name = d.pop("name")

        obstacles = SummaryObstacles.from_dict(d.pop("obstacles"))

        prediction_fallbacks = d.pop("prediction_fallbacks")

        simulated_time = d.pop("simulated_time")

        steps = d.pop("steps")

        steps_per_s = d.pop("steps_per_s")

        tracking = TrackingRecord.from_dict(d.pop("tracking"))

        wall_time_s = d.pop("wall_time_s")

        def _parse_first_alarm_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        first_alarm_reason = _parse_first_alarm_reason(
            d.pop("first_alarm_reason", UNSET)
        )

        def _parse_first_alarm_t(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        first_alarm_t = _parse_first_alarm_t(d.pop("first_alarm_t", UNSET))

        def _parse_first_contact(data: object) -> Contact | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                first_contact_type_0 = Contact.from_dict(data)

                return first_contact_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(Contact | None | Unset, data)

        first_contact = _parse_first_contact(d.pop("first_contact", UNSET))

        def _parse_min_d_min(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        min_d_min = _parse_min_d_min(d.pop("min_d_min", UNSET))

        summary = cls(
            alarm_steps=alarm_steps,
            avoidance=avoidance,
            dt=dt,
            engaged_steps=engaged_steps,
            final_ee_error=final_ee_error,
            max_ee_error_position=max_ee_error_position,
            name=name,
            obstacles=obstacles,
            prediction_fallbacks=prediction_fallbacks,
            simulated_time=simulated_time,
            steps=steps,
            steps_per_s=steps_per_s,
            tracking=tracking,
            wall_time_s=wall_time_s,
            first_alarm_reason=first_alarm_reason,
            first_alarm_t=first_alarm_t,
            first_contact=first_contact,
            min_d_min=min_d_min,
        )

        summary.additional_properties = d
        return summary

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
