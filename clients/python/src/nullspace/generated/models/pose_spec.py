from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.orientation_euler_xyz import OrientationEulerXyz
    from ..models.orientation_euler_zyx import OrientationEulerZyx
    from ..models.orientation_quaternion import OrientationQuaternion


T = TypeVar("T", bound="PoseSpec")


@_attrs_define
class PoseSpec:
    """A pose: position (m) and orientation, in the base frame unless said otherwise.

    Attributes:
        orientation (OrientationEulerXyz | OrientationEulerZyx | OrientationQuaternion | Unset): An orientation, one of
            three tagged forms (radians).
        position (list[float] | Unset): Position, m, each coordinate within 10 km.
    """

    orientation: (
        OrientationEulerXyz | OrientationEulerZyx | OrientationQuaternion | Unset
    ) = UNSET
    position: list[float] | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.orientation_euler_xyz import OrientationEulerXyz
        from ..models.orientation_quaternion import OrientationQuaternion

        orientation: dict[str, Any] | Unset
        if isinstance(self.orientation, Unset):
            orientation = UNSET
        elif isinstance(self.orientation, OrientationQuaternion) or isinstance(
            self.orientation, OrientationEulerXyz
        ):
            orientation = self.orientation.to_dict()
        else:
            orientation = self.orientation.to_dict()

        position: list[float] | Unset = UNSET
        if not isinstance(self.position, Unset):
            position = self.position

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if orientation is not UNSET:
            field_dict["orientation"] = orientation
        if position is not UNSET:
            field_dict["position"] = position

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.orientation_euler_xyz import OrientationEulerXyz
        from ..models.orientation_euler_zyx import OrientationEulerZyx
        from ..models.orientation_quaternion import OrientationQuaternion

        d = dict(src_dict)

        def _parse_orientation(
            data: object,
        ) -> OrientationEulerXyz | OrientationEulerZyx | OrientationQuaternion | Unset:
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_orientation_orientation_quaternion = (
                    OrientationQuaternion.from_dict(data)
                )

                return componentsschemas_orientation_orientation_quaternion
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_orientation_orientation_euler_xyz = (
                    OrientationEulerXyz.from_dict(data)
                )

                return componentsschemas_orientation_orientation_euler_xyz
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_orientation_orientation_euler_zyx = (
                OrientationEulerZyx.from_dict(data)
            )

            return componentsschemas_orientation_orientation_euler_zyx

        orientation = _parse_orientation(d.pop("orientation", UNSET))

        position = cast(list[float], d.pop("position", UNSET))

        pose_spec = cls(
            orientation=orientation,
            position=position,
        )

        return pose_spec
