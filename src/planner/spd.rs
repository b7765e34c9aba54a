//! The 6×6 symmetric positive-definite algebra of the step: A = JJᵀ (+ μ²I).
//!
//! ```text
//! A = L·Lᵀ (Cholesky),   A⁻¹ = L⁻ᵀ·L⁻¹,   J⁺·y = Jᵀ·(L⁻ᵀ·(L⁻¹·y)),   tr(A⁻¹) = ‖L⁻¹‖²_F
//! λ_min(A) = 1 / λ_max(A⁻¹)   by power iteration on A⁻¹ with the Rayleigh quotient
//! ```
//!
//! The explicit factor L⁻¹ turns every solve into two triangular matrix–vector products (no
//! sequential substitutions) and gives tr(A⁻¹) for the σ_min bound of the step; power iteration
//! costs one such solve per iteration. The iteration starts from the previous call's eigenvector
//! (a control loop moves little between ticks: about 8 solves per tick on the paper's 5.2 run) and
//! stops when the Rayleigh quotient changes by less than 2e-13 relative (or after 500 solves,
//! when the two smallest eigenvalues of A nearly coincide and any vector of their plane is as
//! good).

// Index loops mirror the textbook formulas (L[i][k]·L[j][k]); iterators would hide the triangle.
#![allow(clippy::needless_range_loop)]

pub(super) type M6 = [[f64; 6]; 6];

/// L⁻¹ of the Cholesky factor A = L·Lᵀ into the lower triangle of `li` (the upper one is left
/// as it was: nothing here reads it); false (and `li` unusable) when A is not positive definite
/// to rounding.
///
/// Computed as A = U·D·Uᵀ (U unit lower triangular), so that only one division per column lies
/// on the sequential path; L⁻¹ = D^(−1/2)·U⁻¹ then takes the six square roots at once. Each
/// column is its own instance of a const-generic function, so that every loop has constant
/// bounds and unrolls into straight-line code (as runtime loops the triangles cost ~900
/// instructions; unrolled, a third of that).
pub(super) fn inverse_factor(a: &M6, li: &mut M6) -> bool {
    // u[i][j] (i > j) of U, and ud[i][j] = u[i][j]·d[j]; 1/dⱼ.
    let mut u = [[0.0; 6]; 6];
    let mut ud = [[0.0; 6]; 6];
    let mut inv_d = [0.0; 6];
    let factored = factor_column::<0>(a, &mut u, &mut ud, &mut inv_d)
        && factor_column::<1>(a, &mut u, &mut ud, &mut inv_d)
        && factor_column::<2>(a, &mut u, &mut ud, &mut inv_d)
        && factor_column::<3>(a, &mut u, &mut ud, &mut inv_d)
        && factor_column::<4>(a, &mut u, &mut ud, &mut inv_d)
        && factor_column::<5>(a, &mut u, &mut ud, &mut inv_d);
    if !factored {
        return false;
    }
    // U⁻¹ (unit lower triangular), column by column, then row i scaled by 1/√dᵢ — computed as
    // √(1/dᵢ): six square roots side by side, no second division (as accurate: the root halves
    // the reciprocal's relative error).
    inverse_column::<0>(&u, li);
    inverse_column::<1>(&u, li);
    inverse_column::<2>(&u, li);
    inverse_column::<3>(&u, li);
    inverse_column::<4>(&u, li);
    inverse_column::<5>(&u, li);
    let scales = inv_d.map(f64::sqrt);
    for i in 0..6 {
        for c in 0..6 {
            if c <= i {
                li[i][c] *= scales[i];
            }
        }
    }
    true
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

/// A⁻¹·y = L⁻ᵀ·(L⁻¹·y) from `li` = L⁻¹.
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

/// B·x.
#[inline(always)]
pub(super) fn mul(b: &M6, x: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|i| {
        let row = &b[i];
        row[0] * x[0]
            + row[1] * x[1]
            + row[2] * x[2]
            + row[3] * x[3]
            + row[4] * x[4]
            + row[5] * x[5]
    })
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
