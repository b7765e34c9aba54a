from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.frame import Frame


T = TypeVar("T", bound="SessionHistory")


@_attrs_define
class SessionHistory:
    """The answer of `GET /sessions/{id}/history`.

    Attributes:
        capacity (int): Most frames kept before thinning.
        frames (list[Frame]): The kept frames in step order, each as the stream sends it, ending with the current
            frame; empty before the first tick (and after a reset).
        steps (int): Steps the session has taken (its current frame is step `steps − 1`).
        stride (int): Spacing of the kept frames, in steps (a power of two; 1 until the history fills).
    """

    capacity: int
    frames: list[Frame]
    steps: int
    stride: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        capacity = self.capacity

        frames = []
        for frames_item_data in self.frames:
            frames_item = frames_item_data.to_dict()
            frames.append(frames_item)

        steps = self.steps

        stride = self.stride

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "capacity": capacity,
                "frames": frames,
                "steps": steps,
                "stride": stride,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.frame import Frame

        d = dict(src_dict)
        capacity = d.pop("capacity")

        frames = []
        _frames = d.pop("frames")
        for frames_item_data in _frames:
            frames_item = Frame.from_dict(frames_item_data)

            frames.append(frames_item)

        steps = d.pop("steps")

        stride = d.pop("stride")

        session_history = cls(
            capacity=capacity,
            frames=frames,
            steps=steps,
            stride=stride,
        )

        session_history.additional_properties = d
        return session_history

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
