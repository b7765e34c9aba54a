from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.active_point import ActivePoint
    from ..models.base_frame import BaseFrame
    from ..models.ee_error import EeError
    from ..models.frame_clearance import FrameClearance
    from ..models.frame_clearance_link import FrameClearanceLink
    from ..models.frame_d_hat import FrameDHat
    from ..models.frame_d_hat_point import FrameDHatPoint
    from ..models.frame_obstacles import FrameObstacles
    from ..models.joint_limit_frame import JointLimitFrame
    from ..models.pose_out import PoseOut
    from ..models.safety_frame import SafetyFrame
    from ..models.tracking_record import TrackingRecord


T = TypeVar("T", bound="Frame")


@_attrs_define
class Frame:
    """One control period. `q`, `ee`, `obstacles` and `clearance` are the state at time `t`; `qdot`,
    `d_hat`, `d_min`, `active` and `k` are the planner's decision at `t`, taken against the
    obstacles predicted to `t + Δt` (paper 26–29). No field is ever NaN.

        Attributes:
            alarm (bool): A contact, or one that no motion within the arm's limits can avoid any more (the predictive
                guard); with the supervisor, also d̂_min ≤ 0 or a halt.
            clearance (FrameClearance): Exact clearance per obstacle between the link capsules and the true solids, m
                (values at or
                above `planner.clearance_range` are broad-phase lower bounds).
            clearance_link (FrameClearanceLink): Per obstacle: the link segment of the least clearance.
            d_hat (FrameDHat): d̂ per obstacle (against the predicted poses).
            d_hat_point (FrameDHatPoint): Per obstacle: the key point closest in the pseudo-distance sense.
            damping (float): Damping μ of the pseudo-inverse (0 = exact).
            ee (PoseOut): A pose as a Frame reports it: a position and a unit quaternion, without the bounds a scenario's
                inputs must keep (a body moving on its twist may leave that region). Schema only.
            ee_error (EeError): Norms of the tracking error.
            k (float): The adaptive gain k [36].
            obstacles (FrameObstacles): Obstacle poses at t.
            q (list[float]): Θ, rad, one per joint.
            qdot (list[float]): Θ̇, rad/s, one per joint.
            rate_scale (float): Factor (≤ 1) applied to Θ̇ for the joint-rate limits.
            safety (SafetyFrame): The supervisor's state in a Frame: `ok`, `avoiding`, `decelerating`, `halted` or
                `collision`,
                the task scale α, and the threat that set it.
            sigma_min (float): σ_min of the tool Jacobian.
            step (int): Index of the control period (t = step·Δt).
            t (float): Time, s.
            target (PoseOut): A pose as a Frame reports it: a position and a unit quaternion, without the bounds a
                scenario's
                inputs must keep (a body moving on its twist may leave that region). Schema only.
            active (ActivePoint | None | Unset): Active obstacle and key point; null without obstacles.
            alarm_reason (None | str | Unset): Why the alarm is raised, for operators; null without an alarm.
            base (BaseFrame | None | Unset): The free-floating base at t (inertial frame); null for a fixed base.
            d_min (float | None | Unset): d̂_min; null without obstacles.
            joint_limit (JointLimitFrame | None | Unset): The joint closest to its position limit at Θ; absent when the arm
                has no limits.
            key_points (list[list[float]] | Unset): Key points at Θ (base frame, m), in the order of the names in
                `Session.key_points`.
            late (float | Unset): How long after its due time this tick started, s: set by the server for a realtime
                session's ticks (more than the session's period is an overrun, docs/server.md); 0 for
                lockstep ticks, step requests and every run outside the server (`simulate`). Default: 0.0.
            link_points (list[list[float]] | Unset): The anchors O S E1 E2 W T at Θ (base frame, m): link segments are
                consecutive pairs.
            tracking (TrackingRecord | Unset): The tracking record of a run so far: how far and how long the end-effector
                was off its target.
    """

    alarm: bool
    clearance: FrameClearance
    clearance_link: FrameClearanceLink
    d_hat: FrameDHat
    d_hat_point: FrameDHatPoint
    damping: float
    ee: PoseOut
    ee_error: EeError
    k: float
    obstacles: FrameObstacles
    q: list[float]
    qdot: list[float]
    rate_scale: float
    safety: SafetyFrame
    sigma_min: float
    step: int
    t: float
    target: PoseOut
    active: ActivePoint | None | Unset = UNSET
    alarm_reason: None | str | Unset = UNSET
    base: BaseFrame | None | Unset = UNSET
    d_min: float | None | Unset = UNSET
    joint_limit: JointLimitFrame | None | Unset = UNSET
    key_points: list[list[float]] | Unset = UNSET
    late: float | Unset = 0.0
    link_points: list[list[float]] | Unset = UNSET
    tracking: TrackingRecord | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.active_point import ActivePoint
        from ..models.base_frame import BaseFrame
        from ..models.joint_limit_frame import JointLimitFrame

        alarm = self.alarm

        clearance = self.clearance.to_dict()

        clearance_link = self.clearance_link.to_dict()

        d_hat = self.d_hat.to_dict()

        d_hat_point = self.d_hat_point.to_dict()

        damping = self.damping

        ee = self.ee.to_dict()

        ee_error = self.ee_error.to_dict()

        k = self.k

        obstacles = self.obstacles.to_dict()

        q = self.q

        qdot = self.qdot

        rate_scale = self.rate_scale

        safety = self.safety.to_dict()

        sigma_min = self.sigma_min

        step = self.step

        t = self.t

        target = self.target.to_dict()

        active: dict[str, Any] | None | Unset
        if isinstance(self.active, Unset):
            active = UNSET
        elif isinstance(self.active, ActivePoint):
            active = self.active.to_dict()
        else:
            active = self.active

        alarm_reason: None | str | Unset
        if isinstance(self.alarm_reason, Unset):
            alarm_reason = UNSET
        else:
            alarm_reason = self.alarm_reason

        base: dict[str, Any] | None | Unset
        if isinstance(self.base, Unset):
            base = UNSET
        elif isinstance(self.base, BaseFrame):
            base = self.base.to_dict()
        else:
            base = self.base

        d_min: float | None | Unset
        if isinstance(self.d_min, Unset):
            d_min = UNSET
        else:
            d_min = self.d_min

        joint_limit: dict[str, Any] | None | Unset
        if isinstance(self.joint_limit, Unset):
            joint_limit = UNSET
        elif isinstance(self.joint_limit, JointLimitFrame):
            joint_limit = self.joint_limit.to_dict()
        else:
            joint_limit = self.joint_limit

        key_points: list[list[float]] | Unset = UNSET
        if not isinstance(self.key_points, Unset):
            key_points = []
            for key_points_item_data in self.key_points:
                key_points_item = key_points_item_data

                key_points.append(key_points_item)

        late = self.late

        link_points: list[list[float]] | Unset = UNSET
        if not isinstance(self.link_points, Unset):
            link_points = []
            for link_points_item_data in self.link_points:
                link_points_item = link_points_item_data

                link_points.append(link_points_item)

        tracking: dict[str, Any] | Unset = UNSET
        if not isinstance(self.tracking, Unset):
            tracking = self.tracking.to_dict()

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "alarm": alarm,
                "clearance": clearance,
                "clearance_link": clearance_link,
                "d_hat": d_hat,
                "d_hat_point": d_hat_point,
                "damping": damping,
                "ee": ee,
                "ee_error": ee_error,
                "k": k,
                "obstacles": obstacles,
                "q": q,
                "qdot": qdot,
                "rate_scale": rate_scale,
                "safety": safety,
                "sigma_min": sigma_min,
                "step": step,
                "t": t,
                "target": target,
            }
        )
        if active is not UNSET:
            field_dict["active"] = active
        if alarm_reason is not UNSET:
            field_dict["alarm_reason"] = alarm_reason
        if base is not UNSET:
            field_dict["base"] = base
        if d_min is not UNSET:
            field_dict["d_min"] = d_min
        if joint_limit is not UNSET:
            field_dict["joint_limit"] = joint_limit
        if key_points is not UNSET:
            field_dict["key_points"] = key_points
        if late is not UNSET:
            field_dict["late"] = late
        if link_points is not UNSET:
            field_dict["link_points"] = link_points
        if tracking is not UNSET:
            field_dict["tracking"] = tracking

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.active_point import ActivePoint
        from ..models.base_frame import BaseFrame
        from ..models.ee_error import EeError
        from ..models.frame_clearance import FrameClearance
        from ..models.frame_clearance_link import FrameClearanceLink
        from ..models.frame_d_hat import FrameDHat
        from ..models.frame_d_hat_point import FrameDHatPoint
        from ..models.frame_obstacles import FrameObstacles
        from ..models.joint_limit_frame import JointLimitFrame
        from ..models.pose_out import PoseOut
        from ..models.safety_frame import SafetyFrame
        from ..models.tracking_record import TrackingRecord

        d = dict(src_dict)
        alarm = d.pop("alarm")

        clearance = FrameClearance.from_dict(d.pop("clearance"))

        clearance_link = FrameClearanceLink.from_dict(d.pop("clearance_link"))

        d_hat = FrameDHat.from_dict(d.pop("d_hat"))

        d_hat_point = FrameDHatPoint.from_dict(d.pop("d_hat_point"))

        damping = d.pop("damping")

        ee = PoseOut.from_dict(d.pop("ee"))

        ee_error = EeError.from_dict(d.pop("ee_error"))

        k = d.pop("k")

        obstacles = FrameObstacles.from_dict(d.pop("obstacles"))

        q = cast(list[float], d.pop("q"))

        qdot = cast(list[float], d.pop("qdot"))

        rate_scale = d.pop("rate_scale")

        safety = SafetyFrame.from_dict(d.pop("safety"))

        sigma_min = d.pop("sigma_min")

        step = d.pop("step")

        t = d.pop("t")

        target = PoseOut.from_dict(d.pop("target"))

        def _parse_active(data: object) -> ActivePoint | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                active_type_0 = ActivePoint.from_dict(data)

                return active_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(ActivePoint | None | Unset, data)

        active = _parse_active(d.pop("active", UNSET))

        def _parse_alarm_reason(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        alarm_reason = _parse_alarm_reason(d.pop("alarm_reason", UNSET))

        def _parse_base(data: object) -> BaseFrame | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                base_type_0 = BaseFrame.from_dict(data)

                return base_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(BaseFrame | None | Unset, data)

        base = _parse_base(d.pop("base", UNSET))

        def _parse_d_min(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        d_min = _parse_d_min(d.pop("d_min", UNSET))

        def _parse_joint_limit(data: object) -> JointLimitFrame | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                joint_limit_type_0 = JointLimitFrame.from_dict(data)

                return joint_limit_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(JointLimitFrame | None | Unset, data)

        joint_limit = _parse_joint_limit(d.pop("joint_limit", UNSET))

        _key_points = d.pop("key_points", UNSET)
        key_points: list[list[float]] | Unset = UNSET
        if _key_points is not UNSET:
            key_points = []
            for key_points_item_data in _key_points:
                key_points_item = cast(list[float], key_points_item_data)

                key_points.append(key_points_item)

        late = d.pop("late", UNSET)

        _link_points = d.pop("link_points", UNSET)
        link_points: list[list[float]] | Unset = UNSET
        if _link_points is not UNSET:
            link_points = []
            for link_points_item_data in _link_points:
                link_points_item = cast(list[float], link_points_item_data)

                link_points.append(link_points_item)

        _tracking = d.pop("tracking", UNSET)
        tracking: TrackingRecord | Unset
        if isinstance(_tracking, Unset):
            tracking = UNSET
        else:
            tracking = TrackingRecord.from_dict(_tracking)

        frame = cls(
            alarm=alarm,
            clearance=clearance,
            clearance_link=clearance_link,
            d_hat=d_hat,
            d_hat_point=d_hat_point,
            damping=damping,
            ee=ee,
            ee_error=ee_error,
            k=k,
            obstacles=obstacles,
            q=q,
            qdot=qdot,
            rate_scale=rate_scale,
            safety=safety,
            sigma_min=sigma_min,
            step=step,
            t=t,
            target=target,
            active=active,
            alarm_reason=alarm_reason,
            base=base,
            d_min=d_min,
            joint_limit=joint_limit,
            key_points=key_points,
            late=late,
            link_points=link_points,
            tracking=tracking,
        )

        frame.additional_properties = d
        return frame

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
