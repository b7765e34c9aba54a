from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.sampling_paper import SamplingPaper
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.dh_row_spec import DhRowSpec
    from ..models.joint_limit_spec import JointLimitSpec
    from ..models.sampling_per_segment import SamplingPerSegment
    from ..models.urdf_spec import UrdfSpec


T = TypeVar("T", bound="ArmSpec")


@_attrs_define
class ArmSpec:
    """The arm: a DH chain of 6 to 12 revolute joints and the anchors its link segments join. A
    7-joint chain keeps the paper's anchors O S E1 E2 W T (five segments, even for another
    7-row table); any other chain gets anchors from its table: the base O, then the origin oᵢ of
    every frame that moves away from the last, preceded by the bend eᵢ = o_{i−1} + dᵢ·z_{i−1}
    of a link with both d and a (`link_names` lists the segments: O-o1, o1-o2…). A URDF arm
    (`urdf`, instead of `dh`) takes its chain, capsules and limits from the document
    (docs/urdf.md).

        Attributes:
            dh (list[DhRowSpec] | None | Unset): DH rows, base to tool: 6 to 12 of them, one per joint. Default: the paper's
                Table 1 (7).
            joint_limits (list[JointLimitSpec | None] | None | Unset): Position limits, one entry per joint: `{"lower": rad,
                "upper": rad}` (finite, within
                ±100, lower < upper) or `null` for an unlimited (continuous) joint. The planner keeps every
                joint inside: a null-space term near the stops and a hard stop on Θ̇ (docs/guarantees.md).
                `initial_joints` must lie inside. Default: none.
            joint_rate_limits (list[float] | None | Unset): |θ̇ᵢ| limits, rad/s, one per joint, each in (0, 1e3]; Θ̇ is
                scaled uniformly to meet
                them. Default: none.
            key_points (SamplingPaper | SamplingPerSegment | Unset): Key-point sampling: `"paper"` (the ten points O S E1 E2
                W T M0–M3) or `{"per_segment": n}`
                (the six anchors plus n evenly spaced points on each of the five segments).

                The default is `{"per_segment": 3}`: with the paper's ten points a sphere of radius 0.5 m can
                slip between S and M1 (1.47 m apart) without any key point seeing it (`stress-crossing.json`).
            link_radii (list[float] | None | Unset): Capsule radius of each link segment, m, for the exact clearance, each
                in [0, 10]: one per
                segment between consecutive anchors (5 for the paper's: O-S, S-E1, E1-E2, E2-W, W-T).
                Default 0 (the segments themselves). A URDF arm takes its radii from its capsules.
            urdf (None | Unset | UrdfSpec): The arm as URDF (instead of `dh`): the chain from `base_link` to `tip_link`, its
                collision capsules and its joints' velocity limits (the rate limits unless
                `joint_rate_limits` is given).
    """

    dh: list[DhRowSpec] | None | Unset = UNSET
    joint_limits: list[JointLimitSpec | None] | None | Unset = UNSET
    joint_rate_limits: list[float] | None | Unset = UNSET
    key_points: SamplingPaper | SamplingPerSegment | Unset = UNSET
    link_radii: list[float] | None | Unset = UNSET
    urdf: None | Unset | UrdfSpec = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.joint_limit_spec import JointLimitSpec
        from ..models.urdf_spec import UrdfSpec

        dh: list[dict[str, Any]] | None | Unset
        if isinstance(self.dh, Unset):
            dh = UNSET
        elif isinstance(self.dh, list):
            dh = []
            for dh_type_0_item_data in self.dh:
                dh_type_0_item = dh_type_0_item_data.to_dict()
                dh.append(dh_type_0_item)

        else:
            dh = self.dh

        joint_limits: list[dict[str, Any] | None] | None | Unset
        if isinstance(self.joint_limits, Unset):
            joint_limits = UNSET
        elif isinstance(self.joint_limits, list):
            joint_limits = []
            for joint_limits_type_0_item_data in self.joint_limits:
                joint_limits_type_0_item: dict[str, Any] | None
                if isinstance(joint_limits_type_0_item_data, JointLimitSpec):
                    joint_limits_type_0_item = joint_limits_type_0_item_data.to_dict()
                else:
                    joint_limits_type_0_item = joint_limits_type_0_item_data
                joint_limits.append(joint_limits_type_0_item)

        else:
            joint_limits = self.joint_limits

        joint_rate_limits: list[float] | None | Unset
        if isinstance(self.joint_rate_limits, Unset):
            joint_rate_limits = UNSET
        elif isinstance(self.joint_rate_limits, list):
            joint_rate_limits = self.joint_rate_limits

        else:
            joint_rate_limits = self.joint_rate_limits

        key_points: dict[str, Any] | str | Unset
        if isinstance(self.key_points, Unset):
            key_points = UNSET
        elif isinstance(self.key_points, SamplingPaper):
            key_points = self.key_points.value
        else:
            key_points = self.key_points.to_dict()

        link_radii: list[float] | None | Unset
        if isinstance(self.link_radii, Unset):
            link_radii = UNSET
        elif isinstance(self.link_radii, list):
            link_radii = self.link_radii

        else:
            link_radii = self.link_radii

        urdf: dict[str, Any] | None | Unset
        if isinstance(self.urdf, Unset):
            urdf = UNSET
        elif isinstance(self.urdf, UrdfSpec):
            urdf = self.urdf.to_dict()
        else:
            urdf = self.urdf

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if dh is not UNSET:
            field_dict["dh"] = dh
        if joint_limits is not UNSET:
            field_dict["joint_limits"] = joint_limits
        if joint_rate_limits is not UNSET:
            field_dict["joint_rate_limits"] = joint_rate_limits
        if key_points is not UNSET:
            field_dict["key_points"] = key_points
        if link_radii is not UNSET:
            field_dict["link_radii"] = link_radii
        if urdf is not UNSET:
            field_dict["urdf"] = urdf

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.dh_row_spec import DhRowSpec
        from ..models.joint_limit_spec import JointLimitSpec
        from ..models.sampling_per_segment import SamplingPerSegment
        from ..models.urdf_spec import UrdfSpec

        d = dict(src_dict)

        def _parse_dh(data: object) -> list[DhRowSpec] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                dh_type_0 = []
                _dh_type_0 = data
                for dh_type_0_item_data in _dh_type_0:
                    dh_type_0_item = DhRowSpec.from_dict(dh_type_0_item_data)

                    dh_type_0.append(dh_type_0_item)

                return dh_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[DhRowSpec] | None | Unset, data)

        dh = _parse_dh(d.pop("dh", UNSET))

        def _parse_joint_limits(
            data: object,
        ) -> list[JointLimitSpec | None] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                joint_limits_type_0 = []
                _joint_limits_type_0 = data
                for joint_limits_type_0_item_data in _joint_limits_type_0:

                    def _parse_joint_limits_type_0_item(
                        data: object,
                    ) -> JointLimitSpec | None:
                        if data is None:
                            return data
                        try:
                            if not isinstance(data, dict):
                                raise TypeError()
                            joint_limits_type_0_item_type_0 = JointLimitSpec.from_dict(
                                data
                            )

                            return joint_limits_type_0_item_type_0
                        except (TypeError, ValueError, AttributeError, KeyError):
                            pass
                        return cast(JointLimitSpec | None, data)

                    joint_limits_type_0_item = _parse_joint_limits_type_0_item(
                        joint_limits_type_0_item_data
                    )

                    joint_limits_type_0.append(joint_limits_type_0_item)

                return joint_limits_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[JointLimitSpec | None] | None | Unset, data)

        joint_limits = _parse_joint_limits(d.pop("joint_limits", UNSET))

        def _parse_joint_rate_limits(data: object) -> list[float] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                joint_rate_limits_type_0 = cast(list[float], data)

                return joint_rate_limits_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[float] | None | Unset, data)

        joint_rate_limits = _parse_joint_rate_limits(d.pop("joint_rate_limits", UNSET))

        def _parse_key_points(
            data: object,
        ) -> SamplingPaper | SamplingPerSegment | Unset:
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                componentsschemas_sampling_spec_sampling_paper = SamplingPaper(data)

                return componentsschemas_sampling_spec_sampling_paper
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_sampling_spec_sampling_per_segment = (
                SamplingPerSegment.from_dict(data)
            )

            return componentsschemas_sampling_spec_sampling_per_segment

        key_points = _parse_key_points(d.pop("key_points", UNSET))

        def _parse_link_radii(data: object) -> list[float] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                link_radii_type_0 = cast(list[float], data)

                return link_radii_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[float] | None | Unset, data)

        link_radii = _parse_link_radii(d.pop("link_radii", UNSET))

        def _parse_urdf(data: object) -> None | Unset | UrdfSpec:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                urdf_type_0 = UrdfSpec.from_dict(data)

                return urdf_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Unset | UrdfSpec, data)

        urdf = _parse_urdf(d.pop("urdf", UNSET))

        arm_spec = cls(
            dh=dh,
            joint_limits=joint_limits,
            joint_rate_limits=joint_rate_limits,
            key_points=key_points,
            link_radii=link_radii,
            urdf=urdf,
        )

        return arm_spec
