from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

if TYPE_CHECKING:
    from ..models.quaternion_spec import QuaternionSpec


T = TypeVar("T", bound="OrientationQuaternion")


@_attrs_define
class OrientationQuaternion:
    """A unit quaternion.

    Attributes:
        quaternion (QuaternionSpec): A unit quaternion (normalised on input; any size up to 1e6 a component, not zero).
    """

    quaternion: QuaternionSpec

    def to_dict(self) -> dict[str, Any]:
        quaternion = self.quaternion.to_dict()

        field_dict: dict[str, Any] = {}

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

        orientation_quaternion = cls(
            quaternion=quaternion,
        )

        return orientation_quaternion
