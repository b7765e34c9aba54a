from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="StepRequest")


@_attrs_define
class StepRequest:
    """`POST /sessions/{id}/step`.

    Attributes:
        steps (int): Ticks to take, 1..=100000.
    """

    steps: int

    def to_dict(self) -> dict[str, Any]:
        steps = self.steps

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "steps": steps,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        steps = d.pop("steps")

        step_request = cls(
            steps=steps,
        )

        return step_request
