from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="UrdfSpec")


@_attrs_define
class UrdfSpec:
    """An arm given as URDF.

    Attributes:
        base_link (str): The link the chain starts from (fixed in the arm's base frame).
        tip_link (str): The link whose frame is the tool (the task's end-effector).
        file (None | str | Unset): `nullspace simulate` only: the URDF file, relative to the scenario file; read into
            `inline` when the scenario is loaded (the server reads no files).
        inline (None | str | Unset): The URDF document (XML text, at most 1 MiB).
    """

    base_link: str
    tip_link: str
    file: None | str | Unset = UNSET
    inline: None | str | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        base_link = self.base_link

        tip_link = self.tip_link

        file: None | str | Unset
        if isinstance(self.file, Unset):
            file = UNSET
        else:
            file = self.file

        inline: None | str | Unset
        if isinstance(self.inline, Unset):
            inline = UNSET
        else:
            inline = self.inline

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "base_link": base_link,
                "tip_link": tip_link,
            }
        )
        if file is not UNSET:
            field_dict["file"] = file
        if inline is not UNSET:
            field_dict["inline"] = inline

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        base_link = d.pop("base_link")

        tip_link = d.pop("tip_link")

        def _parse_file(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        file = _parse_file(d.pop("file", UNSET))

        def _parse_inline(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        inline = _parse_inline(d.pop("inline", UNSET))

        urdf_spec = cls(
            base_link=base_link,
            tip_link=tip_link,
            file=file,
            inline=inline,
        )

        return urdf_spec
