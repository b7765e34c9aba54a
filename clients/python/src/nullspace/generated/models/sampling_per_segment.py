from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="SamplingPerSegment")


@_attrs_define
class SamplingPerSegment:
    """The anchors and n interior points per segment.

    Attributes:
        per_segment (int):
    """

    per_segment: int

    def to_dict(self) -> dict[str, Any]:
        per_segment = self.per_segment

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "per_segment": per_segment,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        per_segment = d.pop("per_segment")

        sampling_per_segment = cls(
            per_segment=per_segment,
        )

        return sampling_per_segment
