from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.quaternion_spec import QuaternionSpec


T = TypeVar("T", bound="QuaternionOut")


@_attrs_define
class QuaternionOut:
    """`{"quaternion": {w, x, y, z}}`: a unit quaternion. Schema only.

    Attributes:
        quaternion (QuaternionSpec): A unit quaternion (normalised on input; any size up to 1e6 a component, not zero).
    """

    quaternion: QuaternionSpec
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        quaternion = self.quaternion.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "quaternion": quaternion,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.quaternion_spec import QuaternionSpec

        d = dict(src_dict)
        quaternion = QuaternionSpec.from_dict(d.pop("quaternion"))

        quaternion_out = cls(
            quaternion=quaternion,
        )

        quaternion_out.additional_properties = d
        return quaternion_out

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
