from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

T = TypeVar("T", bound="JointLimitFrame")


@_attrs_define
class JointLimitFrame:
    """The joint closest to its position limit (`arm.joint_limits`), in a Frame.

    Attributes:
        joint (int): Its index in `q` (0-based).
        margin (float): min(q − lower, upper − q) of that joint at Θ, rad (≥ 0: the stops hold).
        held (int | None | Unset): The joint whose stop cut the planned rate this tick (the first; 0-based); null when
            no
            stop acted.
    """

    joint: int
    margin: float
    held: int | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        joint = self.joint

        margin = self.margin

        held: int | None | Unset
        if isinstance(self.held, Unset):
            held = UNSET
        else:
            held = self.held

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "joint": joint,
                "margin": margin,
            }
        )
        if held is not UNSET:
            field_dict["held"] = held

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        joint = d.pop("joint")

        margin = d.pop("margin")

        def _parse_held(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        held = _parse_held(d.pop("held", UNSET))

        joint_limit_frame = cls(
            joint=joint,
            margin=margin,
            held=held,
        )

        joint_limit_frame.additional_properties = d
        return joint_limit_frame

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
