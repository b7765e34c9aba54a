from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="Contact")


@_attrs_define
class Contact:
    """The first tick with clearance ≤ 0.

    Attributes:
        clearance (float): The clearance then, m (≤ 0: penetration depth bound).
        link (str):
        obstacle (str):
        t (float): Time, s.
    """

    clearance: float
    link: str
    obstacle: str
    t: float
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        clearance = self.clearance

        link = self.link

        obstacle = self.obstacle

        t = self.t

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "clearance": clearance,
                "link": link,
                "obstacle": obstacle,
                "t": t,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        clearance = d.pop("clearance")

        link = d.pop("link")

        obstacle = d.pop("obstacle")

        t = d.pop("t")

        contact = cls(
            clearance=clearance,
            link=link,
            obstacle=obstacle,
            t=t,
        )

        contact.additional_properties = d
        return contact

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
