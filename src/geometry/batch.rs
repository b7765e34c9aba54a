//! The hot loop of the pseudo-distance: one obstacle's S at many points at once.
//!
//! Points are kept as separate x, y, z arrays ("structure of arrays") so that each stage below is a
//! straight loop over points that the compiler turns into SIMD:
//!
//! ```text
//! x_body = Rᵀ(p − c)                        (the obstacle's predicted pose)
//! x_prim = R_offᵀ(x_body − p_off)           (skipped for primitives at the body origin)
//! S_j    = Σ_axes |x_axis/h|^e − 1  or the cone's form, with |u| clamped as in the parent module
//! min over primitives, then over points; ties to the first point, then the first primitive
//! ```
//!
//! Exponents 2, 4, 6 and 8 (every shape of the paper) get loops with the power unrolled; other
//! integers use `powi`, non-integers `powf` — a slower path that the integer shapes never pay for.
//! On x86-64 the kernel is compiled twice, once for AVX2 and once for the baseline (SSE2), and the
//! AVX2 build is chosen at run time when the processor has it. Rust never contracts a·b + c into an
//! FMA on its own, and both builds evaluate the same expressions in the same order, so they give the
//! same bits — and the same bits as the scalar [`ObstacleShape::value`].

use nalgebra::{Matrix3, Vector3};

use super::{CONE_APEX_SENTINEL, Implicit, ObstacleShape, TERM_CAP, cone_value, power};

/// Points as x, y, z arrays, reused between calls.
#[derive(Debug, Clone, Default)]
pub struct PointsSoa {
    /// x coordinates.
    pub x: Vec<f64>,
    /// y coordinates.
    pub y: Vec<f64>,
    /// z coordinates.
    pub z: Vec<f64>,
}

impl PointsSoa {
    /// Replace the contents with `points`.
    pub fn fill(&mut self, points: &[Vector3<f64>]) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        for p in points {
            self.x.push(p.x);
            self.y.push(p.y);
            self.z.push(p.z);
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    fn resize(&mut self, n: usize) {
        self.x.resize(n, 0.0);
        self.y.resize(n, 0.0);
        self.z.resize(n, 0.0);
    }
}

/// Scratch buffers of the kernel (reused; no allocation once sized).
#[derive(Debug, Clone, Default)]
pub struct BatchScratch {
    body: PointsSoa,
    prim: PointsSoa,
    s: Vec<f64>,
    best: Vec<f64>,
    best_prim: Vec<u32>,
}

/// The minimum of an obstacle's S over points: value, point index, primitive index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinValue {
    /// min S.
    pub value: f64,
    /// Index of the point where it is reached.
    pub point: usize,
    /// Index of the primitive.
    pub primitive: usize,
}

/// min over points and primitives of S for `shape` at pose (`rotation`, `position`) (base frame).
pub fn min_value_at_points(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
    scratch: &mut BatchScratch,
) -> MinValue {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked just above).
            return unsafe { min_value_avx2(shape, rotation, position, points, scratch) };
        }
    }
    min_value_kernel(shape, rotation, position, points, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn min_value_avx2(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
    scratch: &mut BatchScratch,
) -> MinValue {
    min_value_kernel(shape, rotation, position, points, scratch)
}

/// out = Rᵀ(p − c) for every point.
#[inline(always)]
fn transform_into(r: &Matrix3<f64>, c: &Vector3<f64>, input: &PointsSoa, out: &mut PointsSoa) {
    let n = input.len();
    out.resize(n);
    let (r00, r10, r20) = (r[(0, 0)], r[(1, 0)], r[(2, 0)]);
    let (r01, r11, r21) = (r[(0, 1)], r[(1, 1)], r[(2, 1)]);
    let (r02, r12, r22) = (r[(0, 2)], r[(1, 2)], r[(2, 2)]);
    let (xs, ys, zs) = (&input.x[..n], &input.y[..n], &input.z[..n]);
    let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
    for k in 0..n {
        let (dx, dy, dz) = (xs[k] - c.x, ys[k] - c.y, zs[k] - c.z);
        ox[k] = r00 * dx + r10 * dy + r20 * dz;
        oy[k] = r01 * dx + r11 * dy + r21 * dz;
        oz[k] = r02 * dx + r12 * dy + r22 * dz;
    }
}

/// s += |u·inv_h|^e (clamped), for every point.
#[inline(always)]
fn add_term(s: &mut [f64], coord: &[f64], inv_h: f64, e: f64, cap: f64) {
    let n = s.len();
    let coord = &coord[..n];
    macro_rules! lanes {
        (|$a:ident| $body:expr) => {
            for k in 0..n {
                let $a = (coord[k] * inv_h).abs().min(cap);
                s[k] += $body;
            }
        };
    }
    // One loop per exponent, so that each is a straight SIMD loop; `power` is the scalar path's formula.
    if e == 2.0 {
        lanes!(|a| power(a, 2.0))
    } else if e == 4.0 {
        lanes!(|a| power(a, 4.0))
    } else if e == 6.0 {
        lanes!(|a| power(a, 6.0))
    } else if e == 8.0 {
        lanes!(|a| power(a, 8.0))
    } else {
        lanes!(|a| power(a, e))
    }
}

#[inline(always)]
fn min_value_kernel(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
    scratch: &mut BatchScratch,
) -> MinValue {
    let n = points.len();
    let BatchScratch {
        body,
        prim,
        s,
        best,
        best_prim,
    } = scratch;
    transform_into(rotation, position, points, body);
    best.clear();
    best.resize(n, f64::INFINITY);
    best_prim.clear();
    best_prim.resize(n, 0);
    s.resize(n, 0.0);
    for (j, placed) in shape.primitives().iter().enumerate() {
        let local: &PointsSoa = if placed.identity {
            body
        } else {
            transform_into(
                &placed.rotation_body_primitive,
                &placed.pose_body_primitive.translation.vector,
                body,
                prim,
            );
            prim
        };
        let s = &mut s[..n];
        match placed.implicit {
            Implicit::Superquadric { inv_h, exponents } => {
                s.fill(-1.0);
                add_term(
                    s,
                    &local.x,
                    inv_h[0],
                    exponents[0].value(),
                    exponents[0].cap,
                );
                add_term(
                    s,
                    &local.y,
                    inv_h[1],
                    exponents[1].value(),
                    exponents[1].cap,
                );
                add_term(
                    s,
                    &local.z,
                    inv_h[2],
                    exponents[2].value(),
                    exponents[2].cap,
                );
            }
            Implicit::Cone {
                r_mid,
                slope,
                radial_scale,
                inv_c,
            } => {
                let cap8 = TERM_CAP.powf(0.125);
                let (xs, ys, zs) = (&local.x[..n], &local.y[..n], &local.z[..n]);
                for k in 0..n {
                    let (r, value) =
                        cone_value(xs[k], ys[k], zs[k], r_mid, slope, radial_scale, inv_c, cap8);
                    s[k] = if r > 0.0 { value } else { CONE_APEX_SENTINEL };
                }
            }
        }
        let j = j as u32;
        let (best, best_prim) = (&mut best[..n], &mut best_prim[..n]);
        for k in 0..n {
            let better = s[k] < best[k];
            best[k] = if better { s[k] } else { best[k] };
            best_prim[k] = if better { j } else { best_prim[k] };
        }
    }
    let mut out = MinValue {
        value: f64::INFINITY,
        point: 0,
        primitive: 0,
    };
    for k in 0..n {
        if best[k] < out.value {
            out = MinValue {
                value: best[k],
                point: k,
                primitive: best_prim[k] as usize,
            };
        }
    }
    out
}
