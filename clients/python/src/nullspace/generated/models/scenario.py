from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.arm_spec import ArmSpec
    from ..models.base_spec import BaseSpec
    from ..models.obstacle_spec import ObstacleSpec
    from ..models.planner_spec import PlannerSpec
    from ..models.target_spec import TargetSpec


T = TypeVar("T", bound="Scenario")


@_attrs_define
class Scenario:
    """A whole simulation: the arm, its start, the target, the obstacles, the planner and the duration.

    Attributes:
        duration (float): Simulated time, s, in (0, 1e9] (and at most 10⁶ ticks of `planner.dt`).
        initial_joints (list[float]): Θ0, rad, one per joint of the arm, each within ±100.
        name (str): A short name (reports, figure titles), at most 200 characters.
        target (TargetSpec): What the end-effector follows: a pose that moves (constant twist, piecewise, or waypoints).
        arm (ArmSpec | Unset): The arm: a DH chain of 6 to 12 revolute joints and the anchors its link segments join. A
            7-joint chain keeps the paper's anchors O S E1 E2 W T (five segments, even for another
            7-row table); any other chain gets anchors from its table: the base O, then the origin oᵢ of
            every frame that moves away from the last, preceded by the bend eᵢ = o_{i−1} + dᵢ·z_{i−1}
            of a link with both d and a (`link_names` lists the segments: O-o1, o1-o2…). A URDF arm
            (`urdf`, instead of `dh`) takes its chain, capsules and limits from the document
            (docs/urdf.md).
        base (BaseSpec | Unset): The base of the arm: fixed, or free-floating (a space robot whose base moves in
            reaction to
            the arm under zero total momentum, paper eq. 3; see docs/free_floating_sim.md).
        description (None | str | Unset): Free text: what the scenario shows, what its source does not give.
        obstacles (list[ObstacleSpec] | Unset): The obstacles, in report order.
        planner (PlannerSpec | Unset): Planner and loop settings.
    """

    duration: float
    initial_joints: list[float]
    name: str
    target: TargetSpec
    arm: ArmSpec | Unset = UNSET
    base: BaseSpec | Unset = UNSET
    description: None | str | Unset = UNSET
    obstacles: list[ObstacleSpec] | Unset = UNSET
    planner: PlannerSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        duration = self.duration

        initial_joints = self.initial_joints

        name = self.name

        target = self.target.to_dict()

        arm: dict[str, Any] | Unset = UNSET
        if not isinstance(self.arm, Unset):
            arm = self.arm.to_dict()

        base: dict[str, Any] | Unset = UNSET
        if not isinstance(self.base, Unset):
            base = self.base.to_dict()

        description: None | str | Unset
        if isinstance(self.description, Unset):
            description = UNSET
        else:
            description = self.description

        obstacles: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.obstacles, Unset):
            obstacles = []
            for obstacles_item_data in self.obstacles:
                obstacles_item = obstacles_item_data.to_dict()
                obstacles.append(obstacles_item)

        planner: dict[str, Any] | Unset = UNSET
        if not isinstance(self.planner, Unset):
            planner = self.planner.to_dict()

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "duration": duration,
                "initial_joints": initial_joints,
                "name": name,
                "target": target,
            }
        )
        if arm is not UNSET:
            field_dict["arm"] = arm
        if base is not UNSET:
            field_dict["base"] = base
        if description is not UNSET:
            field_dict["description"] = description
        if obstacles is not UNSET:
            field_dict["obstacles"] = obstacles
        if planner is not UNSET:
            field_dict["planner"] = planner

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.arm_spec import ArmSpec
        from ..models.base_spec import BaseSpec
        from ..models.obstacle_spec import ObstacleSpec
        from ..models.planner_spec import PlannerSpec
        from ..models.target_spec import TargetSpec

        d = dict(src_dict)
        duration = d.pop("duration")

        initial_joints = cast(list[float], d.pop("initial_joints"))

        name = d.pop("name")

        target = TargetSpec.from_dict(d.pop("target"))

        _arm = d.pop("arm", UNSET)
        arm: ArmSpec | Unset
        if isinstance(_arm, Unset):
            arm = UNSET
        else:
            arm = ArmSpec.from_dict(_arm)

        _base = d.pop("base", UNSET)
        base: BaseSpec | Unset
        if isinstance(_base, Unset):
            base = UNSET
        else:
            base = BaseSpec.from_dict(_base)

        def _parse_description(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        description = _parse_description(d.pop("description", UNSET))

        _obstacles = d.pop("obstacles", UNSET)
        obstacles: list[ObstacleSpec] | Unset = UNSET
        if _obstacles is not UNSET:
            obstacles = []
            for obstacles_item_data in _obstacles:
                obstacles_item = ObstacleSpec.from_dict(obstacles_item_data)

                obstacles.append(obstacles_item)

        _planner = d.pop("planner", UNSET)
        planner: PlannerSpec | Unset
        if isinstance(_planner, Unset):
            planner = UNSET
        else:
            planner = PlannerSpec.from_dict(_planner)

        scenario = cls(
            duration=duration,
            initial_joints=initial_joints,
            name=name,
            target=target,
            arm=arm,
            base=base,
            description=description,
            obstacles=obstacles,
            planner=planner,
        )

        return scenario
