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

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.apex_cap_implicit import ApexCapImplicit


T = TypeVar("T", bound="ConeImplicit")


@_attrs_define
class ConeImplicit:
    """S = min((x² + y²)/(k·r(z))² + (z/c′)⁸, cap) − 1, r(z) = r_mid + slope·z (past the apex,
    r(z) ≤ 0: min(1e6, cap − 1)).

        Attributes:
            half_height (float): c′, the envelope's half-height, m.
            kind (Literal['cone']):
            r_mid (float): Radius at z = 0 before the radial scale, m.
            radial_scale (float): k, the envelope's radial scale (1 under the paper's).
            slope (float): dr/dz.
            apex_cap (ApexCapImplicit | None | Unset): The ball S takes the minimum with at the narrow end; null when there
                is none.
    """

    half_height: float
    kind: Literal["cone"]
    r_mid: float
    radial_scale: float
    slope: float
    apex_cap: ApexCapImplicit | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.apex_cap_implicit import ApexCapImplicit

        half_height = self.half_height

        kind = self.kind

        r_mid = self.r_mid

        radial_scale = self.radial_scale

        slope = self.slope

        apex_cap: dict[str, Any] | None | Unset
        if isinstance(self.apex_cap, Unset):
            apex_cap = UNSET
        elif isinstance(self.apex_cap, ApexCapImplicit):
            apex_cap = self.apex_cap.to_dict()
        else:
            apex_cap = self.apex_cap

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "half_height": half_height,
                "kind": kind,
                "r_mid": r_mid,
                "radial_scale": radial_scale,
                "slope": slope,
            }
        )
        if apex_cap is not UNSET:
            field_dict["apex_cap"] = apex_cap

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.apex_cap_implicit import ApexCapImplicit

        d = dict(src_dict)
        half_height = d.pop("half_height")

        kind = cast(Literal["cone"], d.pop("kind"))
        if kind != "cone":
            raise ValueError(f"kind must match const 'cone', got '{kind}'")

        r_mid = d.pop("r_mid")

        radial_scale = d.pop("radial_scale")

        slope = d.pop("slope")

        def _parse_apex_cap(data: object) -> ApexCapImplicit | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                apex_cap_type_0 = ApexCapImplicit.from_dict(data)

                return apex_cap_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(ApexCapImplicit | None | Unset, data)

        apex_cap = _parse_apex_cap(d.pop("apex_cap", UNSET))

        cone_implicit = cls(
            half_height=half_height,
            kind=kind,
            r_mid=r_mid,
            radial_scale=radial_scale,
            slope=slope,
            apex_cap=apex_cap,
        )

        return cone_implicit
