from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.base_mode import BaseMode
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.mass_properties_spec import MassPropertiesSpec
    from ..models.pose_spec import PoseSpec


T = TypeVar("T", bound="BaseSpec")


@_attrs_define
class BaseSpec:
    """The base of the arm: fixed, or free-floating (a space robot whose base moves in reaction to
    the arm under zero total momentum, paper eq. 3; see docs/free_floating_sim.md).

        Attributes:
            mode (BaseMode): How the base moves.

                - `fixed`: The base does not move; the inertial frame is DH frame 0.
                - `free_floating`: The base floats freely: the planner uses the generalised Jacobian J_g and the base pose is
                integrated from momentum conservation.
            initial_pose (None | PoseSpec | Unset): Free-floating only: initial pose of the base centre-of-mass frame in the
                inertial frame.
                Default: the pose that puts the arm's mount (DH frame 0) at the inertial origin, unrotated,
                so that a fixed-base scenario's coordinates mean the same at t = 0.
            mass_properties (MassPropertiesSpec | None | Unset): Free-floating only: mass properties of base and links.
                Default: the paper's model.
    """

    mode: BaseMode
    initial_pose: None | PoseSpec | Unset = UNSET
    mass_properties: MassPropertiesSpec | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.mass_properties_spec import MassPropertiesSpec
        from ..models.pose_spec import PoseSpec

        mode = self.mode.value

        initial_pose: dict[str, Any] | None | Unset
        if isinstance(self.initial_pose, Unset):
            initial_pose = UNSET
        elif isinstance(self.initial_pose, PoseSpec):
            initial_pose = self.initial_pose.to_dict()
        else:
            initial_pose = self.initial_pose

        mass_properties: dict[str, Any] | None | Unset
        if isinstance(self.mass_properties, Unset):
            mass_properties = UNSET
        elif isinstance(self.mass_properties, MassPropertiesSpec):
            mass_properties = self.mass_properties.to_dict()
        else:
            mass_properties = self.mass_properties

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "mode": mode,
            }
        )
        if initial_pose is not UNSET:
            field_dict["initial_pose"] = initial_pose
        if mass_properties is not UNSET:
            field_dict["mass_properties"] = mass_properties

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.mass_properties_spec import MassPropertiesSpec
        from ..models.pose_spec import PoseSpec

        d = dict(src_dict)
        mode = BaseMode(d.pop("mode"))

        def _parse_initial_pose(data: object) -> None | PoseSpec | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                initial_pose_type_0 = PoseSpec.from_dict(data)

                return initial_pose_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | PoseSpec | Unset, data)

        initial_pose = _parse_initial_pose(d.pop("initial_pose", UNSET))

        def _parse_mass_properties(data: object) -> MassPropertiesSpec | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                mass_properties_type_0 = MassPropertiesSpec.from_dict(data)

                return mass_properties_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(MassPropertiesSpec | None | Unset, data)

        mass_properties = _parse_mass_properties(d.pop("mass_properties", UNSET))

        base_spec = cls(
            mode=mode,
            initial_pose=initial_pose,
            mass_properties=mass_properties,
        )

        return base_spec
