from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

T = TypeVar("T", bound="JointsRequest")


@_attrs_define
class JointsRequest:
    """`PUT /sessions/{id}/joints`.

    Attributes:
        q (list[float]): Measured Θ, rad, one per joint of the session's arm, used from the next tick; each within ±100.
    """

    q: list[float]

    def to_dict(self) -> dict[str, Any]:
        q = self.q

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "q": q,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        q = cast(list[float], d.pop("q"))

        joints_request = cls(
            q=q,
        )

        return joints_request
