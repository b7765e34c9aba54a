//! The 6×6 symmetric positive-definite algebra of the step: A = JJᵀ (+ μ²I).
//!
//! ```text
//! A = U·D·Uᵀ (U unit lower triangular)   A⁻¹·y = U⁻ᵀ·(D⁻¹·(U⁻¹·y)) by substitutions
//! L⁻¹ = D^(−1/2)·U⁻¹ (A = L·Lᵀ),   tr(A⁻¹) = ‖L⁻¹‖²_F
//! λ_min(A) = 1 / λ_max(A⁻¹)   by power iteration on A⁻¹ with the Rayleigh quotient
//! ```
//!
//! The step's solve is by substitutions, which are backward stable: measured along the bench's
//! configurations, their residuals ‖y − A·x‖ are those of the explicit inverse's solve after a
//! step of iterative refinement (e.g. 4.8e-12 and 4.8e-12 at κ ≈ 5·10⁷; the unrefined explicit
//! solve left 9.5e-12), in two sequential sweeps instead of four products and a residual. The
//! explicit factor L⁻¹ gives tr(A⁻¹) for the σ_min bound of the step, and power iteration costs
//! two of its triangular products per iteration. The iteration starts from the previous call's
//! eigenvector (a control loop moves little between ticks: about 8 solves per tick on the
//! paper's 5.2 run) and stops when the Rayleigh quotient changes by less than 2e-13 relative
//! (or after 500 solves, when the two smallest eigenvalues of A nearly coincide and any vector
//! of their plane is as good).
//!
//! Every function over the triangles is written as const-generic instances per row or column,
//! so that every loop has constant bounds and unrolls into straight-line code (as runtime loops
//! the factor alone cost ~900 instructions; unrolled, ~420).

// Index loops mirror the textbook formulas (L[i][k]·L[j][k]); iterators would hide the triangle.
#![allow(clippy::needless_range_loop)]

pub(super) type M6 = [[f64; 6]; 6];

/// A = U·D·Uᵀ: the strict lower triangle of U (unit lower triangular; the rest of `u` is zero)
/// and 1/dᵢ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ldl {
    u: M6,
    inv_d: [f64; 6],
}

impl Ldl {
    /// The factor of the identity.
    pub(super) const IDENTITY: Self = Self {
        u: [[0.0; 6]; 6],
        inv_d: [1.0; 6],
    };

    /// A's factor into `self`; false (and `self` unusable) when A is not positive definite to
    /// rounding. One division per column lies on the sequential path.
    pub(super) fn factor(&mut self, a: &M6) -> bool {
        let Self { u, inv_d } = self;
        // ud[i][j] = u[i][j]·d[j].
        let mut ud = [[0.0; 6]; 6];
        factor_column::<0>(a, u, &mut ud, inv_d)
            && factor_column::<1>(a, u, &mut ud, inv_d)
            && factor_column::<2>(a, u, &mut ud, inv_d)
            && factor_column::<3>(a, u, &mut ud, inv_d)
            && factor_column::<4>(a, u, &mut ud, inv_d)
            && factor_column::<5>(a, u, &mut ud, inv_d)
    }

    /// A⁻¹·y by substitutions: z = U⁻¹·y, then x = U⁻ᵀ·(D⁻¹·z).
    pub(super) fn solve(&self, y: &[f64; 6]) -> [f64; 6] {
        let mut z = *y;
        forward::<1>(&self.u, &mut z);
        forward::<2>(&self.u, &mut z);
        forward::<3>(&self.u, &mut z);
        forward::<4>(&self.u, &mut z);
        forward::<5>(&self.u, &mut z);
        let mut x: [f64; 6] = std::array::from_fn(|i| z[i] * self.inv_d[i]);
        backward::<4>(&self.u, &mut x);
        backward::<3>(&self.u, &mut x);
        backward::<2>(&self.u, &mut x);
        backward::<1>(&self.u, &mut x);
        backward::<0>(&self.u, &mut x);
        x
    }

    /// L⁻¹ (A = L·Lᵀ) into the lower triangle of `li` (the upper one is left as it was: nothing
    /// here reads it): U⁻¹ column by column, then row i scaled by 1/√dᵢ — computed as √(1/dᵢ),
    /// six square roots side by side and no second division (as accurate: the root halves the
    /// reciprocal's relative error).
    pub(super) fn inverse_factor(&self, li: &mut M6) {
        inverse_column::<0>(&self.u, li);
        inverse_column::<1>(&self.u, li);
        inverse_column::<2>(&self.u, li);
        inverse_column::<3>(&self.u, li);
        inverse_column::<4>(&self.u, li);
        inverse_column::<5>(&self.u, li);
        let scales = self.inv_d.map(f64::sqrt);
        for i in 0..6 {
            for c in 0..6 {
                if c <= i {
                    li[i][c] *= scales[i];
                }
            }
        }
    }
}

/// Row I of the forward substitution: zᵢ −= Σₖ₍ₖ₌₀..ᵢ₎ uᵢₖ·zₖ.
#[inline(always)]
fn forward<const I: usize>(u: &M6, z: &mut [f64; 6]) {
    let mut s = z[I];
    for k in 0..I {
        s -= u[I][k] * z[k];
    }
    z[I] = s;
}

/// Row I of the backward substitution: xᵢ −= Σₖ₍ₖ₌ᵢ₊₁..₆₎ uₖᵢ·xₖ.
#[inline(always)]
fn backward<const I: usize>(u: &M6, x: &mut [f64; 6]) {
    let mut s = x[I];
    for k in I + 1..6 {
        s -= u[k][I] * x[k];
    }
    x[I] = s;
}

/// Column J of U·D·Uᵀ: dⱼ (false unless > 0 and finite), then uᵢⱼ and uᵢⱼ·dⱼ below it.
#[inline(always)]
fn factor_column<const J: usize>(a: &M6, u: &mut M6, ud: &mut M6, inv_d: &mut [f64; 6]) -> bool {
    let mut dj = a[J][J];
    for k in 0..J {
        dj -= u[J][k] * ud[J][k];
    }
    if !(dj > 0.0 && dj.is_finite()) {
        return false;
    }
    let inv = 1.0 / dj;
    inv_d[J] = inv;
    for i in J + 1..6 {
        let mut s = a[i][J];
        for k in 0..J {
            s -= u[i][k] * ud[J][k];
        }
        ud[i][J] = s;
        u[i][J] = s * inv;
    }
    true
}

/// Column C of U⁻¹ (unit lower triangular) into `li`.
#[inline(always)]
fn inverse_column<const C: usize>(u: &M6, li: &mut M6) {
    li[C][C] = 1.0;
    for i in C + 1..6 {
        let mut s = 0.0;
        for k in C..i {
            s -= u[i][k] * li[k][C];
        }
        li[i][C] = s;
    }
}

/// A⁻¹·y = L⁻ᵀ·(L⁻¹·y) from `li` = L⁻¹: two triangular products (power iteration's solve).
#[inline]
pub(super) fn solve(li: &M6, y: &[f64; 6]) -> [f64; 6] {
    let mut u = [0.0; 6];
    for i in 0..6 {
        let mut s = 0.0;
        for k in 0..=i {
            s += li[i][k] * y[k];
        }
        u[i] = s;
    }
    let mut x = [0.0; 6];
    for i in 0..6 {
        let mut s = 0.0;
        for k in i..6 {
            s += li[k][i] * u[k];
        }
        x[i] = s;
    }
    x
}

/// tr(A⁻¹) = ‖L⁻¹‖²_F from `li` = L⁻¹.
pub(super) fn trace_of_inverse(li: &M6) -> f64 {
    let mut t = 0.0;
    for i in 0..6 {
        for k in 0..=i {
            t += li[i][k] * li[i][k];
        }
    }
    t
}

#[inline(always)]
fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]
}

/// The largest eigenvalue of A⁻¹ from `li` = L⁻¹ (A = L·Lᵀ), by power iteration from the unit
/// vector `warm`, which is left holding the eigenvector. Each product is a solve (two triangular
/// products: no explicit A⁻¹ to form), and the value is the Rayleigh quotient, stopped when it
/// changes by less than 2e-13 relative (or after 500 products, when the two largest eigenvalues
/// nearly coincide and any vector of their plane is as good).
pub(super) fn largest_eigenvalue_of_inverse(li: &M6, warm: &mut [f64; 6]) -> f64 {
    let mut x = *warm;
    let norm = dot(&x, &x).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        x = [1.0 / 6f64.sqrt(); 6];
    } else {
        x.iter_mut().for_each(|v| *v /= norm);
    }
    let mut previous = f64::INFINITY;
    let mut rayleigh = 0.0;
    for _ in 0..500 {
        let y = solve(li, &x);
        rayleigh = dot(&x, &y);
        let norm = dot(&y, &y).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            break;
        }
        let inv = 1.0 / norm;
        x = y.map(|v| v * inv);
        if (rayleigh - previous).abs() <= 2e-13 * rayleigh.abs() {
            break;
        }
        previous = rayleigh;
    }
    *warm = x;
    rayleigh
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = B·Bᵀ + δ·I with B 6×7 pseudo-random, one direction of B scaled by `squash` (κ(A)
    /// grows as 1/squash²).
    fn spd_matrix(seed: u64, squash: f64, delta: f64) -> M6 {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut b = [[0.0; 7]; 6];
        for row in &mut b {
            for x in row.iter_mut() {
                *x = next();
            }
        }
        for c in 0..7 {
            b[5][c] = 0.3 * b[4][c] + squash * b[5][c];
        }
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let s: f64 = (0..7).map(|c| b[i][c] * b[j][c]).sum();
                s + if i == j { delta } else { 0.0 }
            })
        })
    }

    fn residual(a: &M6, x: &[f64; 6], y: &[f64; 6]) -> f64 {
        (0..6)
            .map(|i| {
                let ax: f64 = (0..6).map(|k| a[i][k] * x[k]).sum();
                (y[i] - ax).powi(2)
            })
            .sum::<f64>()
            .sqrt()
    }

    fn norm(v: &[f64]) -> f64 {
        v.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    #[test]
    fn substitutions_are_backward_stable_and_agree_with_the_explicit_factor() {
        let y = [0.3, -1.2, 0.7, 2.0, -0.4, 0.9];
        for seed in 0..200 {
            for squash in [1.0, 1e-3, 1e-6] {
                let a = spd_matrix(seed, squash, 1e-14);
                let norm_a: f64 = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
                let mut ldl = Ldl::IDENTITY;
                assert!(ldl.factor(&a), "seed {seed}, squash {squash}");
                let x = ldl.solve(&y);
                // Backward error at the level of rounding, whatever κ.
                let backward = residual(&a, &x, &y) / (norm_a * norm(&x));
                assert!(
                    backward < 1e-15,
                    "seed {seed}, squash {squash}: {backward:e}"
                );
                // The explicit factor's solve: the same x to within κ·ε.
                let mut li = [[0.0; 6]; 6];
                ldl.inverse_factor(&mut li);
                let kappa = norm_a * trace_of_inverse(&li);
                let explicit = solve(&li, &y);
                let diff: Vec<f64> = (0..6).map(|i| x[i] - explicit[i]).collect();
                assert!(
                    norm(&diff) <= 1e-14 * kappa * norm(&x),
                    "seed {seed}, squash {squash}: {:e} at κ ≤ {kappa:e}",
                    norm(&diff) / norm(&x)
                );
            }
        }
    }

    #[test]
    fn only_positive_definite_matrices_factor() {
        let mut ldl = Ldl::IDENTITY;
        assert_eq!(
            ldl.solve(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
        assert!(!ldl.factor(&[[0.0; 6]; 6]));
        let mut indefinite = spd_matrix(7, 1.0, 0.0);
        indefinite[3][3] = -1.0;
        assert!(!ldl.factor(&indefinite));
        let mut nan = spd_matrix(7, 1.0, 0.0);
        nan[2][2] = f64::NAN;
        assert!(!ldl.factor(&nan));
        let mut inf = spd_matrix(7, 1.0, 0.0);
        inf[5][5] = f64::INFINITY;
        assert!(!ldl.factor(&inf));
    }
}
