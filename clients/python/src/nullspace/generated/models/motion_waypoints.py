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
    from ..models.waypoint import Waypoint


T = TypeVar("T", bound="MotionWaypoints")


@_attrs_define
class MotionWaypoints:
    """Time-stamped poses, linear in position and slerp in rotation between them; held before the
    first and after the last. `pose` of the body is then not used (it may be omitted).

        Attributes:
            type_ (Literal['waypoints']):
            waypoints (list[Waypoint]): At least one, times strictly increasing.
    """

    type_: Literal["waypoints"]
    waypoints: list[Waypoint]

    def to_dict(self) -> dict[str, Any]:
        type_ = self.type_

        waypoints = []
        for waypoints_item_data in self.waypoints:
            waypoints_item = waypoints_item_data.to_dict()
            waypoints.append(waypoints_item)

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "type": type_,
                "waypoints": waypoints,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.waypoint import Waypoint

        d = dict(src_dict)
        type_ = cast(Literal["waypoints"], d.pop("type"))
        if type_ != "waypoints":
            raise ValueError(f"type must match const 'waypoints', got '{type_}'")

        waypoints = []
        _waypoints = d.pop("waypoints")
        for waypoints_item_data in _waypoints:
            waypoints_item = Waypoint.from_dict(waypoints_item_data)

            waypoints.append(waypoints_item)

        motion_waypoints = cls(
            type_=type_,
            waypoints=waypoints,
        )

        return motion_waypoints
