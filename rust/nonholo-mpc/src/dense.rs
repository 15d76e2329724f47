//! Small in-place dense kernels on column-major `n × n` buffers (the online MPC's matrices have
//! at most a few hundred rows). They never allocate, so the per-step path can call them; nalgebra's
//! factorisations take their matrix by value.
#![allow(clippy::needless_range_loop)]

/// Overwrites the lower triangle of the symmetric column-major `n × n` matrix `a` with its
/// Cholesky factor `L` (`A = L Lᵀ`); the strict upper triangle is left as it was.
///
/// Returns `false` (and leaves `a` partly overwritten) when `A` is not numerically positive
/// definite: a pivot `≤ rel_pivot · max diag(A)`.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize, rel_pivot: f64) -> bool {
    debug_assert!(a.len() >= n * n);
    let scale = (0..n).map(|i| a[i + i * n].abs()).fold(0.0, f64::max);
    let floor = rel_pivot * scale;
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            d -= a[j + k * n] * a[j + k * n];
        }
        // NaN fails too.
        if d.is_nan() || d <= floor {
            return false;
        }
        let d = d.sqrt();
        a[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= a[i + k * n] * a[j + k * n];
            }
            a[i + j * n] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place (`b ← x`) with the factor from [`cholesky_in_place`].
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i + k * n] * b[k];
        }
        b[i] = s / l[i + i * n];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k + i * n] * b[k];
        }
        b[i] = s / l[i + i * n];
    }
}

/// Writes `A⁻¹ = L⁻ᵀ L⁻¹` (full, symmetric) into `out` from the factor `l`.
pub(crate) fn spd_inverse(l: &[f64], n: usize, out: &mut [f64]) {
    // Column j of A⁻¹ solves A x = e_j; only rows ≥ j are needed (symmetry fills the rest).
    for j in 0..n {
        let col = &mut out[j * n..(j + 1) * n];
        col.fill(0.0);
        col[j] = 1.0;
        // Forward: L y = e_j (y_i = 0 for i < j).
        for i in j..n {
            let mut s = col[i];
            for k in j..i {
                s -= l[i + k * n] * col[k];
            }
            col[i] = s / l[i + i * n];
        }
        // Backward: Lᵀ x = y, rows n−1 … j.
        for i in (j..n).rev() {
            let mut s = col[i];
            for k in i + 1..n {
                s -= l[k + i * n] * col[k];
            }
            col[i] = s / l[i + i * n];
        }
    }
    for j in 0..n {
        for i in 0..j {
            out[i + j * n] = out[j + i * n];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::DMatrix;

    fn spd(n: usize) -> DMatrix<f64> {
        let m = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
        &m * m.transpose() + DMatrix::identity(n, n) * 0.5
    }

    #[test]
    fn factor_solve_and_inverse_agree_with_nalgebra() {
        for n in [1, 2, 5, 17] {
            let a = spd(n);
            let mut l = a.clone();
            assert!(cholesky_in_place(l.as_mut_slice(), n, 1e-14));
            let want = a.clone().cholesky().unwrap().l();
            for i in 0..n {
                for j in 0..=i {
                    assert!((l[(i, j)] - want[(i, j)]).abs() < 1e-12);
                }
            }
            let b = DMatrix::from_fn(n, 1, |i, _| (i as f64).cos());
            let mut x = b.clone();
            cholesky_solve(l.as_slice(), n, x.as_mut_slice());
            assert!((&a * &x - &b).norm() < 1e-11);
            let mut inv = DMatrix::zeros(n, n);
            spd_inverse(l.as_slice(), n, inv.as_mut_slice());
            assert!((&a * &inv - DMatrix::identity(n, n)).norm() < 1e-10);
        }
    }

    #[test]
    fn refuses_indefinite_and_singular_matrices() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(a.as_mut_slice(), 2, 1e-14));
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!cholesky_in_place(a.as_mut_slice(), 2, 1e-12));
        let mut a = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(!cholesky_in_place(a.as_mut_slice(), 1, 1e-14));
    }
}
