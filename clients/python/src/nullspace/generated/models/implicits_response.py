from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.implicits_response_implicits import ImplicitsResponseImplicits


T = TypeVar("T", bound="ImplicitsResponse")


@_attrs_define
class ImplicitsResponse:
    """`POST /implicits`.

    Attributes:
        implicits (ImplicitsResponseImplicits): As `Session.implicits`: per obstacle id (scenario order), one per
            primitive.
    """

    implicits: ImplicitsResponseImplicits
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        implicits = self.implicits.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "implicits": implicits,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.implicits_response_implicits import ImplicitsResponseImplicits

        d = dict(src_dict)
        implicits = ImplicitsResponseImplicits.from_dict(d.pop("implicits"))

        implicits_response = cls(
            implicits=implicits,
        )

        implicits_response.additional_properties = d
        return implicits_response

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
