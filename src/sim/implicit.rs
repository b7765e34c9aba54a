//! The implicit surfaces the planner evaluates, as plain numbers for drawing: per obstacle, its
//! envelope and, per primitive, the parameters of its [`Implicit`] as [`Primitive::implicit`]
//! built them under that envelope. `Session.implicits` carries them (and `POST /implicits`
//! answers them for a scenario), so a viewer meshes exactly the S the planner uses instead of
//! keeping a copy of the envelope rules.
//!
//! In the primitive's frame (its `offset` in the obstacle's body frame):
//!
//! ```text
//! superquadric  S = |x/h₁|^e₁ + |y/h₂|^e₂ + |z/h₃|^e₃ − 1                 h = semi_axes, e = exponents
//! cone          S = min((x² + y²)/(k·r(z))² + (z/c′)⁸, cap) − 1  where r(z) > 0,
//!                   min(1e6, cap − 1) past the apex (r(z) ≤ 0)
//!               r(z) = r_mid + slope·z,  k = radial_scale,  c′ = half_height (envelope applied)
//!               cap = (x² + y² + (z − z_cap)²)/ρ²      apex_cap {z, radius: ρ}; null: no cap
//! ```
//!
//! So the surface S = 0 is the union of the cone's (over r(z) > 0) and the cap's ball.
//!
//! [`Primitive::implicit`]: crate::geometry::Primitive::implicit

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::Simulation;
use super::frame::IdMap;
use crate::geometry::{Envelope, Implicit, ObstacleShape};

/// One obstacle's implicit surfaces, as the planner evaluates them now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ObstacleImplicit {
    /// The envelope in force: the obstacle's own, else the planner's.
    pub envelope: Envelope,
    /// One per primitive, in the order of `ObstacleSpec.primitives`, each in that primitive's
    /// frame (its `offset`).
    pub primitives: Vec<PrimitiveImplicit>,
}

/// A primitive's inside-outside function S (envelope applied); the formulas are in
/// `docs/api.md` and `src/sim/implicit.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PrimitiveImplicit {
    /// S = |x/h₁|^e₁ + |y/h₂|^e₂ + |z/h₃|^e₃ − 1.
    #[schemars(title = "SuperquadricImplicit")]
    Superquadric {
        /// h₁ h₂ h₃, m.
        semi_axes: [f64; 3],
        /// e₁ e₂ e₃ (each ≥ 2).
        exponents: [f64; 3],
    },
    /// S = min((x² + y²)/(k·r(z))² + (z/c′)⁸, cap) − 1, r(z) = r_mid + slope·z (past the apex,
    /// r(z) ≤ 0: min(1e6, cap − 1)).
    #[schemars(title = "ConeImplicit")]
    Cone {
        /// Radius at z = 0 before the radial scale, m.
        r_mid: f64,
        /// dr/dz.
        slope: f64,
        /// k, the envelope's radial scale (1 under the paper's).
        radial_scale: f64,
        /// c′, the envelope's half-height, m.
        half_height: f64,
        /// The ball S takes the minimum with at the narrow end; null when there is none.
        apex_cap: Option<ApexCapImplicit>,
    },
}

/// A cone's apex cap: the ball |p − (0, 0, z)| ≤ radius.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ApexCapImplicit {
    /// Centre on the axis, m (primitive frame).
    pub z: f64,
    /// ρ, m.
    pub radius: f64,
}

impl From<&Implicit> for PrimitiveImplicit {
    fn from(implicit: &Implicit) -> Self {
        match *implicit {
            Implicit::Superquadric { inv_h, exponents } => PrimitiveImplicit::Superquadric {
                semi_axes: inv_h.map(|x| 1.0 / x),
                exponents: exponents.map(|e| e.value()),
            },
            Implicit::Cone {
                r_mid,
                slope,
                radial_scale,
                inv_c,
                cap,
            } => {
                let radius = cap.radius();
                PrimitiveImplicit::Cone {
                    r_mid,
                    slope,
                    radial_scale,
                    half_height: 1.0 / inv_c,
                    apex_cap: radius
                        .is_finite()
                        .then_some(ApexCapImplicit { z: cap.z, radius }),
                }
            }
        }
    }
}

impl From<&ObstacleShape> for ObstacleImplicit {
    fn from(shape: &ObstacleShape) -> Self {
        Self {
            envelope: shape.envelope(),
            primitives: shape
                .primitives()
                .iter()
                .map(|p| PrimitiveImplicit::from(p.implicit()))
                .collect(),
        }
    }
}

/// Every obstacle's implicit surfaces in `sim` now, by id in scenario order.
pub fn implicits(sim: &Simulation) -> IdMap<ObstacleImplicit> {
    IdMap(
        sim.obstacle_shapes()
            .map(|(id, shape)| (id.clone(), ObstacleImplicit::from(shape)))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Primitive;

    #[test]
    fn an_enclosing_cone_sends_its_cap_and_a_paper_one_none() {
        let cone = Primitive::TruncatedCone {
            r_mid: 0.225,
            slope: -0.375,
            half_height: 0.2,
        };
        let enclosing = PrimitiveImplicit::from(&cone.implicit(Envelope::Enclosing));
        let paper = PrimitiveImplicit::from(&cone.implicit(Envelope::Paper));
        assert!(matches!(
            enclosing,
            PrimitiveImplicit::Cone { apex_cap: Some(c), .. } if c.radius > 0.0 && c.z == 0.2
        ));
        assert!(matches!(
            paper,
            PrimitiveImplicit::Cone { apex_cap: None, radial_scale, half_height, .. }
                if radial_scale == 1.0 && half_height == 0.2
        ));
    }
}
