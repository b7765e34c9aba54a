from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="ObstacleSummary")


@_attrs_define
class ObstacleSummary:
    """Extremes of one obstacle over a run.

    Attributes:
        min_clearance (float): Least clearance, m.
        min_clearance_link (str):
        min_clearance_point (str):
        min_clearance_t (float): When, s.
        min_d_hat (float): Least d̂.
        min_d_hat_point (str):
        min_d_hat_t (float): When, s.
    """

    min_clearance: float
    min_clearance_link: str
    min_clearance_point: str
    min_clearance_t: float
    min_d_hat: float
    min_d_hat_point: str
    min_d_hat_t: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        min_clearance = self.min_clearance

        min_clearance_link = self.min_clearance_link

        min_clearance_point = self.min_clearance_point

        min_clearance_t = self.min_clearance_t

        min_d_hat = self.min_d_hat

        min_d_hat_point = self.min_d_hat_point

        min_d_hat_t = self.min_d_hat_t

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "min_clearance": min_clearance,
                "min_clearance_link": min_clearance_link,
                "min_clearance_point": min_clearance_point,
                "min_clearance_t": min_clearance_t,
                "min_d_hat": min_d_hat,
                "min_d_hat_point": min_d_hat_point,
                "min_d_hat_t": min_d_hat_t,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        min_clearance = d.pop("min_clearance")

        min_clearance_link = d.pop("min_clearance_link")

        min_clearance_point = d.pop("min_clearance_point")

        min_clearance_t = d.pop("min_clearance_t")

        min_d_hat = d.pop("min_d_hat")

        min_d_hat_point = d.pop("min_d_hat_point")

        min_d_hat_t = d.pop("min_d_hat_t")

        obstacle_summary = cls(
            min_clearance=min_clearance,
            min_clearance_link=min_clearance_link,
            min_clearance_point=min_clearance_point,
            min_clearance_t=min_clearance_t,
            min_d_hat=min_d_hat,
            min_d_hat_point=min_d_hat_point,
            min_d_hat_t=min_d_hat_t,
        )

        obstacle_summary.additional_properties = d
        return obstacle_summary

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
