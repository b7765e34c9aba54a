from __future__ import annotations

from collections.abc import Mapping
from typing import (
    TYPE_CHECKING,
    Any,
    Literal,
    Self,
    TypeVar,
    cast,
)

from attrs import define as _attrs_define

if TYPE_CHECKING:
    from ..models.twist_segment import TwistSegment


T = TypeVar("T", bound="MotionPiecewise")


@_attrs_define
class MotionPiecewise:
    """A piecewise-constant twist; the last segment lasts forever.

    Attributes:
        segments (list[TwistSegment]): Segments in time order, the first at t = 0.
        type_ (Literal['piecewise']):
    """

    segments: list[TwistSegment]
    type_: Literal["piecewise"]

    def to_dict(self) -> dict[str, Any]:
        segments = []
        for segments_item_data in self.segments:
            segments_item = segments_item_data.to_dict()
            segments.append(segments_item)

        type_ = self.type_

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "segments": segments,
                "type": type_,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.twist_segment import TwistSegment

        d = dict(src_dict)
        segments = []
        _segments = d.pop("segments")
        for segments_item_data in _segments:
            segments_item = TwistSegment.from_dict(segments_item_data)

            segments.append(segments_item)

        type_ = cast(Literal["piecewise"], d.pop("type"))
        if type_ != "piecewise":
            raise ValueError(f"type must match const 'piecewise', got '{type_}'")

        motion_piecewise = cls(
            segments=segments,
            type_=type_,
        )

        return motion_piecewise
