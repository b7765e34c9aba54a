from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..models.envelope_spec import EnvelopeSpec
from ..models.sampling_paper import SamplingPaper
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.sampling_per_segment import SamplingPerSegment


T = TypeVar("T", bound="PlannerPatch")


@_attrs_define
class PlannerPatch:
    """A partial update of the planner settings; `None` leaves a setting as it is.

    Attributes:
        avoidance (bool | None | Unset): Null-space avoidance on or off.
        envelope (EnvelopeSpec | None | Unset): Envelope (for every obstacle without its own).
        k_max (float | None | Unset): k_m, in [0, 1000].
        lambda_ (float | None | Unset): λ, in (0, 1e6].
        sampling (None | SamplingPaper | SamplingPerSegment | Unset): Key-point sampling.
    """

    avoidance: bool | None | Unset = UNSET
    envelope: EnvelopeSpec | None | Unset = UNSET
    k_max: float | None | Unset = UNSET
    lambda_: float | None | Unset = UNSET
    sampling: None | SamplingPaper | SamplingPerSegment | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.sampling_per_segment import SamplingPerSegment

        avoidance: bool | None | Unset
        if isinstance(self.avoidance, Unset):
            avoidance = UNSET
        else:
            avoidance = self.avoidance

        envelope: None | str | Unset
        if isinstance(self.envelope, Unset):
            envelope = UNSET
        elif isinstance(self.envelope, EnvelopeSpec):
            envelope = self.envelope.value
        else:
            envelope = self.envelope

        k_max: float | None | Unset
        if isinstance(self.k_max, Unset):
            k_max = UNSET
        else:
            k_max = self.k_max

        lambda_: float | None | Unset
        if isinstance(self.lambda_, Unset):
            lambda_ = UNSET
        else:
            lambda_ = self.lambda_

        sampling: dict[str, Any] | None | str | Unset
        if isinstance(self.sampling, Unset):
            sampling = UNSET
        elif isinstance(self.sampling, SamplingPaper):
            sampling = self.sampling.value
        elif isinstance(self.sampling, SamplingPerSegment):
            sampling = self.sampling.to_dict()
        else:
            sampling = self.sampling

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if avoidance is not UNSET:
            field_dict["avoidance"] = avoidance
        if envelope is not UNSET:
            field_dict["envelope"] = envelope
        if k_max is not UNSET:
            field_dict["k_max"] = k_max
        if lambda_ is not UNSET:
            field_dict["lambda"] = lambda_
        if sampling is not UNSET:
            field_dict["sampling"] = sampling

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.sampling_per_segment import SamplingPerSegment

        d = dict(src_dict)

        def _parse_avoidance(data: object) -> bool | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(bool | None | Unset, data)

        avoidance = _parse_avoidance(d.pop("avoidance", UNSET))

        def _parse_envelope(data: object) -> EnvelopeSpec | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                envelope_type_0 = EnvelopeSpec(data)

                return envelope_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(EnvelopeSpec | None | Unset, data)

        envelope = _parse_envelope(d.pop("envelope", UNSET))

        def _parse_k_max(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        k_max = _parse_k_max(d.pop("k_max", UNSET))

        def _parse_lambda_(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        lambda_ = _parse_lambda_(d.pop("lambda", UNSET))

        def _parse_sampling(
            data: object,
        ) -> None | SamplingPaper | SamplingPerSegment | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                componentsschemas_sampling_spec_sampling_paper = SamplingPaper(data)

                return componentsschemas_sampling_spec_sampling_paper
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_sampling_spec_sampling_per_segment = (
                    SamplingPerSegment.from_dict(data)
                )

                return componentsschemas_sampling_spec_sampling_per_segment
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | SamplingPaper | SamplingPerSegment | Unset, data)

        sampling = _parse_sampling(d.pop("sampling", UNSET))

        planner_patch = cls(
            avoidance=avoidance,
            envelope=envelope,
            k_max=k_max,
            lambda_=lambda_,
            sampling=sampling,
        )

        return planner_patch
