//! A small dense two-phase simplex for the tiny linear programmes of the mpQP builder
//! (Chebyshev balls, redundancy tests, facet centres, bounding boxes: 3–4 variables and a few
//! dozen rows; spec `mpc-apf.md` §10.2).
//!
//! Why not an interior-point solver: these LPs decide *combinatorial* questions (is the
//! Chebyshev radius below `r_min = 1e-7`? is a row redundant to `tol_red = 1e-9`?). A simplex
//! method ends on a vertex computed by a direct solve, so its answers are accurate to rounding,
//! not to an IPM's stopping tolerance. Bland's rule makes it finite under degeneracy.
//!
//! Problem form: maximise `cᵀz` subject to `A z ≤ b` and `z ≥ l` (the lower bounds shift the
//! variables to the standard form `y = z − l ≥ 0`; callers pass loose bounds for free variables).

/// Outcome of [`maximize`].
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    /// An optimal vertex and the optimal value.
    Optimal {
        /// The maximiser `z`.
        z: Vec<f64>,
        /// `cᵀz`.
        value: f64,
    },
    /// The constraints have no common point.
    Infeasible,
    /// The objective grows without bound.
    Unbounded,
    /// The iteration cap was hit (never observed; reported rather than looping).
    IterationLimit,
}

/// Pivot and reduced-cost tolerance.
const EPS: f64 = 1e-12;

/// Maximises `cᵀz` subject to `rows[i]·z ≤ b[i]` and `z ≥ lower`.
///
/// `rows[i]` must have `c.len()` entries. Two-phase dense tableau simplex with Bland's rule.
pub fn maximize(c: &[f64], rows: &[&[f64]], b: &[f64], lower: &[f64]) -> LpOutcome {
    let n = c.len();
    let m = rows.len();
    debug_assert!(b.len() == m && lower.len() == n && rows.iter().all(|r| r.len() == n));
    // y = z − l: rows·y ≤ b − rows·l =: rhs. Rows with rhs < 0 are negated (−rows·y − s = −rhs)
    // and get an artificial variable.
    let rhs: Vec<f64> = (0..m).map(|i| b[i] - dot(rows[i], lower)).collect();
    let negative: Vec<usize> = (0..m).filter(|&i| rhs[i] < 0.0).collect();
    let n_art = negative.len();
    let cols = n + m + n_art; // structural, slacks, artificials; then the RHS column
    let width = cols + 1;
    let mut t = vec![0.0; (m + 1) * width]; // row m is the objective row
    let mut basis = vec![0usize; m];
    let mut art = 0;
    for i in 0..m {
        let row = &mut t[i * width..(i + 1) * width];
        let sign = if rhs[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            row[j] = sign * rows[i][j];
        }
        row[n + i] = sign;
        row[cols] = sign * rhs[i];
        if rhs[i] < 0.0 {
            row[n + m + art] = 1.0;
            basis[i] = n + m + art;
            art += 1;
        } else {
            basis[i] = n + i;
        }
    }
    let max_iter = 50 * (m + n + 10);
    if n_art > 0 {
        // Phase I: maximise −Σ artificials. Objective row holds −c_j (entering: negative).
        for a in 0..n_art {
            t[m * width + n + m + a] = 1.0;
        }
        for (i, &bi) in basis.iter().enumerate() {
            if bi >= n + m {
                for j in 0..width {
                    t[m * width + j] -= t[i * width + j];
                }
            }
        }
        match iterate(&mut t, &mut basis, m, width, cols, max_iter) {
            Ok(true) => {}
            Ok(false) => return LpOutcome::Infeasible, // phase I is bounded; cannot happen
            Err(()) => return LpOutcome::IterationLimit,
        }
        // Optimal phase-I value is −Σ art = t[m][cols].
        let scale = 1.0 + rhs.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if t[m * width + cols] < -1e-10 * scale {
            return LpOutcome::Infeasible;
        }
        // Drive the artificials that are still basic (at zero) out of the basis.
        for i in 0..m {
            if basis[i] >= n + m {
                if let Some(j) = (0..n + m).find(|&j| t[i * width + j].abs() > 1e-9) {
                    pivot(&mut t, &mut basis, m, width, i, j);
                }
            }
        }
        // Artificial columns never re-enter: zero them.
        for r in 0..m {
            if basis[r] < n + m {
                for a in 0..n_art {
                    t[r * width + n + m + a] = 0.0;
                }
            }
        }
    }
    // Phase II objective row.
    for j in 0..width {
        t[m * width + j] = 0.0;
    }
    for j in 0..n {
        t[m * width + j] = -c[j];
    }
    for i in 0..m {
        let bi = basis[i];
        let coef = t[m * width + bi];
        if coef != 0.0 {
            for j in 0..width {
                t[m * width + j] -= coef * t[i * width + j];
            }
        }
    }
    match iterate(&mut t, &mut basis, m, width, n + m, max_iter) {
        Ok(true) => {}
        Ok(false) => return LpOutcome::Unbounded,
        Err(()) => return LpOutcome::IterationLimit,
    }
    let mut z = lower.to_vec();
    for i in 0..m {
        if basis[i] < n {
            z[basis[i]] += t[i * width + cols];
        }
    }
    let value = dot(c, &z);
    LpOutcome::Optimal { z, value }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Simplex iterations with Bland's rule over columns `0..enter_cols`. `Ok(true)`: optimal;
/// `Ok(false)`: unbounded; `Err`: iteration cap.
fn iterate(
    t: &mut [f64],
    basis: &mut [usize],
    m: usize,
    width: usize,
    enter_cols: usize,
    max_iter: usize,
) -> Result<bool, ()> {
    let rhs = width - 1;
    for _ in 0..max_iter {
        // Bland: the lowest-index column with a negative objective-row entry enters.
        let Some(e) = (0..enter_cols).find(|&j| t[m * width + j] < -EPS) else {
            return Ok(true);
        };
        // Ratio test; ties broken by the lowest basic index (Bland).
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..m {
            let a = t[i * width + e];
            if a > EPS {
                let ratio = t[i * width + rhs].max(0.0) / a;
                leave = match leave {
                    None => Some((i, ratio)),
                    Some((l, r)) => {
                        if ratio < r - 1e-15 * (1.0 + r)
                            || (ratio <= r + 1e-15 * (1.0 + r) && basis[i] < basis[l])
                        {
                            Some((i, ratio))
                        } else {
                            Some((l, r))
                        }
                    }
                };
            }
        }
        let Some((l, _)) = leave else {
            return Ok(false);
        };
        pivot(t, basis, m, width, l, e);
    }
    Err(())
}

fn pivot(t: &mut [f64], basis: &mut [usize], m: usize, width: usize, l: usize, e: usize) {
    let p = t[l * width + e];
    for j in 0..width {
        t[l * width + j] /= p;
    }
    t[l * width + e] = 1.0;
    for i in 0..=m {
        if i == l {
            continue;
        }
        let f = t[i * width + e];
        if f != 0.0 {
            for j in 0..width {
                t[i * width + j] -= f * t[l * width + j];
            }
            t[i * width + e] = 0.0;
        }
    }
    basis[l] = e;
}

#[cfg(test)]
mod tests {
    use super::*;
    use nonholo::math::SplitMix64;

    /// Brute force: every vertex of {A z ≤ b, z ≥ l} is the solution of n tight constraints.
    fn brute_force(c: &[f64], rows: &[Vec<f64>], b: &[f64], lower: &[f64]) -> Option<f64> {
        let n = c.len();
        let mut all: Vec<(Vec<f64>, f64)> = rows.iter().cloned().zip(b.iter().copied()).collect();
        for j in 0..n {
            let mut r = vec![0.0; n];
            r[j] = -1.0;
            all.push((r, -lower[j]));
        }
        let k = all.len();
        let mut best: Option<f64> = None;
        let mut idx: Vec<usize> = (0..n).collect();
        loop {
            let a = nalgebra::DMatrix::from_fn(n, n, |i, j| all[idx[i]].0[j]);
            let rhs = nalgebra::DVector::from_fn(n, |i, _| all[idx[i]].1);
            if let Some(z) = a.lu().solve(&rhs) {
                let feasible = all.iter().all(|(r, bi)| dot(r, z.as_slice()) <= bi + 1e-9);
                if feasible && z.iter().all(|v| v.is_finite()) {
                    let v = dot(c, z.as_slice());
                    best = Some(best.map_or(v, |b: f64| b.max(v)));
                }
            }
            // next combination
            let mut i = n;
            loop {
                if i == 0 {
                    return best;
                }
                i -= 1;
                if idx[i] < k - n + i {
                    idx[i] += 1;
                    for j in i + 1..n {
                        idx[j] = idx[j - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    #[test]
    fn matches_brute_force_vertex_enumeration_on_random_bounded_lps() {
        let mut rng = SplitMix64::new(7);
        let mut solved = 0;
        let mut infeasible = 0;
        for trial in 0..400 {
            let n = 2 + trial % 3;
            let m = 3 + trial % 9;
            let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut rows: Vec<Vec<f64>> =
                (0..m).map(|_| (0..n).map(|_| rng.range(-1.0, 1.0)).collect()).collect();
            let mut b: Vec<f64> = (0..m).map(|_| rng.range(-0.5, 1.0)).collect();
            // Upper box rows keep the LP bounded.
            for j in 0..n {
                let mut r = vec![0.0; n];
                r[j] = 1.0;
                rows.push(r);
                b.push(2.0);
            }
            let lower = vec![-2.0; n];
            let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
            let out = maximize(&c, &refs, &b, &lower);
            let bf = brute_force(&c, &rows, &b, &lower);
            match (out, bf) {
                (LpOutcome::Optimal { z, value }, Some(v)) => {
                    assert!((value - v).abs() < 1e-9, "trial {trial}: {value} vs {v}");
                    for (r, bi) in rows.iter().zip(&b) {
                        assert!(dot(r, &z) <= bi + 1e-10);
                    }
                    assert!(z.iter().zip(&lower).all(|(a, l)| *a >= l - 1e-12));
                    solved += 1;
                }
                (LpOutcome::Infeasible, None) => infeasible += 1,
                (o, v) => panic!("trial {trial}: simplex {o:?} vs brute force {v:?}"),
            }
        }
        assert!(solved > 100 && infeasible > 10, "solved {solved}, infeasible {infeasible}");
    }

    #[test]
    fn degenerate_vertex_and_unbounded_cases() {
        // Many constraints through the optimal vertex (1, 1): degenerate pivots, Bland terminates.
        let rows: Vec<Vec<f64>> = (0..12)
            .map(|k| {
                let a = 0.1 + 0.12 * k as f64;
                vec![a.cos(), a.sin()]
            })
            .collect();
        let b: Vec<f64> = rows.iter().map(|r| r[0] + r[1]).collect();
        let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        match maximize(&[1.0, 1.0], &refs, &b, &[-5.0, -5.0]) {
            LpOutcome::Optimal { z, value } => {
                assert!((value - 2.0).abs() < 1e-12 && (z[0] - 1.0).abs() < 1e-9, "{z:?}");
            }
            o => panic!("{o:?}"),
        }
        let row = [1.0, -1.0];
        assert_eq!(maximize(&[1.0, 1.0], &[&row], &[0.0], &[0.0, 0.0]), LpOutcome::Unbounded);
        // x ≤ −1 with x ≥ 0.
        assert_eq!(maximize(&[1.0], &[&[1.0]], &[-1.0], &[0.0]), LpOutcome::Infeasible);
    }
}
