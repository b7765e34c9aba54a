from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.step_stopped import StepStopped
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.frame import Frame


T = TypeVar("T", bound="StepResponse")


@_attrs_define
class StepResponse:
    """The answer of a step request.

    Attributes:
        frame (Frame): One control period. `q`, `ee`, `obstacles` and `clearance` are the state at time `t`; `qdot`,
            `d_hat`, `d_min`, `active` and `k` are the planner's decision at `t`, taken against the
            obstacles predicted to `t + Δt` (paper 26–29). No field is ever NaN.
        requested (int): Ticks asked for.
        taken (int): Ticks taken: `requested`, unless the request was stopped.
        stopped (None | StepStopped | Unset):
    """

    frame: Frame
    requested: int
    taken: int
    stopped: None | StepStopped | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        frame = self.frame.to_dict()

        requested = self.requested

        taken = self.taken

        stopped: None | str | Unset
        if isinstance(self.stopped, Unset):
            stopped = UNSET
        elif isinstance(self.stopped, StepStopped):
            stopped = self.stopped.value
        else:
            stopped = self.stopped

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "frame": frame,
                "requested": requested,
                "taken": taken,
            }
        )
        if stopped is not UNSET:
            field_dict["stopped"] = stopped

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.frame import Frame

        d = dict(src_dict)
        frame = Frame.from_dict(d.pop("frame"))

        requested = d.pop("requested")

        taken = d.pop("taken")

        def _parse_stopped(data: object) -> None | StepStopped | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                stopped_type_0 = StepStopped(data)

                return stopped_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | StepStopped | Unset, data)

        stopped = _parse_stopped(d.pop("stopped", UNSET))

        step_response = cls(
            frame=frame,
            requested=requested,
            taken=taken,
            stopped=stopped,
        )

        step_response.additional_properties = d
        return step_response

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
