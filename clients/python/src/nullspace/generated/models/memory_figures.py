from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="MemoryFigures")


@_attrs_define
class MemoryFigures:
    """The figures of a refusal by the memory budget: the 507 body's
    `error.memory`.

        Attributes:
            budget_bytes (int): The budget, bytes (`serve --memory-budget`).
            requested_bytes (int): What the refused request would have added, bytes (a create: the session's estimate).
            reserved_bytes (int): Reserved by the live sessions now, bytes.
    """

    budget_bytes: int
    requested_bytes: int
    reserved_bytes: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        budget_bytes = self.budget_bytes

        requested_bytes = self.requested_bytes

        reserved_bytes = self.reserved_bytes

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "budget_bytes": budget_bytes,
                "requested_bytes": requested_bytes,
                "reserved_bytes": reserved_bytes,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        budget_bytes = d.pop("budget_bytes")

        requested_bytes = d.pop("requested_bytes")

        reserved_bytes = d.pop("reserved_bytes")

        memory_figures = cls(
            budget_bytes=budget_bytes,
            requested_bytes=requested_bytes,
            reserved_bytes=reserved_bytes,
        )

        memory_figures.additional_properties = d
        return memory_figures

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
