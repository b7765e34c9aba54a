from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.base_body_spec import BaseBodySpec
    from ..models.link_mass_spec import LinkMassSpec
    from ..models.pose_spec import PoseSpec


T = TypeVar("T", bound="MassPropertiesSpec")


@_attrs_define
class MassPropertiesSpec:
    """Mass properties of a free-floating robot; every part defaults to the paper default's.

    Attributes:
        base (BaseBodySpec | None | Unset): The base body. Default: 3000 kg uniform box 2.4 × 2.4 × 3.0 m.
        links (list[LinkMassSpec] | None | Unset): Links 1..n in order, one per joint. Default (the paper's 7-joint arm
            only): the
            thin-tube links of the paper default.
        mount (None | PoseSpec | Unset): Pose of the arm's mount (DH frame 0) in the base centre-of-mass frame
            (`T_b_mount`).
            Default: position (0, 0, 1.5) m, no rotation.
    """

    base: BaseBodySpec | None | Unset = UNSET
    links: list[LinkMassSpec] | None | Unset = UNSET
    mount: None | PoseSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.base_body_spec import BaseBodySpec
        from ..models.pose_spec import PoseSpec

        base: dict[str, Any] | None | Unset
        if isinstance(self.base, Unset):
            base = UNSET
        elif isinstance(self.base, BaseBodySpec):
            base = self.base.to_dict()
        else:
            base = self.base

        links: list[dict[str, Any]] | None | Unset
        if isinstance(self.links, Unset):
            links = UNSET
        elif isinstance(self.links, list):
            links = []
            for links_type_0_item_data in self.links:
                links_type_0_item = links_type_0_item_data.to_dict()
                links.append(links_type_0_item)

        else:
            links = self.links

        mount: dict[str, Any] | None | Unset
        if isinstance(self.mount, Unset):
            mount = UNSET
        elif isinstance(self.mount, PoseSpec):
            mount = self.mount.to_dict()
        else:
            mount = self.mount

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if base is not UNSET:
            field_dict["base"] = base
        if links is not UNSET:
            field_dict["links"] = links
        if mount is not UNSET:
            field_dict["mount"] = mount

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.base_body_spec import BaseBodySpec
        from ..models.link_mass_spec import LinkMassSpec
        from ..models.pose_spec import PoseSpec

        d = dict(src_dict)

        def _parse_base(data: object) -> BaseBodySpec | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                base_type_0 = BaseBodySpec.from_dict(data)

                return base_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(BaseBodySpec | None | Unset, data)

        base = _parse_base(d.pop("base", UNSET))

        def _parse_links(data: object) -> list[LinkMassSpec] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                links_type_0 = []
                _links_type_0 = data
                for links_type_0_item_data in _links_type_0:
                    links_type_0_item = LinkMassSpec.from_dict(links_type_0_item_data)

                    links_type_0.append(links_type_0_item)

                return links_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[LinkMassSpec] | None | Unset, data)

        links = _parse_links(d.pop("links", UNSET))

        def _parse_mount(data: object) -> None | PoseSpec | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                mount_type_0 = PoseSpec.from_dict(data)

                return mount_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | PoseSpec | Unset, data)

        mount = _parse_mount(d.pop("mount", UNSET))

        mass_properties_spec = cls(
            base=base,
            links=links,
            mount=mount,
        )

        return mass_properties_spec
