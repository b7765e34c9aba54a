//! Obstacles: superquadric primitives (value and analytic gradient of the inside-outside function
//! S), their enclosing envelopes, and obstacles as rigid bodies of primitives.
//!
//! In a primitive's own frame (axis of symmetry z, centred at the origin):
//!
//! ```text
//! superquadric  S = |x/h₁|^e₁ + |y/h₂|^e₂ + |z/h₃|^e₃ − 1      e = (2m, 2n, 2p), m, n, p ≥ 1  [paper 5–9]
//!   sphere R: h = (R, R, R), e = (2, 2, 2)     ellipsoid: h = (a, b, c), e = (2, 2, 2)
//!   cylinder (R, half-height H): h = (R, R, H), e = (2, 2, 8)     cuboid (a, b, c): e = (8, 8, 8)
//! cone          S = (x² + y²)/r(z)² + (z/c)⁸ − 1,  r(z) = r_mid + s·z             [paper 10]
//!   the paper's cone: r(z) = z + d (r_mid = d, s = 1)
//! ```
//!
//! S < 0 inside, 0 on the surface, > 0 outside. Two guards keep S finite for every finite input:
//! the sum of the terms is clamped to `TERM_CAP` = 1e300 (S = min(Σ, TERM_CAP) − 1, with a zero
//! gradient where the clamp acts; a term that overflows to +∞ only reaches the clamp, and a NaN
//! sum — a cone's ratio of 0/0 or ∞/∞ where r(z)² underflows or overflows — is the clamp too);
//! and where a cone's r(z) ≤ 0 (past its apex) the paper's formula would describe a mirrored
//! second cone and report "inside" where there is nothing, so S = [`CONE_APEX_SENTINEL`] (1e6,
//! "far outside") with a zero gradient there (under `Enclosing`, the apex cap's S where it is
//! below that, see below). Below the clamp the gradient is finite too: next to
//! a cone's apex, where 1/r(z) overflows them, its components are clamped to ±`TERM_CAP`.
//! (Clamping the sum once, rather than each term, spares the kernels an operation per term; S
//! differs from per-term clamps only where the sum exceeds 1e300.)
//!
//! Envelopes ([`Envelope`]): `Paper` uses the exponents above as they are, and they do not contain
//! the true solid (the exponent-8 cylinder's rim pokes 0.074 m out of R 0.3 / H 0.4; a cuboid's
//! corners by 0.22·a). `Enclosing` scales h so that the superquadric contains the true solid with the
//! least volume: for terms with exponents e_i meeting at the solid's extreme points (rim, corner),
//! scaling axis i by u_i^(−1/e_i) with Σu_i = 1 contains the solid, and the least volume is at
//! u_i ∝ (axes in the term)/e_i. Cylinder and cone: radial ×√(9/8), axial ×9^(1/8); cuboid: every
//! axis ×3^(1/8). Spheres, ellipsoids and general superquadrics are their own true solids.
//!
//! The apex cap (`Enclosing` only, [`ApexCap`]): past the apex the sentinel would be a blind spot
//! (a point just beyond a cone's tip, centimetres from the solid, reads "far away"), and it is
//! not even continuous with the cone's side (S → +∞ as r(z) → 0⁺ off the axis, but only
//! (z_a/c′)⁸ − 1 on it). So every enclosing cone takes the minimum with a ball's S on its axis at
//! the narrow end z_n (the apex z_a when it lies within |z| ≤ c, else the narrow face's centre):
//!
//! ```text
//! S = min(cone, cap) where r(z) > 0,   min(1e6, cap) past the apex,
//! cap = (x² + y² + (z − z_n)²)/ρ² − 1
//! ρ = max(c′ − c − g, (1 + 1e-6)·g / (z_a/c′)⁴),   g = |z_a − z_n|,  c′ = 9^(1/8)·c
//! ```
//!
//! Why it is continuous: the cone's S is continuous where r > 0 and the cap's everywhere, so
//! only the apex plane r = 0 needs a look. Off the axis the cone's S → +∞ (the clamp) as r → 0⁺,
//! so the cap wins on both sides. On the axis at the apex the cone's S is at least (z_a/c′)⁸ − 1
//! nearby (its ratio is ≥ 0), and the cap's there is (g/ρ)² − 1, which the second bound of ρ
//! keeps below it (for a pointed cone g = 0: the cap's −1 is the least S can be); so near the
//! apex the minimum is the cap's on both sides. Continuous wherever the cap's S is below the
//! sentinel, i.e. within 1000·ρ of z_n. Past the apex the cap's centre lies behind the apex
//! (on the solid's side), so S grows along every ray from the apex into the half-space r ≤ 0.
//! Conservative: a minimum only enlarges the envelope, and the cap's ball lies within
//! max(c′ − c, 0.3165·c) ≤ 0.32·c of z_n, a point of the solid — no farther than the envelope's
//! own overshoot c′ − c = 0.316·c along the axis (the largest least radius, at z_a = 4c/3, is
//! (81/256)·c = 0.3164·c). The paper's envelope keeps its sentinel (the cap's offset +∞).
//!
//! An obstacle [11] is a rigid body of primitives at fixed poses in its body frame; its S is the
//! minimum over its primitives.

mod obstacle;
pub mod solid;
pub(crate) mod wide;

pub use obstacle::{ObstacleShape, PlacedPrimitive};

use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use solid::{Clearance, Solid};

/// The clamp of the sum of S's terms (S + 1 never exceeds it; keeps S finite for every finite
/// point), and of ∇S's components.
pub const TERM_CAP: f64 = 1e300;
/// The largest |dr/dz| of a truncated cone.
pub const MAX_SLOPE: f64 = 1e3;
/// S reported past a cone's apex (r(z) ≤ 0), with a zero gradient.
pub const CONE_APEX_SENTINEL: f64 = 1e6;
/// Largest exponent accepted (2m, 2n, 2p); beyond it a superquadric is a box to rounding.
pub const MAX_EXPONENT: f64 = 200.0;
/// Largest size accepted for any length, m.
pub const MAX_SIZE: f64 = 1e4;
/// Largest obstacle margin d_s, m (the scenario's bound too).
pub const MAX_MARGIN: f64 = 999.0;
/// Relative inflation of enclosing envelopes, so that the true solid's extreme points lie strictly inside despite rounding.
pub const ENCLOSING_SLACK: f64 = 1e-9;
/// Relative excess of an apex cap's radius over the least that keeps S continuous at the apex.
pub const APEX_CAP_SLACK: f64 = 1e-6;

/// Errors in a shape definition; `field` is the name of the offending parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A number is not finite.
    #[error("{field}: must be a finite number")]
    NotFinite {
        /// Parameter name.
        field: String,
    },
    /// A size is not in (0, MAX_SIZE].
    #[error("{field}: must be > 0 and <= {MAX_SIZE} m, got {value}")]
    BadSize {
        /// Parameter name.
        field: String,
        /// Value given.
        value: f64,
    },
    /// An exponent parameter is out of range.
    #[error("{field}: must be >= 1 and 2*{field} <= {MAX_EXPONENT}, got {value}")]
    BadExponent {
        /// Parameter name.
        field: String,
        /// Value given.
        value: f64,
    },
    /// Any other constraint.
    #[error("{field}: {reason}")]
    Invalid {
        /// Parameter name.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// Which superquadric stands for a true solid; a scenario's `planner.envelope` and an
/// obstacle's `envelope`.
// The JSON Schema keeps the name clients were generated with (`*Spec`), as do the other core
// settings types a scenario holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[schemars(rename = "EnvelopeSpec")]
pub enum Envelope {
    /// Scaled to contain the true solid (the default).
    #[default]
    Enclosing,
    /// The paper's exponents as they are (does not contain cylinders, cuboids, cones).
    Paper,
}

/// A primitive shape in its own frame (axis z, centred at the origin). Lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// Ball of radius R.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// Ellipsoid with semi-axes a, b, c along x, y, z.
    Ellipsoid {
        /// Semi-axes, m.
        semi_axes: [f64; 3],
    },
    /// Cylinder along z: radius R, |z| ≤ half-height H.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half-height, m.
        half_height: f64,
    },
    /// Box with half-extents a, b, c.
    Cuboid {
        /// Half-extents, m.
        half_extents: [f64; 3],
    },
    /// General superquadric |x/h₁|^(2m) + |y/h₂|^(2n) + |z/h₃|^(2p) ≤ 1, m, n, p ≥ 1.
    Superquadric {
        /// Semi-axes h₁ h₂ h₃, m.
        semi_axes: [f64; 3],
        /// Half exponents (m, n, p), each ≥ 1.
        half_exponents: [f64; 3],
    },
    /// The paper's cone [10]: r(z) = z + d, |z| ≤ c.
    ConePaper {
        /// d: radius at z = 0, m.
        d: f64,
        /// c: half-height, m.
        c: f64,
    },
    /// Truncated cone: r(z) = r_mid + slope·z, |z| ≤ half_height.
    TruncatedCone {
        /// Radius at z = 0, m.
        r_mid: f64,
        /// dr/dz (dimensionless; negative narrows toward +z).
        slope: f64,
        /// Half-height, m.
        half_height: f64,
    },
}

/// One exponent of a superquadric term, specialised so that integer exponents never pay for `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Exponent {
    /// e = 2.
    Two,
    /// An integer e ≥ 2 (computed by repeated multiplication).
    Int(i32),
    /// A non-integer e > 2 (computed with `powf`).
    Real(f64),
}

impl Exponent {
    fn new(e: f64) -> Self {
        if e == 2.0 {
            Exponent::Two
        } else if e.fract() == 0.0 {
            Exponent::Int(e as i32)
        } else {
            Exponent::Real(e)
        }
    }

    fn value(self) -> f64 {
        match self {
            Exponent::Two => 2.0,
            Exponent::Int(n) => n as f64,
            Exponent::Real(e) => e,
        }
    }

    /// d|u|^e/du (finite wherever |u|^e < [`TERM_CAP`], the only place it is used).
    #[inline(always)]
    fn derivative(self, u: f64) -> f64 {
        let a = u.abs();
        let sign = if u < 0.0 { -1.0 } else { 1.0 };
        let derivative = match self {
            Exponent::Two => 2.0 * a,
            Exponent::Int(n) => n as f64 * power(a, (n - 1) as f64),
            Exponent::Real(e) if a > 0.0 => e * a.powf(e - 1.0),
            Exponent::Real(_) => 0.0,
        };
        sign * derivative
    }
}

/// The evaluation form of a primitive's inside-outside function (the envelope already applied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Implicit {
    /// |x/h₁|^e₁ + |y/h₂|^e₂ + |z/h₃|^e₃ − 1.
    Superquadric {
        /// 1/h per axis, 1/m.
        inv_h: [f64; 3],
        /// Exponent per axis.
        exponents: [ImplicitExponent; 3],
    },
    /// min((x² + y²)/(k·r(z))² + (z/c)⁸, cap) − 1 with r(z) = r_mid + slope·z where r(z) > 0;
    /// min([`CONE_APEX_SENTINEL`], cap − 1) past the apex (see [`ApexCap`]).
    Cone {
        /// Radius at z = 0, m.
        r_mid: f64,
        /// dr/dz.
        slope: f64,
        /// Radial scale of the envelope (1 for the paper's).
        radial_scale: f64,
        /// 1/c, 1/m (c already scaled by the envelope).
        inv_c: f64,
        /// The ball at the apex side (never winning under the paper's envelope).
        cap: ApexCap,
    },
}

/// A cone's apex cap: the sum of a ball's terms, |p − (0, 0, z)|²/ρ² + offset, which the cone's
/// S takes the minimum with (so that S is continuous across the apex plane r(z) = 0 and grows
/// past it instead of jumping to [`CONE_APEX_SENTINEL`]). `offset` is 0 under
/// [`Envelope::Enclosing`] and +∞ under [`Envelope::Paper`], where the cap never wins and S is
/// the paper's, sentinel included. Build it through [`Primitive::implicit`]; the radius rule is
/// in the module's docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApexCap {
    /// Centre on the cone's axis, m (primitive frame): the apex when it lies within |z| ≤ c,
    /// else the centre of the narrow end face.
    pub z: f64,
    /// 1/ρ², 1/m² (1 when the cap is off).
    pub inv_r2: f64,
    /// Added to the ball's terms: 0, or +∞ when the cap is off.
    pub offset: f64,
}

impl ApexCap {
    /// The cap that never wins (the paper's envelope, and cones without an apex).
    pub const OFF: ApexCap = ApexCap {
        z: 0.0,
        inv_r2: 1.0,
        offset: f64::INFINITY,
    };

    /// The cap of the cone r(z) = r_mid + slope·z over |z| ≤ c whose envelope has 1/c′ = `inv_c`
    /// (c′ ≥ c): centred on the narrow end z_n (the apex z_a = −r_mid/slope if |z_a| ≤ c, else
    /// ±c), radius ρ = max(c′ − c − |z_a − z_n|, (1 + [`APEX_CAP_SLACK`])·|z_a − z_n| / (z_a/c′)⁴).
    pub fn enclosing(r_mid: f64, slope: f64, c: f64, inv_c: f64) -> ApexCap {
        if slope == 0.0 {
            return ApexCap::OFF;
        }
        let z_apex = -r_mid / slope;
        // Validation puts the apex below +c for slope > 0 (above −c for slope < 0).
        let z_narrow = if slope > 0.0 {
            z_apex.max(-c)
        } else {
            z_apex.min(c)
        };
        let gap = (z_apex - z_narrow).abs();
        let overshoot = 1.0 / inv_c - c;
        // The cone's S on its axis at the apex, (z_a/c′)⁸ − 1, must not be below the cap's there.
        let least = if gap > 0.0 {
            let a2 = (z_apex * inv_c) * (z_apex * inv_c);
            gap / (a2 * a2)
        } else {
            0.0
        };
        let rho = (overshoot - gap).max((1.0 + APEX_CAP_SLACK) * least);
        if !(rho > 0.0 && rho.is_finite()) {
            return ApexCap::OFF;
        }
        ApexCap {
            z: z_narrow,
            inv_r2: 1.0 / (rho * rho),
            offset: 0.0,
        }
    }

    /// ρ, m (+∞ when off).
    pub fn radius(&self) -> f64 {
        if self.offset == 0.0 {
            1.0 / self.inv_r2.sqrt()
        } else {
            f64::INFINITY
        }
    }
}

/// An exponent in its evaluation form; opaque (build it through [`Primitive::implicit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImplicitExponent {
    e: Exponent,
}

impl ImplicitExponent {
    fn new(e: f64) -> Self {
        Self {
            e: Exponent::new(e),
        }
    }

    /// The exponent's value.
    pub fn value(&self) -> f64 {
        self.e.value()
    }

    /// Whether it is an integer (the fast path).
    pub fn is_integer(&self) -> bool {
        !matches!(self.e, Exponent::Real(_))
    }
}

/// a^e for a ≥ 0: unrolled products for e = 2, 4, 6, 8 (the paper's shapes), `powi` for other
/// integers, `powf` otherwise. Every kernel sums S's terms from it in the same order (from 0,
/// which adds exactly), so they agree to the bit.
#[inline(always)]
pub(crate) fn power(a: f64, e: f64) -> f64 {
    if e == 2.0 {
        a * a
    } else if e == 4.0 {
        let a2 = a * a;
        a2 * a2
    } else if e == 6.0 {
        let a2 = a * a;
        a2 * a2 * a2
    } else if e == 8.0 {
        let a2 = a * a;
        let a4 = a2 * a2;
        a4 * a4
    } else if e == 1.0 {
        a
    } else if e.fract() == 0.0 {
        a.powi(e as i32)
    } else {
        a.powf(e)
    }
}

/// ∇S for the sum of S's terms and their gradient `g`: 0 where the sum is clamped (S is constant
/// there), else `g` with each component clamped to ±[`TERM_CAP`].
#[inline(always)]
fn clamped_gradient(sum: f64, g: Vector3<f64>) -> Vector3<f64> {
    if sum < TERM_CAP {
        g.map(|c| c.clamp(-TERM_CAP, TERM_CAP))
    } else {
        Vector3::zeros()
    }
}

/// S from the sum of its terms: min(Σ, [`TERM_CAP`]) − 1 (a NaN sum, which only a cone's ratio
/// can make, is the clamp, as `f64::min` and the processors' minimum both give).
#[inline(always)]
pub(crate) fn clamped(sum: f64) -> f64 {
    sum.min(TERM_CAP) - 1.0
}

/// The cone's radius r (scaled), the sum of its terms at (x, y, z), (x² + y²)/r² + (z/c)⁸, and
/// its cap's, (x² + y² + (z − z_cap)²)/ρ² + offset: S = [`cone_value`] of them.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn cone_sum(
    x: f64,
    y: f64,
    z: f64,
    r_mid: f64,
    slope: f64,
    radial_scale: f64,
    inv_c: f64,
    cap: &ApexCap,
) -> (f64, f64, f64) {
    let r = radial_scale * (r_mid + slope * z);
    let radial = x * x + y * y;
    let ratio = radial / (r * r);
    let dz = z - cap.z;
    (
        r,
        ratio + power((z * inv_c).abs(), 8.0),
        (radial + dz * dz) * cap.inv_r2 + cap.offset,
    )
}

/// A cone's S from [`cone_sum`]: [`clamped`] of min(sum, cap) where r > 0 (the cap's sum is never
/// NaN, so a NaN sum gives the cap's, and the clamp under the paper's +∞), else
/// min([`CONE_APEX_SENTINEL`], [`clamped`] of the cap's).
#[inline(always)]
pub(crate) fn cone_value(r: f64, sum: f64, cap: f64) -> f64 {
    if r > 0.0 {
        clamped(sum.min(cap))
    } else {
        CONE_APEX_SENTINEL.min(clamped(cap))
    }
}

fn check_size(value: f64, field: &str) -> Result<(), GeometryError> {
    if !value.is_finite() {
        return Err(GeometryError::NotFinite {
            field: field.into(),
        });
    }
    if value <= 0.0 || value > MAX_SIZE {
        return Err(GeometryError::BadSize {
            field: field.into(),
            value,
        });
    }
    Ok(())
}

fn check_half_exponent(value: f64, field: &str) -> Result<(), GeometryError> {
    if !value.is_finite() {
        return Err(GeometryError::NotFinite {
            field: field.into(),
        });
    }
    if !(1.0..=MAX_EXPONENT / 2.0).contains(&value) {
        return Err(GeometryError::BadExponent {
            field: field.into(),
            value,
        });
    }
    Ok(())
}

impl Primitive {
    /// Checks every parameter; the error names it (`radius`, `half_extents[1]`, `half_exponents[0]`…).
    pub fn validate(&self) -> Result<(), GeometryError> {
        match *self {
            Primitive::Sphere { radius } => check_size(radius, "radius"),
            Primitive::Ellipsoid { semi_axes } => {
                (0..3).try_for_each(|i| check_size(semi_axes[i], &format!("semi_axes[{i}]")))
            }
            Primitive::Cylinder {
                radius,
                half_height,
            } => {
                check_size(radius, "radius")?;
                check_size(half_height, "half_height")
            }
            Primitive::Cuboid { half_extents } => {
                (0..3).try_for_each(|i| check_size(half_extents[i], &format!("half_extents[{i}]")))
            }
            Primitive::Superquadric {
                semi_axes,
                half_exponents,
            } => {
                (0..3).try_for_each(|i| check_size(semi_axes[i], &format!("semi_axes[{i}]")))?;
                (0..3).try_for_each(|i| {
                    check_half_exponent(half_exponents[i], &format!("half_exponents[{i}]"))
                })
            }
            Primitive::ConePaper { d, c } => {
                check_size(c, "c")?;
                if !d.is_finite() {
                    return Err(GeometryError::NotFinite { field: "d".into() });
                }
                if d + c <= 0.0 || d.abs() > MAX_SIZE {
                    return Err(GeometryError::Invalid {
                        field: "d".into(),
                        reason:
                            "the cone must have a positive radius somewhere in |z| <= c (d + c > 0)"
                                .into(),
                    });
                }
                Ok(())
            }
            Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            } => {
                check_size(half_height, "half_height")?;
                for (v, f) in [(r_mid, "r_mid"), (slope, "slope")] {
                    if !v.is_finite() {
                        return Err(GeometryError::NotFinite { field: f.into() });
                    }
                }
                if r_mid.abs() > MAX_SIZE || slope.abs() > MAX_SLOPE {
                    return Err(GeometryError::Invalid {
                        field: "slope".into(),
                        reason: "r_mid must be within 1e4 m and |slope| <= 1e3".into(),
                    });
                }
                if r_mid + slope.abs() * half_height <= 0.0 {
                    return Err(GeometryError::Invalid {
                        field: "r_mid".into(),
                        reason:
                            "the cone must have a positive radius somewhere in |z| <= half_height"
                                .into(),
                    });
                }
                Ok(())
            }
        }
    }

    /// The superquadric that stands for this primitive under `envelope`.
    pub fn implicit(&self, envelope: Envelope) -> Implicit {
        let enclosing = envelope == Envelope::Enclosing;
        let inflate = |x: f64| {
            if enclosing {
                x * (1.0 + ENCLOSING_SLACK)
            } else {
                x
            }
        };
        // Least-volume scales for a radial term (exponent 2, two axes) meeting an axial exponent-8 term.
        let (radial, axial) = if enclosing {
            ((9.0f64 / 8.0).sqrt(), 9.0f64.powf(0.125))
        } else {
            (1.0, 1.0)
        };
        let sq = |h: [f64; 3], e: [f64; 3]| Implicit::Superquadric {
            inv_h: h.map(|x| 1.0 / x),
            exponents: e.map(ImplicitExponent::new),
        };
        let cone = |r_mid: f64, slope: f64, c: f64| {
            let inv_c = 1.0 / inflate(c * axial);
            Implicit::Cone {
                r_mid,
                slope,
                radial_scale: inflate(radial),
                inv_c,
                cap: if enclosing {
                    ApexCap::enclosing(r_mid, slope, c, inv_c)
                } else {
                    ApexCap::OFF
                },
            }
        };
        match *self {
            Primitive::Sphere { radius } => sq([radius; 3], [2.0; 3]),
            Primitive::Ellipsoid { semi_axes } => sq(semi_axes, [2.0; 3]),
            Primitive::Cylinder {
                radius,
                half_height,
            } => {
                let r = inflate(radius * radial);
                sq([r, r, inflate(half_height * axial)], [2.0, 2.0, 8.0])
            }
            Primitive::Cuboid { half_extents } => {
                let s = if enclosing { 3.0f64.powf(0.125) } else { 1.0 };
                sq(half_extents.map(|x| inflate(x * s)), [8.0; 3])
            }
            Primitive::Superquadric {
                semi_axes,
                half_exponents,
            } => sq(semi_axes, half_exponents.map(|m| 2.0 * m)),
            Primitive::ConePaper { d, c } => cone(d, 1.0, c),
            Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            } => cone(r_mid, slope, half_height),
        }
    }

    /// The true solid and the offset of its centre along z in the primitive frame (cones whose apex
    /// lies inside |z| ≤ c are cut at the apex, so their solid is not centred at z = 0).
    pub fn true_solid(&self) -> (Solid, f64) {
        match *self {
            Primitive::Sphere { radius } => (Solid::Ball { radius }, 0.0),
            Primitive::Ellipsoid { semi_axes } => (
                Solid::Ellipsoid {
                    semi_axes: Vector3::from(semi_axes),
                },
                0.0,
            ),
            Primitive::Cylinder {
                radius,
                half_height,
            } => (
                Solid::Cylinder {
                    radius,
                    half_height,
                },
                0.0,
            ),
            Primitive::Cuboid { half_extents } => (
                Solid::Cuboid {
                    half_extents: Vector3::from(half_extents),
                },
                0.0,
            ),
            Primitive::Superquadric {
                semi_axes,
                half_exponents,
            } => (
                Solid::Superquadric {
                    semi_axes: Vector3::from(semi_axes),
                    exponents: Vector3::from(half_exponents.map(|m| 2.0 * m)),
                },
                0.0,
            ),
            Primitive::ConePaper { d, c } => frustum(d, 1.0, c),
            Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            } => frustum(r_mid, slope, half_height),
        }
    }

    /// Radius of an origin-centred ball containing both the true solid and its superquadric under `envelope`.
    pub fn bounding_radius(&self, envelope: Envelope) -> f64 {
        let (solid, offset) = self.true_solid();
        let true_r = solid.bounding_radius() + offset.abs();
        let implicit_r = self.implicit(envelope).level_radius(0.0);
        true_r.max(implicit_r)
    }
}

/// The frustum of r(z) = r_mid + slope·z over |z| ≤ c, cut at the apex if it lies inside.
fn frustum(r_mid: f64, slope: f64, c: f64) -> (Solid, f64) {
    let (mut z0, mut z1) = (-c, c);
    if slope != 0.0 {
        let z_apex = -r_mid / slope;
        if slope > 0.0 {
            z0 = z0.max(z_apex);
        } else {
            z1 = z1.min(z_apex);
        }
    }
    let r = |z: f64| (r_mid + slope * z).max(0.0);
    let half_height = 0.5 * (z1 - z0);
    (
        Solid::TruncatedCone {
            r_bottom: r(z0),
            r_top: r(z1),
            half_height,
        },
        0.5 * (z0 + z1),
    )
}

impl Implicit {
    /// S at `p` (primitive frame).
    #[inline(always)]
    pub fn value(&self, p: &Vector3<f64>) -> f64 {
        self.value_gradient(p).0
    }

    /// S at `p` (primitive frame) and its gradient ∇ₚS.
    #[inline(always)]
    pub fn value_gradient(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        match *self {
            Implicit::Superquadric { inv_h, exponents } => {
                let mut sum = 0.0;
                let mut g = Vector3::zeros();
                for i in 0..3 {
                    let u = p[i] * inv_h[i];
                    let e = exponents[i].e;
                    sum += power(u.abs(), e.value());
                    g[i] = e.derivative(u) * inv_h[i];
                }
                (clamped(sum), clamped_gradient(sum, g))
            }
            Implicit::Cone {
                r_mid,
                slope,
                radial_scale,
                inv_c,
                cap,
            } => {
                let (r, sum, cap_sum) =
                    cone_sum(p.x, p.y, p.z, r_mid, slope, radial_scale, inv_c, &cap);
                let s = cone_value(r, sum, cap_sum);
                // The cap's where it wins: past the apex below the sentinel, and where its sum is
                // below the cone's (or the cone's is NaN).
                if (r <= 0.0 && s < CONE_APEX_SENTINEL)
                    || (r > 0.0 && (cap_sum < sum || sum.is_nan()))
                {
                    let g = 2.0 * Vector3::new(p.x, p.y, p.z - cap.z) * cap.inv_r2;
                    return (s, clamped_gradient(cap_sum, g));
                }
                if r <= 0.0 {
                    return (s, Vector3::zeros());
                }
                if sum >= TERM_CAP {
                    return (s, Vector3::zeros());
                }
                // Below the clamp r² > 0 (else the ratio is 0/0 or ∞), so no component is NaN;
                // next to the apex they may be infinite, which the clamp of the gradient bounds.
                let r2 = r * r;
                let ratio = (p.x * p.x + p.y * p.y) / r2;
                let dratio_dz = if ratio == 0.0 {
                    0.0
                } else {
                    -2.0 * ratio * (radial_scale * slope / r)
                };
                let daxial_dz = Exponent::Int(8).derivative(p.z * inv_c) * inv_c;
                let g = Vector3::new(2.0 * p.x / r2, 2.0 * p.y / r2, dratio_dz + daxial_dz);
                (s, clamped_gradient(sum, g))
            }
        }
    }

    /// Radius of a ball about the primitive's origin that contains the whole region S ≤ `level`
    /// (level 0: the superquadric itself). Superquadric — the box |xᵢ| ≤ hᵢ·(level + 1)^(1/eᵢ);
    /// cone — the cylinder |z| ≤ c·(level + 1)^(1/8), ρ ≤ √(level + 1)·k·(|r_mid| + |slope|·z_max) (the
    /// radial term alone must stay ≤ level + 1, and r(z) is largest at the ends). A point farther
    /// than this from the origin has S > level.
    pub fn level_radius(&self, level: f64) -> f64 {
        let level = (level + 1.0).max(0.0);
        // level^(1/e), with square roots for the paper's exponents (powf costs ~50× more).
        let root = |e: f64| match e {
            2.0 => level.sqrt(),
            4.0 => level.sqrt().sqrt(),
            8.0 => level.sqrt().sqrt().sqrt(),
            _ => level.powf(1.0 / e),
        };
        match self {
            Implicit::Superquadric { inv_h, exponents } => (0..3)
                .map(|i| root(exponents[i].value()) / inv_h[i])
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt(),
            Implicit::Cone {
                r_mid,
                slope,
                radial_scale,
                inv_c,
                cap,
            } => {
                let z_max = root(8.0) / inv_c;
                let rho_max = level.sqrt() * radial_scale * (r_mid.abs() + slope.abs() * z_max);
                let cone = z_max.hypot(rho_max);
                if cap.offset == 0.0 {
                    // The cap's ball |p − (0, 0, z_cap)| ≤ ρ·√(level + 1).
                    cone.max(cap.z.abs() + (level / cap.inv_r2).sqrt())
                } else {
                    cone
                }
            }
        }
    }

    /// Whether every exponent is an integer (no `powf` in the evaluation).
    pub fn is_integer(&self) -> bool {
        match self {
            Implicit::Superquadric { exponents, .. } => {
                exponents.iter().all(ImplicitExponent::is_integer)
            }
            Implicit::Cone { .. } => true,
        }
    }
}

/// S of `implicit` at a point given in the primitive frame; a thin named form of [`Implicit::value`]
/// for callers that pair a point with a superquadric.
pub fn pseudo_distance_point_superquadric(
    implicit: &Implicit,
    p_primitive_point: &Vector3<f64>,
) -> f64 {
    implicit.value(p_primitive_point)
}

/// (S − d_s, (S − d_s) / w), skipping the division when w = 1 (x / 1 = x exactly): the one
/// definition of d̃ and d̂ [31, 32], for every kernel (the AVX-512 batches evaluate it lane-wise,
/// dividing every lane, which gives the same bits).
#[inline(always)]
pub(crate) fn pseudo_distance(s: f64, margin: f64, weight: f64) -> (f64, f64) {
    let d_tilde = s - margin;
    (
        d_tilde,
        if weight == 1.0 {
            d_tilde
        } else {
            d_tilde / weight
        },
    )
}

/// A ball's S from the squared distance q = |p − c|² of a point to its centre (q computed as
/// fma(d_z, d_z, fma(d_y, d_y, d_x·d_x))): min(q/R², [`TERM_CAP`]) − 1. The same as
/// [`ObstacleShape::value`] to rounding (which evaluates the rotated point term by term); the
/// minimum over points is reached where q is least, so the kernels compare q and convert once.
#[inline(always)]
pub(crate) fn ball_value(q: f64, inv_r: f64) -> f64 {
    (q * (inv_r * inv_r)).min(TERM_CAP) - 1.0
}

/// Rᵀ(p − c): the point `p` in the frame at (R, c). Every kernel evaluates it in this order, with
/// fused multiply-adds (exactly rounded, so the same bits with or without FMA hardware):
///
/// ```text
/// d = p − c,   xₐ = fma(R₂ₐ, d_z, fma(R₁ₐ, d_y, R₀ₐ·d_x))
/// ```
#[inline(always)]
pub fn inverse_transform(r: &Matrix3<f64>, c: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    let d = p - c;
    Vector3::from_fn(|a, _| r[(2, a)].mul_add(d.z, r[(1, a)].mul_add(d.y, r[(0, a)] * d.x)))
}

/// Prefix a geometry error's field with a path (`primitives[0].` + `radius`).
pub fn prefix_field(error: GeometryError, prefix: &str) -> GeometryError {
    match error {
        GeometryError::NotFinite { field } => GeometryError::NotFinite {
            field: format!("{prefix}{field}"),
        },
        GeometryError::BadSize { field, value } => GeometryError::BadSize {
            field: format!("{prefix}{field}"),
            value,
        },
        GeometryError::BadExponent { field, value } => GeometryError::BadExponent {
            field: format!("{prefix}{field}"),
            value,
        },
        GeometryError::Invalid { field, reason } => GeometryError::Invalid {
            field: format!("{prefix}{field}"),
            reason,
        },
    }
}

#[cfg(test)]
mod apex_tests;
#[cfg(test)]
mod tests;
