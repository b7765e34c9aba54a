from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="SimulateHeader")


@_attrs_define
class SimulateHeader:
    """The first line of a `POST /simulate` answer in JSON Lines (`{"header": …}`): what the
    Frame lines after it hold.

        Attributes:
            dt (float): Control period, s.
            key_points (list[str]): Key point names, in the order of `Frame.key_points`.
            links (list[str]): Link segment names: `Frame.link_points` consecutive pairs.
            name (str): The scenario's name.
            steps (int): Ticks the run takes (Frame lines that follow).
    """

    dt: float
    key_points: list[str]
    links: list[str]
    name: str
    steps: int
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        dt = self.dt

        key_points = self.key_points

        links = self.links

        name = self.name

        steps = self.steps

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "dt": dt,
                "key_points": key_points,
                "links": links,
                "name": name,
                "steps": steps,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        dt = d.pop("dt")

        key_points = cast(list[str], d.pop("key_points"))

        links = cast(list[str], d.pop("links"))

        name = d.pop("name")

        steps = d.pop("steps")

        simulate_header = cls(
            dt=dt,
            key_points=key_points,
            links=links,
            name=name,
            steps=steps,
        )

        simulate_header.additional_properties = d
        return simulate_header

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
