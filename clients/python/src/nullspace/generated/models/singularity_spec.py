from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="SingularitySpec")


@_attrs_define
class SingularitySpec:
    """How the pseudo-inverse behaves near singularities; a scenario's `planner.singularity`.

    Attributes:
        max_damping (float | Unset): μ_max: the damping reached at σ_min = 0. Default 0.05. Default: 0.05.
        sigma_threshold (float | Unset): ε: below this σ_min of J damped least squares takes over, m (for the paper's
            metre-scale
            arm). Default 0.02; 0 keeps the exact pseudo-inverse everywhere (the paper's behaviour). Default: 0.02.
    """

    max_damping: float | Unset = 0.05
    sigma_threshold: float | Unset = 0.02

    def to_dict(self) -> dict[str, Any]:
        max_damping = self.max_damping

        sigma_threshold = self.sigma_threshold

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if max_damping is not UNSET:
            field_dict["max_damping"] = max_damping
        if sigma_threshold is not UNSET:
            field_dict["sigma_threshold"] = sigma_threshold

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        max_damping = d.pop("max_damping", UNSET)

        sigma_threshold = d.pop("sigma_threshold", UNSET)

        singularity_spec = cls(
            max_damping=max_damping,
            sigma_threshold=sigma_threshold,
        )

        return singularity_spec
