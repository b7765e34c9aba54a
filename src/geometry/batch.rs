//! The hot loop of the pseudo-distance: one obstacle's S at many points at once.
//!
//! Points are packed in chunks of [`LANES`] (x, y, z arrays per chunk; the last chunk padded by
//! repeating the last point, which can never win: ties go to the first index). For every chunk all
//! stages run in registers, each a fixed-width loop that the compiler turns into SIMD:
//!
//! ```text
//! x_body = Rᵀ(p − c)                        (the obstacle's predicted pose)
//! x_prim = R_offᵀ(x_body − p_off)           (skipped for primitives at the body origin)
//! S_j    = min(Σ_axes |x_axis/h|^e, TERM_CAP) − 1  or the cone's form with its cap, clamped alike
//! min over primitives, then over points; ties to the first point, then the first primitive
//! ```
//!
//! Exponents 2, 4, 6 and 8 (every shape of the paper) are unrolled products; other integers use
//! `powi`, non-integers `powf` — a slower path that the integer shapes never pay for. On x86-64 the
//! kernel is compiled twice, for AVX2 and for the baseline (SSE2), and the AVX2 build is chosen at
//! run time when the processor has it (with FMA). Rust never contracts a·b + c into an FMA on its
//! own; the transform Rᵀ(p − c) is written with fused multiply-adds ([`super::inverse_transform`],
//! exactly rounded with or without FMA hardware) and both builds evaluate the same expressions in
//! the same order, so they give the same bits — the same as the scalar [`ObstacleShape::value`] at
//! [`super::inverse_transform`] of the point, and as every kernel of [`super::wide`]. One
//! exception to the scalar: a lone sphere at its body origin ([`ObstacleShape::ball`]) is evaluated
//! from the squared distance to its centre in every kernel (no rotation), equal to the scalar value
//! to rounding.

// Lane loops index several arrays in step; iterators would obscure that they are one SIMD op.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use super::{
    Implicit, ObstacleShape, ball_value, clamped, cone_sum, cone_value, power, squared_distance,
};

/// Points per chunk (four f64 fill one AVX2 register).
pub const LANES: usize = 4;

type Lanes = [f64; LANES];

/// One chunk of points.
#[derive(Debug, Clone, Copy, Default)]
struct Chunk {
    x: Lanes,
    y: Lanes,
    z: Lanes,
}

/// Points packed for the kernel, reused between calls (no allocation once sized).
#[derive(Debug, Clone, Default)]
pub struct PointsSoa {
    chunks: Vec<Chunk>,
    len: usize,
}

impl PointsSoa {
    /// Replace the contents with `points`.
    pub fn fill(&mut self, points: &[Vector3<f64>]) {
        self.len = points.len();
        self.chunks.clear();
        let Some(last) = points.last() else { return };
        for group in points.chunks(LANES) {
            let at = |k: usize| group.get(k).unwrap_or(last);
            self.chunks.push(Chunk {
                x: std::array::from_fn(|k| at(k).x),
                y: std::array::from_fn(|k| at(k).y),
                z: std::array::from_fn(|k| at(k).z),
            });
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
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
/// With no points the value is +∞.
pub fn min_value_at_points(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
) -> MinValue {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2() {
            // SAFETY: the processor has AVX2 and FMA (checked just above).
            return unsafe { min_value_avx2(shape, rotation, position, points) };
        }
    }
    min_value_kernel(shape, rotation, position, points)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn min_value_avx2(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
) -> MinValue {
    min_value_kernel(shape, rotation, position, points)
}

/// Rᵀ(p − c) for every lane: [`inverse_transform`] lane-wise.
#[inline(always)]
fn transform(r: &Matrix3<f64>, c: &Vector3<f64>, p: &Chunk) -> Chunk {
    let mut out = Chunk::default();
    let column = |a: usize, dx: f64, dy: f64, dz: f64| {
        r[(2, a)].mul_add(dz, r[(1, a)].mul_add(dy, r[(0, a)] * dx))
    };
    for k in 0..LANES {
        let (dx, dy, dz) = (p.x[k] - c.x, p.y[k] - c.y, p.z[k] - c.z);
        out.x[k] = column(0, dx, dy, dz);
        out.y[k] = column(1, dx, dy, dz);
        out.z[k] = column(2, dx, dy, dz);
    }
    out
}

/// s += |u·inv_h|^e for every lane.
#[inline(always)]
fn add_term(s: &mut Lanes, coord: &Lanes, inv_h: f64, e: f64) {
    macro_rules! lanes {
        ($e:expr) => {
            for k in 0..LANES {
                s[k] += power((coord[k] * inv_h).abs(), $e);
            }
        };
    }
    // One loop per exponent so that each is straight SIMD code with the power unrolled.
    if e == 2.0 {
        lanes!(2.0)
    } else if e == 4.0 {
        lanes!(4.0)
    } else if e == 6.0 {
        lanes!(6.0)
    } else if e == 8.0 {
        lanes!(8.0)
    } else {
        lanes!(e)
    }
}

#[inline(always)]
fn min_value_kernel(
    shape: &ObstacleShape,
    rotation: &Matrix3<f64>,
    position: &Vector3<f64>,
    points: &PointsSoa,
) -> MinValue {
    let mut out = MinValue {
        value: f64::INFINITY,
        point: 0,
        primitive: 0,
    };
    if let Some(inv_r) = shape.ball() {
        // The least squared distance to the centre, then its S.
        for (chunk_index, chunk) in points.chunks.iter().enumerate() {
            for k in 0..LANES {
                let p = Vector3::new(chunk.x[k], chunk.y[k], chunk.z[k]);
                let q = squared_distance(&p, position);
                if q < out.value {
                    out.value = q;
                    out.point = chunk_index * LANES + k;
                }
            }
        }
        if !points.is_empty() {
            out.value = ball_value(out.value, inv_r);
        }
        return out;
    }
    for (chunk_index, chunk) in points.chunks.iter().enumerate() {
        let body = transform(rotation, position, chunk);
        let mut best: Lanes = [f64::INFINITY; LANES];
        let mut best_prim: Lanes = [0.0; LANES];
        for (j, placed) in shape.primitives().iter().enumerate() {
            let offset = &placed.pose_body_primitive.translation.vector;
            let local = if placed.identity {
                body
            } else if placed.unrotated {
                Chunk {
                    x: std::array::from_fn(|k| body.x[k] - offset.x),
                    y: std::array::from_fn(|k| body.y[k] - offset.y),
                    z: std::array::from_fn(|k| body.z[k] - offset.z),
                }
            } else {
                transform(&placed.rotation_body_primitive, offset, &body)
            };
            let mut s: Lanes = [0.0; LANES];
            match placed.implicit {
                Implicit::Superquadric { inv_h, exponents } => {
                    add_term(&mut s, &local.x, inv_h[0], exponents[0].value());
                    add_term(&mut s, &local.y, inv_h[1], exponents[1].value());
                    add_term(&mut s, &local.z, inv_h[2], exponents[2].value());
                    s = s.map(clamped);
                }
                Implicit::Cone {
                    r_mid,
                    slope,
                    radial_scale,
                    inv_c,
                    cap,
                } => {
                    for k in 0..LANES {
                        let (r, sum, cap_sum) = cone_sum(
                            local.x[k],
                            local.y[k],
                            local.z[k],
                            r_mid,
                            slope,
                            radial_scale,
                            inv_c,
                            &cap,
                        );
                        s[k] = cone_value(r, sum, cap_sum);
                    }
                }
            }
            let j = j as f64;
            for k in 0..LANES {
                let better = s[k] < best[k];
                best[k] = if better { s[k] } else { best[k] };
                best_prim[k] = if better { j } else { best_prim[k] };
            }
        }
        for k in 0..LANES {
            if best[k] < out.value {
                out = MinValue {
                    value: best[k],
                    point: chunk_index * LANES + k,
                    primitive: best_prim[k] as usize,
                };
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Envelope, Primitive};
    use nalgebra::{Isometry3, Rotation3};

    #[test]
    fn the_kernel_agrees_with_the_scalar_path_to_the_bit() {
        let [cylinder, cone] = crate::geometry::tests::cylinder_and_cone(0.3, 0.1);
        let superquadric = (
            Primitive::Superquadric {
                semi_axes: [0.2, 0.3, 0.1],
                half_exponents: [1.5, 1.25, 3.0],
            },
            Isometry3::translation(0.3, 0.0, 0.0),
        );
        let shape = ObstacleShape::new(
            &[cylinder, cone, superquadric],
            0.1,
            1.0,
            Envelope::Enclosing,
        )
        .unwrap();
        let rotation = Rotation3::from_euler_angles(0.3, -0.2, 0.9).into_inner();
        let position = Vector3::new(0.2, -0.1, 0.4);
        for n in 1..=13 {
            let pts: Vec<Vector3<f64>> = (0..n)
                .map(|k| {
                    Vector3::new(
                        (k as f64 * 0.7).sin(),
                        (k as f64 * 1.3).cos(),
                        0.1 * k as f64,
                    )
                })
                .collect();
            let mut soa = PointsSoa::default();
            soa.fill(&pts);
            let got = min_value_at_points(&shape, &rotation, &position, &soa);
            let mut want = MinValue {
                value: f64::INFINITY,
                point: 0,
                primitive: 0,
            };
            for (k, p) in pts.iter().enumerate() {
                let (s, j) =
                    shape.value(&crate::geometry::inverse_transform(&rotation, &position, p));
                if s < want.value {
                    want = MinValue {
                        value: s,
                        point: k,
                        primitive: j,
                    };
                }
            }
            assert_eq!(got, want, "{n} points");
            assert_eq!(min_value_kernel(&shape, &rotation, &position, &soa), want);
        }
        let empty = PointsSoa::default();
        assert_eq!(
            min_value_at_points(&shape, &rotation, &position, &empty).value,
            f64::INFINITY
        );
    }
}
