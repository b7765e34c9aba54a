//! The solids parry lacks, and parry's y-axis shapes seen along z: their support maps and
//! point projections (the formulas are in the parent module's docs).

use super::*;

/// A parry shape whose axis is its local y, seen in a frame whose axis is z (or −z).
///
/// The solid → parry map (x, y, z) ↦ (y, s z, s x), s = ±1, is a rotation (a permutation with
/// determinant +1) taking s·z to y, and is exact in floating point.
pub(super) struct AxisZ<S> {
    inner: S,
    sign: f64,
}

impl<S> AxisZ<S> {
    /// Shape's +y along the solid's +z.
    pub(super) fn up(inner: S) -> Self {
        AxisZ { inner, sign: 1.0 }
    }
    /// Shape's +y along the solid's −z.
    pub(super) fn down(inner: S) -> Self {
        AxisZ { inner, sign: -1.0 }
    }
    fn to_shape(&self, v_solid: Vector) -> Vector {
        let s = self.sign;
        Vector::new(v_solid.y, s * v_solid.z, s * v_solid.x)
    }
    fn to_solid(&self, v_shape: Vector) -> Vector {
        let s = self.sign;
        Vector::new(s * v_shape.z, v_shape.x, s * v_shape.y)
    }
}

impl<S: SupportMap> SupportMap for AxisZ<S> {
    fn local_support_point(&self, d_solid: Vector) -> Vector {
        self.to_solid(self.inner.local_support_point(self.to_shape(d_solid)))
    }
}

impl<S: PointQuery> Projector for AxisZ<S> {
    fn project_outside(&self, p_solid: Vector) -> Option<Vector> {
        let projection = self.inner.project_local_point(self.to_shape(p_solid), true);
        (!projection.is_inside).then(|| self.to_solid(projection.point))
    }
}

impl Projector for Cuboid {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let projection = self.project_local_point(p, true);
        (!projection.is_inside).then_some(projection.point)
    }
}

/// The truncated cone (both radii may be anything >= 0).
pub(super) struct FrustumShape {
    pub(super) r_bottom: f64,
    pub(super) r_top: f64,
    pub(super) half_height: f64,
}

impl SupportMap for FrustumShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let rho = (dir.x * dir.x + dir.y * dir.y).sqrt();
        let (ux, uy) = if rho > 0.0 {
            (dir.x / rho, dir.y / rho)
        } else {
            (0.0, 0.0)
        };
        let reach_top = self.r_top * rho + self.half_height * dir.z;
        let reach_bottom = self.r_bottom * rho - self.half_height * dir.z;
        if reach_top >= reach_bottom {
            Vector::new(self.r_top * ux, self.r_top * uy, self.half_height)
        } else {
            Vector::new(self.r_bottom * ux, self.r_bottom * uy, -self.half_height)
        }
    }
}

impl Projector for FrustumShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let (r_b, r_t, h) = (self.r_bottom, self.r_top, self.half_height);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if p.z.abs() <= h {
            let r_at_z = if h > 0.0 {
                r_b + (r_t - r_b) * (p.z + h) / (2.0 * h)
            } else {
                r_b.max(r_t)
            };
            if rho <= r_at_z {
                return None;
            }
        }
        // Nearest point of the meridian edges: top, bottom, slanted side.
        let edges = [
            ((0.0, h), (r_t, h)),
            ((0.0, -h), (r_b, -h)),
            ((r_b, -h), (r_t, h)),
        ];
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for ((ar, az), (br, bz)) in edges {
            let (er, ez) = (br - ar, bz - az);
            let length_sq = er * er + ez * ez;
            let t = if length_sq > 0.0 {
                (((rho - ar) * er + (p.z - az) * ez) / length_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qr, qz) = (ar + er * t, az + ez * t);
            let distance_sq = (rho - qr) * (rho - qr) + (p.z - qz) * (p.z - qz);
            if distance_sq < best.0 {
                best = (distance_sq, qr, qz);
            }
        }
        let (ux, uy) = if rho > 0.0 {
            (p.x / rho, p.y / rho)
        } else {
            (1.0, 0.0)
        };
        Some(Vector::new(best.1 * ux, best.1 * uy, best.2))
    }
}

/// The ellipsoid with the given semi-axes.
pub(super) struct EllipsoidShape {
    pub(super) semi_axes: Vector,
}

impl SupportMap for EllipsoidShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let a_dir = self.semi_axes * dir;
        let norm = a_dir.length();
        if norm > 0.0 && norm.is_finite() {
            self.semi_axes * a_dir / norm
        } else {
            Vector::ZERO
        }
    }
}

impl Projector for EllipsoidShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let h = self.semi_axes.to_array();
        let p = p.to_array();
        let level: f64 = (0..3)
            .map(|i| match (p[i] == 0.0, h[i] > 0.0) {
                (true, _) => 0.0,
                (false, true) => (p[i] / h[i]) * (p[i] / h[i]),
                (false, false) => f64::INFINITY,
            })
            .sum();
        if level <= 1.0 {
            return None;
        }
        // φ(t) = Σ (h_i p_i / (t + h_i²))² − 1, convex decreasing; Newton from the left.
        let mut t = (0..3)
            .map(|i| h[i] * p[i].abs() - h[i] * h[i])
            .fold(0.0, f64::max);
        for _ in 0..100 {
            let (mut phi, mut dphi) = (-1.0, 0.0);
            for i in 0..3 {
                if h[i] > 0.0 {
                    let ratio = h[i] * p[i] / (t + h[i] * h[i]);
                    phi += ratio * ratio;
                    dphi -= 2.0 * ratio * ratio / (t + h[i] * h[i]);
                }
            }
            let step = -phi / dphi;
            if !step.is_finite() || step <= 0.0 {
                break;
            }
            t += step;
            if step <= 1e-16 * t {
                break;
            }
        }
        let x: [f64; 3] = std::array::from_fn(|i| {
            if h[i] > 0.0 {
                h[i] * h[i] * p[i] / (t + h[i] * h[i])
            } else {
                0.0
            }
        });
        Some(Vector::from_array(x))
    }
}

/// The convex superquadric (exponents >= 2).
pub(super) struct SuperquadricShape {
    semi_axes: Vector,
    exponents: Vector,
    /// ln μ of the previous projection, to warm-start the next one (NaN: none yet).
    last_ln_mu: Cell<f64>,
    /// (ln y_i, d ln y_i / d ln μ) of the previous axis solves, at ln μ = `last_axis_ln_mu`: their
    /// warm starts (NaN: none yet).
    last_axis: [Cell<(f64, f64)>; 3],
    /// ln μ of the previous axis solves.
    last_axis_ln_mu: Cell<f64>,
}

impl SuperquadricShape {
    pub(super) fn new(semi_axes: Vector, exponents: Vector) -> Self {
        SuperquadricShape {
            semi_axes,
            exponents,
            last_ln_mu: Cell::new(f64::NAN),
            last_axis: std::array::from_fn(|_| Cell::new((f64::NAN, 0.0))),
            last_axis_ln_mu: Cell::new(0.0),
        }
    }
}

impl SupportMap for SuperquadricShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let d = dir.to_array();
        let h = self.semi_axes.to_array();
        let e = self.exponents.to_array();
        // ln a_i, a_i = |d_i| h_i / e_i; inactive components (a_i = 0) are None.
        let ln_a: [Option<f64>; 3] = std::array::from_fn(|i| {
            let a = d[i].abs() * h[i] / e[i];
            (a > 0.0 && a.is_finite()).then(|| a.ln())
        });
        let Some(ln_a_max) = ln_a.iter().flatten().copied().reduce(f64::max) else {
            return Vector::ZERO;
        };
        let q: [f64; 3] = std::array::from_fn(|i| e[i] / (e[i] - 1.0));
        // t_i = ln a_i − max ln a ≤ 0; unknown τ = σ + max ln a, from 0 where G ≥ 0.
        let t: [Option<f64>; 3] = std::array::from_fn(|i| ln_a[i].map(|l| l - ln_a_max));
        let mut tau = 0.0_f64;
        for _ in 0..64 {
            let (mut f, mut df) = (0.0, 0.0);
            for i in 0..3 {
                if let Some(t_i) = t[i] {
                    let w = (q[i] * (t_i + tau)).exp();
                    f += w;
                    df += q[i] * w;
                }
            }
            // G = ln F, G' = F'/F; Newton from the right of the root.
            let step = f.ln() * f / df;
            if !step.is_finite() || step <= 0.0 {
                break;
            }
            tau -= step;
            if step <= 1e-16 * (1.0 + tau.abs()) {
                break;
            }
        }
        let x: [f64; 3] = std::array::from_fn(|i| match t[i] {
            Some(t_i) => d[i].signum() * h[i] * ((t_i + tau) / (e[i] - 1.0)).exp(),
            None => 0.0,
        });
        Vector::from_array(x)
    }
}

impl Projector for SuperquadricShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let h = self.semi_axes.to_array();
        let e = self.exponents.to_array();
        let p = p.to_array();
        let level: f64 = (0..3)
            .map(|i| match (p[i] == 0.0, h[i] > 0.0) {
                (true, _) => 0.0,
                (false, true) => (p[i].abs() / h[i]).powf(e[i]),
                (false, false) => f64::INFINITY,
            })
            .sum();
        if level <= 1.0 {
            return None;
        }
        // Active axes: π_i = |p_i|/h_i > 0, k_i = e_i/h_i²; the others have x_i = 0.
        // Active axes: (π_i, k_i, ln π_i, ln k_i).
        let active: [Option<(f64, f64, f64, f64)>; 3] = std::array::from_fn(|i| {
            (h[i] > 0.0 && p[i] != 0.0).then(|| {
                let (pi, k) = (p[i].abs() / h[i], e[i] / (h[i] * h[i]));
                (pi, k, pi.ln(), k.ln())
            })
        });
        // With zero semi-axes the solid is flat: if p lies over it, drop the flat coordinates.
        let level_active: f64 = active
            .iter()
            .zip(e)
            .filter_map(|(axis, e_i)| axis.map(|(pi, ..)| pi.powf(e_i)))
            .sum();
        if level_active <= 1.0 {
            let x: [f64; 3] = std::array::from_fn(|i| if h[i] > 0.0 { p[i] } else { 0.0 });
            return Some(Vector::from_array(x));
        }
        // For ν = ln μ: ln y_i(μ), ln C(ν) with C = Σ y_i^{e_i}, and d ln C / dν.
        let evaluate = |ln_mu: f64| -> ([f64; 3], f64, f64) {
            let mut ln_y = [f64::NEG_INFINITY; 3];
            let (mut c, mut dc) = (0.0, 0.0);
            for i in 0..3 {
                if let Some((_, _, ln_pi, ln_k)) = active[i] {
                    let ln_s = ln_k + ln_mu;
                    // Warm start: the previous root moved to first order in ν.
                    let (w_last, slope_last) = self.last_axis[i].get();
                    let w_start = w_last + slope_last * (ln_mu - self.last_axis_ln_mu.get());
                    let w = superquadric_axis_root(ln_s, ln_pi, e[i], w_start);
                    ln_y[i] = w;
                    let y_e = (e[i] * w).exp();
                    // A = s y^{e−2}: dw/dν = −A / (1 + (e − 1) A), d(y^e)/dν = e y^e dw/dν.
                    let a = (ln_s + (e[i] - 2.0) * w).exp();
                    let slope = if a.is_finite() {
                        -a / (1.0 + (e[i] - 1.0) * a)
                    } else {
                        -1.0 / (e[i] - 1.0)
                    };
                    self.last_axis[i].set((w, slope));
                    c += y_e;
                    dc += e[i] * y_e * slope;
                }
            }
            self.last_axis_ln_mu.set(ln_mu);
            (ln_y, c.ln(), dc / c)
        };
        // Initial ln μ: warm start, else the one-axis estimate μ = (π − 1) h²/e.
        let mut ln_mu = self.last_ln_mu.get();
        if !ln_mu.is_finite() {
            let estimate = active
                .iter()
                .flatten()
                .map(|&(pi, k, ..)| (pi - 1.0) / k)
                .fold(0.0, f64::max);
            ln_mu = if estimate > 0.0 {
                estimate.ln()
            } else {
                let k_max = active
                    .iter()
                    .flatten()
                    .map(|&(_, k, ..)| k)
                    .fold(0.0, f64::max);
                (0.1 / k_max).ln()
            };
        }
        // Newton on ln C(ν) = 0 inside the bracket [lo, hi] (ln C > 0 at lo, < 0 at hi), steps
        // clamped to ±4 (a factor 55 in μ) while the bracket is open, bisection as the fallback.
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut ln_y = [f64::NEG_INFINITY; 3];
        let mut converged = false;
        for _ in 0..300 {
            let (y, ln_c, d_ln_c) = evaluate(ln_mu);
            ln_y = y;
            if ln_c.abs() <= 4.0 * f64::EPSILON {
                converged = true;
                break;
            }
            if ln_c > 0.0 || ln_c.is_nan() {
                lo = ln_mu;
            } else {
                hi = ln_mu;
            }
            let newton = (ln_mu - ln_c / d_ln_c).clamp(ln_mu - 4.0, ln_mu + 4.0);
            let next = if newton > lo && newton < hi {
                newton
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if lo.is_finite() {
                lo + 4.0
            } else {
                hi - 4.0
            };
            if (next - ln_mu).abs() <= 1e-15 * (1.0 + ln_mu.abs()) {
                ln_mu = next;
                ln_y = evaluate(ln_mu).0;
                converged = true;
                break;
            }
            ln_mu = next;
        }
        self.last_ln_mu
            .set(if converged { ln_mu } else { f64::NAN });
        let x: [f64; 3] = std::array::from_fn(|i| {
            if active[i].is_some() {
                p[i].signum() * h[i] * ln_y[i].exp()
            } else {
                0.0
            }
        });
        Some(Vector::from_array(x))
    }
}

/// ln y for the root y > 0 of y + s·y^{e−1} = π (s > 0, π > 0, e >= 2), given ln s and ln π.
///
/// In w = ln y the equation is G(w) = w + softplus(ln s + (e − 2) w) − ln π = 0 with G convex
/// and increasing (G' ≥ 1), so Newton's method converges from any start (after at most one step
/// it approaches from the right, monotonically, and quadratically). `w_start` is a warm start (NaN: none, then
/// w₀ = min(ln π, (ln π − ln s)/(e − 1)), where G ≥ 0).
pub(super) fn superquadric_axis_root(ln_s: f64, ln_pi: f64, e: f64, w_start: f64) -> f64 {
    if e == 2.0 {
        return ln_pi - ln_s.exp().ln_1p();
    }
    let mut w = if w_start.is_finite() {
        w_start
    } else {
        ln_pi.min((ln_pi - ln_s) / (e - 1.0))
    };
    for _ in 0..60 {
        let z = ln_s + (e - 2.0) * w;
        let (softplus, sigmoid) = if z > 0.0 {
            let ez = (-z).exp();
            (z + ez.ln_1p(), 1.0 / (1.0 + ez))
        } else {
            let ez = z.exp();
            (ez.ln_1p(), ez / (1.0 + ez))
        };
        let step = (w + softplus - ln_pi) / (1.0 + (e - 2.0) * sigmoid);
        if !step.is_finite() {
            break;
        }
        w -= step;
        // Newton's error after this step is at most (e − 2)²/8 · step² (G'' ≤ (e − 2)²/4, G' ≥ 1),
        // below 1e-16 once |step| (e − 1) ≤ 1e-8.
        if step.abs() * (e - 1.0) <= 1e-8 * (1.0 + w.abs()) {
            break;
        }
    }
    w
}

/// Smallest origin-centred ball around the convex superquadric (see [`Solid::bounding_radius`]),
/// for semi-axes of order 1.
///
/// With c_i = h_i², p_i = 2/e_i ∈ (0, 1]: maximise Σ c_i u_i^{p_i} on the simplex. KKT: the
/// terms with e_i = 2 are linear (only the largest such c, `c_lin`, can carry mass, and then the
/// multiplier λ equals it); a curved term carries u_i(λ) = (c_i p_i / λ)^{1/(1−p_i)}. If the
/// curved terms at λ = c_lin need at most the whole unit mass, the rest goes to the linear term;
/// otherwise Σ u_i(λ) = 1 is solved for λ by Newton on its logarithm in τ = −ln λ (convex,
/// increasing), from the right.
pub(super) fn superquadric_bounding_radius(
    semi_axes: &Vector3<f64>,
    exponents: &Vector3<f64>,
) -> f64 {
    let mut c_lin = 0.0_f64;
    // (ln(c_i p_i), b_i = 1/(1 − p_i), c_i, p_i) of the curved terms.
    let mut curved = [None; 3];
    for i in 0..3 {
        let c = semi_axes[i] * semi_axes[i];
        if c <= 0.0 {
            continue;
        }
        let e = exponents[i];
        if e <= 2.0 {
            c_lin = c_lin.max(c);
        } else {
            let p = 2.0 / e;
            curved[i] = Some(((c * p).ln(), e / (e - 2.0), c, p));
        }
    }
    // (Σ u_i, Σ c_i u_i^{p_i}) with ln u_i = b_i (ln(c_i p_i) + τ).
    let mass_and_value = |tau: f64| -> (f64, f64) {
        let (mut mass, mut value) = (0.0, 0.0);
        for &(ln_cp, b, c, p) in curved.iter().flatten() {
            let ln_u = b * (ln_cp + tau);
            mass += ln_u.exp();
            value += c * (p * ln_u).exp();
        }
        (mass, value)
    };
    if curved.iter().all(Option::is_none) {
        return c_lin.sqrt();
    }
    if c_lin > 0.0 {
        let (mass, value) = mass_and_value(-c_lin.ln());
        if mass <= 1.0 {
            return (value + (1.0 - mass) * c_lin).sqrt();
        }
    }
    // Start where one term alone has unit mass (so the total is >= 1), then Newton leftward.
    let mut tau = curved
        .iter()
        .flatten()
        .map(|&(ln_cp, ..)| -ln_cp)
        .fold(f64::INFINITY, f64::min);
    for _ in 0..200 {
        let (mut mass, mut d_mass) = (0.0, 0.0);
        for &(ln_cp, b, ..) in curved.iter().flatten() {
            let u = (b * (ln_cp + tau)).exp();
            mass += u;
            d_mass += b * u;
        }
        let step = mass.ln() * mass / d_mass;
        if !step.is_finite() || step <= 0.0 {
            break;
        }
        tau -= step;
        if step <= 1e-16 * (1.0 + tau.abs()) {
            break;
        }
    }
    mass_and_value(tau).1.sqrt()
}
