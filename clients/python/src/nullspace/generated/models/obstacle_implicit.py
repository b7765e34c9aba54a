from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.envelope_spec import EnvelopeSpec

if TYPE_CHECKING:
    from ..models.cone_implicit import ConeImplicit
    from ..models.superquadric_implicit import SuperquadricImplicit


T = TypeVar("T", bound="ObstacleImplicit")


@_attrs_define
class ObstacleImplicit:
    """One obstacle's implicit surfaces, as the planner evaluates them now.

    Attributes:
        envelope (EnvelopeSpec): Which superquadric stands for a true solid; a scenario's `planner.envelope` and an
            obstacle's `envelope`.

            - `enclosing`: Scaled to contain the true solid (the default).
            - `paper`: The paper's exponents as they are (does not contain cylinders, cuboids, cones).
        primitives (list[ConeImplicit | SuperquadricImplicit]): One per primitive, in the order of
            `ObstacleSpec.primitives`, each in that primitive's
            frame (its `offset`).
    """

    envelope: EnvelopeSpec
    primitives: list[ConeImplicit | SuperquadricImplicit]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.superquadric_implicit import SuperquadricImplicit

        envelope = self.envelope.value

        primitives = []
        for primitives_item_data in self.primitives:
            primitives_item: dict[str, Any]
            if isinstance(primitives_item_data, SuperquadricImplicit):
                primitives_item = primitives_item_data.to_dict()
            else:
                primitives_item = primitives_item_data.to_dict()

            primitives.append(primitives_item)

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "envelope": envelope,
                "primitives": primitives,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.cone_implicit import ConeImplicit
        from ..models.superquadric_implicit import SuperquadricImplicit

        d = dict(src_dict)
        envelope = EnvelopeSpec(d.pop("envelope"))

        primitives = []
        _primitives = d.pop("primitives")
        for primitives_item_data in _primitives:

            def _parse_primitives_item(
                data: object,
            ) -> ConeImplicit | SuperquadricImplicit:
                try:
                    if not isinstance(data, dict):
                        raise TypeError()
                    componentsschemas_primitive_implicit_superquadric_implicit = (
                        SuperquadricImplicit.from_dict(data)
                    )

                    return componentsschemas_primitive_implicit_superquadric_implicit
                except (TypeError, ValueError, AttributeError, KeyError):
                    pass
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_primitive_implicit_cone_implicit = (
                    ConeImplicit.from_dict(data)
                )

                return componentsschemas_primitive_implicit_cone_implicit

            primitives_item = _parse_primitives_item(primitives_item_data)

            primitives.append(primitives_item)

        obstacle_implicit = cls(
            envelope=envelope,
            primitives=primitives,
        )

        obstacle_implicit.additional_properties = d
        return obstacle_implicit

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
