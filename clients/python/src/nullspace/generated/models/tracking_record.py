from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

T = TypeVar("T", bound="TrackingRecord")


@_attrs_define
class TrackingRecord:
    """The tracking record of a run so far: how far and how long the end-effector was off its target.

    Attributes:
        max_error (float): The largest position error so far, m.
        time_off_task (float): Time with the position error above 1 cm so far, s.
        off_task_since (float | None | Unset): When the excursion under way began (the error passed 1 cm and has not yet
            come back to
            1 mm), s; null when on task.
        time_to_recover (float | None | Unset): The longest completed excursion: from the error passing 1 cm to its
            return to within
            1 mm, s; null while none has completed.
    """

    max_error: float
    time_off_task: float
    off_task_since: float | None | Unset = UNSET
    time_to_recover: float | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        max_error = self.max_error

        time_off_task = self.time_off_task

        off_task_since: float | None | Unset
        if isinstance(self.off_task_since, Unset):
            off_task_since = UNSET
        else:
            off_task_since = self.off_task_since

        time_to_recover: float | None | Unset
        if isinstance(self.time_to_recover, Unset):
            time_to_recover = UNSET
        else:
            time_to_recover = self.time_to_recover

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "max_error": max_error,
                "time_off_task": time_off_task,
            }
        )
        if off_task_since is not UNSET:
            field_dict["off_task_since"] = off_task_since
        if time_to_recover is not UNSET:
            field_dict["time_to_recover"] = time_to_recover

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        max_error = d.pop("max_error")

        time_off_task = d.pop("time_off_task")

        def _parse_off_task_since(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        off_task_since = _parse_off_task_since(d.pop("off_task_since", UNSET))

        def _parse_time_to_recover(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        time_to_recover = _parse_time_to_recover(d.pop("time_to_recover", UNSET))

        tracking_record = cls(
            max_error=max_error,
            time_off_task=time_off_task,
            off_task_since=off_task_since,
            time_to_recover=time_to_recover,
        )

        tracking_record.additional_properties = d
        return tracking_record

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
