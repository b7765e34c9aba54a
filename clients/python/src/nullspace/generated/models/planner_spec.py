from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..models.coverage_spec import CoverageSpec
from ..models.envelope_spec import EnvelopeSpec
from ..models.objective_spec import ObjectiveSpec
from ..models.prediction_spec import PredictionSpec
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.safety_spec import SafetySpec
    from ..models.singularity_spec import SingularitySpec
    from ..models.tracking_spec import TrackingSpec


T = TypeVar("T", bound="PlannerSpec")


@_attrs_define
class PlannerSpec:
    """Planner and loop settings.

    Attributes:
        avoidance (bool | Unset): Whether the null-space term is applied. Default true (false = the paper's
            "traditional" planning). Default: True.
        clearance_range (float | Unset): Obstacles whose broad-phase lower bound exceeds this are not measured exactly:
            the reported
            clearance is then that lower bound (≥ this value), m. Default 2. Default: 2.0.
        coverage (CoverageSpec | Unset): Where along the links the pseudo-distance is measured; a scenario's
            `planner.coverage`.

            - `continuous`: Also the minimum of S along every link segment within reach of the band (module `coverage`):
            exact for superquadrics (convex along a line), a local refinement for cones.
            - `samples`: At the key points only (the paper's).
        dt (float | Unset): Control period Δt, s, in [1e-5, 10]. Default 0.01. Default: 0.01.
        envelope (EnvelopeSpec | Unset): Which superquadric stands for a true solid; a scenario's `planner.envelope` and
            an
            obstacle's `envelope`.

            - `enclosing`: Scaled to contain the true solid (the default).
            - `paper`: The paper's exponents as they are (does not contain cylinders, cuboids, cones).
        k_max (float | Unset): k_m, the largest null-space gain, in [0, 1000]. Default 0.1. Default: 0.1.
        lambda_ (float | Unset): λ, the pseudo-distance below which avoidance engages, in (0, 1e6]. Default 5. Default:
            5.0.
        objective (ObjectiveSpec | Unset): Which objective drives the null space; a scenario's `planner.objective`.

            - `barrier`: Every threat acts: the drive is Σ k(d̂_p)·∇d̂_p over every pair p inside λ — each obstacle, and
            with continuous coverage each (obstacle, link segment). It is ∇ of Σ K(d̂_p) with K' = k (K = k_m (d̂ − λ)³ /
            3λ² inside the band), so a point that the null space cannot move no longer blinds the others, and since k and k'
            vanish at d̂ = λ, pairs enter and leave without a jump.
            - `paper`: The paper's H = d̂_min: only the single closest (obstacle, point) acts, with gain k(d̂_min).
        prediction (PredictionSpec | Unset): How obstacles are predicted one Δt ahead; a scenario's
            `planner.prediction`.

            - `exact`: R' = exp([ω]×Δt)·R.
            - `paper`: Through X-Y-Z Euler angles, ψ' = ψ + N(ψ)⁻¹ω·Δt [26–28] (falls back to exact at β = ±90°).
        safety (SafetySpec | Unset): Beyond the paper: the predictive guard or the supervisor, and acceleration bounds.
        singularity (SingularitySpec | Unset): How the pseudo-inverse behaves near singularities; a scenario's
            `planner.singularity`.
        tracking (TrackingSpec | Unset): The primary task ẋₑ = target twist + K·(pose error), with speed limits.
    """

    avoidance: bool | Unset = True
    clearance_range: float | Unset = 2.0
    coverage: CoverageSpec | Unset = UNSET
    dt: float | Unset = 0.01
    envelope: EnvelopeSpec | Unset = UNSET
    k_max: float | Unset = 0.1
    lambda_: float | Unset = 5.0
    objective: ObjectiveSpec | Unset = UNSET
    prediction: PredictionSpec | Unset = UNSET
    safety: SafetySpec | Unset = UNSET
    singularity: SingularitySpec | Unset = UNSET
    tracking: TrackingSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        avoidance = self.avoidance

        clearance_range = self.clearance_range

        coverage: str | Unset = UNSET
        if not isinstance(self.coverage, Unset):
            coverage = self.coverage.value

        dt = self.dt

        envelope: str | Unset = UNSET
        if not isinstance(self.envelope, Unset):
            envelope = self.envelope.value

        k_max = self.k_max

        lambda_ = self.lambda_

        objective: str | Unset = UNSET
        if not isinstance(self.objective, Unset):
            objective = self.objective.value

        prediction: str | Unset = UNSET
        if not isinstance(self.prediction, Unset):
            prediction = self.prediction.value

        safety: dict[str, Any] | Unset = UNSET
        if not isinstance(self.safety, Unset):
            safety = self.safety.to_dict()

        singularity: dict[str, Any] | Unset = UNSET
        if not isinstance(self.singularity, Unset):
            singularity = self.singularity.to_dict()

        tracking: dict[str, Any] | Unset = UNSET
        if not isinstance(self.tracking, Unset):
            tracking = self.tracking.to_dict()

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if avoidance is not UNSET:
            field_dict["avoidance"] = avoidance
        if clearance_range is not UNSET:
            field_dict["clearance_range"] = clearance_range
        if coverage is not UNSET:
            field_dict["coverage"] = coverage
        if dt is not UNSET:
            field_dict["dt"] = dt
        if envelope is not UNSET:
            field_dict["envelope"] = envelope
        if k_max is not UNSET:
            field_dict["k_max"] = k_max
        if lambda_ is not UNSET:
            field_dict["lambda"] = lambda_
        if objective is not UNSET:
            field_dict["objective"] = objective
        if prediction is not UNSET:
            field_dict["prediction"] = prediction
        if safety is not UNSET:
            field_dict["safety"] = safety
        if singularity is not UNSET:
            field_dict["singularity"] = singularity
        if tracking is not UNSET:
            field_dict["tracking"] = tracking

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.safety_spec import SafetySpec
        from ..models.singularity_spec import SingularitySpec
        from ..models.tracking_spec import TrackingSpec

        d = dict(src_dict)
        avoidance = d.pop("avoidance", UNSET)

        clearance_range = d.pop("clearance_range", UNSET)

        _coverage = d.pop("coverage", UNSET)
        coverage: CoverageSpec | Unset
        if isinstance(_coverage, Unset):
            coverage = UNSET
        else:
            coverage = CoverageSpec(_coverage)

        dt = d.pop("dt", UNSET)

        _envelope = d.pop("envelope", UNSET)
        envelope: EnvelopeSpec | Unset
        if isinstance(_envelope, Unset):
            envelope = UNSET
        else:
            envelope = EnvelopeSpec(_envelope)

        k_max = d.pop("k_max", UNSET)

        lambda_ = d.pop("lambda", UNSET)

        _objective = d.pop("objective", UNSET)
        objective: ObjectiveSpec | Unset
        if isinstance(_objective, Unset):
            objective = UNSET
        else:
            objective = ObjectiveSpec(_objective)

        _prediction = d.pop("prediction", UNSET)
        prediction: PredictionSpec | Unset
        if isinstance(_prediction, Unset):
            prediction = UNSET
        else:
            prediction = PredictionSpec(_prediction)

        _safety = d.pop("safety", UNSET)
        safety: SafetySpec | Unset
        if isinstance(_safety, Unset):
            safety = UNSET
        else:
            safety = SafetySpec.from_dict(_safety)

        _singularity = d.pop("singularity", UNSET)
        singularity: SingularitySpec | Unset
        if isinstance(_singularity, Unset):
            singularity = UNSET
        else:
            singularity = SingularitySpec.from_dict(_singularity)

        _tracking = d.pop("tracking", UNSET)
        tracking: TrackingSpec | Unset
        if isinstance(_tracking, Unset):
            tracking = UNSET
        else:
            tracking = TrackingSpec.from_dict(_tracking)

        planner_spec = cls(
            avoidance=avoidance,
            clearance_range=clearance_range,
            coverage=coverage,
            dt=dt,
            envelope=envelope,
            k_max=k_max,
            lambda_=lambda_,
            objective=objective,
            prediction=prediction,
            safety=safety,
            singularity=singularity,
            tracking=tracking,
        )

        return planner_spec
