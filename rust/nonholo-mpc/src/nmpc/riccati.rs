//! A primal–dual interior-point solver for the NMPC's QP that factors every Newton system by a
//! Riccati recursion over the stages (`docs/nmpc.md`, "The structured QP solver"): the work
//! per iteration is linear in the horizon and involves only `nx × nx` and `nu × nu` matrices.
//!
//! The QP, per stage `k = 0 … N−1` (variables `u_k`, `x_{k+1}`, the slacks `s_{kj}`):
//!
//! ```text
//! min Σ ½ u_kᵀ diag(ru) u_k + gu_kᵀ u_k + ½ x_{k+1}ᵀ diag(qx_k) x_{k+1} + gx_kᵀ x_{k+1} + ρ Σ_j s_kj
//! s.t. x_{k+1} = A_k x_k + B_k u_k + c_k   (x_0 given)
//!      lb ≤ u_k ≤ ub,   n_kjᵀ p_{k+1} + s_kj ≥ h_kj,   s_kj ≥ 0
//! ```
//!
//! Mehrotra predictor–corrector on the inequalities `a_iᵀ z − b_i = t_i ≥ 0`, duals `λ_i ≥ 0`.
//! The Newton system reduces to an LQ problem with the barrier weights `w_i = λ_i / t_i` on the
//! stage Hessians (the slacks eliminated per row), solved by the backward Riccati recursion
//! and a forward rollout; the corrector reuses the factorisation.

// The stage loops index several parallel per-stage arrays (iterate, residuals, factors) at once.
#![allow(clippy::needless_range_loop)]

use super::settings::MAX_OBSTACLES_PER_STAGE;
use crate::linalg::{SMatrix, SVector};
use crate::qp::QpStatus;

/// The complementarity the starting point is centred at.
const START_MU: f64 = 0.1;

/// The smallest slack `t` of the starting point.
const START_GAP: f64 = 1e-2;

/// One obstacle row of a stage: `nᵀ p + s ≥ h`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ObstacleRow {
    pub n: [f64; 2],
    pub h: f64,
}

/// One stage's data of the QP.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Stage<const NX: usize, const NU: usize> {
    pub a: SMatrix<f64, NX, NX>,
    pub b: SMatrix<f64, NX, NU>,
    pub c: SVector<f64, NX>,
    pub gu: SVector<f64, NU>,
    pub gx: SVector<f64, NX>,
    pub rows: [ObstacleRow; MAX_OBSTACLES_PER_STAGE],
    /// Rows in use (`rows[..count]`).
    pub count: usize,
}

impl<const NX: usize, const NU: usize> Default for Stage<NX, NU> {
    fn default() -> Self {
        Self {
            a: SMatrix::identity(),
            b: SMatrix::zeros(),
            c: SVector::zeros(),
            gu: SVector::zeros(),
            gx: SVector::zeros(),
            rows: [ObstacleRow::default(); MAX_OBSTACLES_PER_STAGE],
            count: 0,
        }
    }
}

/// What does not change between QPs: weights, box, slack weight, position indices.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fixed<const NX: usize, const NU: usize> {
    pub ru: SVector<f64, NU>,
    pub qx: SVector<f64, NX>,
    pub px: SVector<f64, NX>,
    pub lb: SVector<f64, NU>,
    pub ub: SVector<f64, NU>,
    pub rho: f64,
    pub position: [usize; 2],
}

/// The interior-point iterate of one stage (primal, slacks `t`, duals `λ`, costate `ν`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point<const NX: usize, const NU: usize> {
    u: SVector<f64, NU>,
    x: SVector<f64, NX>,
    s: [f64; MAX_OBSTACLES_PER_STAGE],
    /// Box rows: `u − lb = t_lb`, `ub − u = t_ub`.
    t_lb: SVector<f64, NU>,
    l_lb: SVector<f64, NU>,
    t_ub: SVector<f64, NU>,
    l_ub: SVector<f64, NU>,
    /// Obstacle rows `nᵀp + s − h = t1`, slack rows `s = t2`.
    t1: [f64; MAX_OBSTACLES_PER_STAGE],
    l1: [f64; MAX_OBSTACLES_PER_STAGE],
    t2: [f64; MAX_OBSTACLES_PER_STAGE],
    l2: [f64; MAX_OBSTACLES_PER_STAGE],
    /// Multiplier of the dynamics row `x_{k+1} − A_k x_k − B_k u_k − c_k = 0`.
    nu: SVector<f64, NX>,
}

impl<const NX: usize, const NU: usize> Default for Point<NX, NU> {
    fn default() -> Self {
        let z = [0.0; MAX_OBSTACLES_PER_STAGE];
        Self {
            u: SVector::zeros(),
            x: SVector::zeros(),
            s: z,
            t_lb: SVector::zeros(),
            l_lb: SVector::zeros(),
            t_ub: SVector::zeros(),
            l_ub: SVector::zeros(),
            t1: z,
            l1: z,
            t2: z,
            l2: z,
            nu: SVector::zeros(),
        }
    }
}

/// Residuals of one stage, and the barrier terms of the reduced Newton system.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Residual<const NX: usize, const NU: usize> {
    du: SVector<f64, NU>,
    dx: SVector<f64, NX>,
    ds: [f64; MAX_OBSTACLES_PER_STAGE],
    /// Dynamics residual `x_{k+1} − A x_k − B u_k − c`.
    e: SVector<f64, NX>,
    p_lb: SVector<f64, NU>,
    p_ub: SVector<f64, NU>,
    p1: [f64; MAX_OBSTACLES_PER_STAGE],
    p2: [f64; MAX_OBSTACLES_PER_STAGE],
}

impl<const NX: usize, const NU: usize> Default for Residual<NX, NU> {
    fn default() -> Self {
        let z = [0.0; MAX_OBSTACLES_PER_STAGE];
        Self {
            du: SVector::zeros(),
            dx: SVector::zeros(),
            ds: z,
            e: SVector::zeros(),
            p_lb: SVector::zeros(),
            p_ub: SVector::zeros(),
            p1: z,
            p2: z,
        }
    }
}

/// The Riccati factor of one stage.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Factor<const NX: usize, const NU: usize> {
    /// `P_{k+1}` (the cost-to-go Hessian of `x_{k+1}`).
    p_next: SMatrix<f64, NX, NX>,
    /// `H_uu⁻¹` and `H_ux`.
    huu_inv: SMatrix<f64, NU, NU>,
    hux: SMatrix<f64, NU, NX>,
    k: SMatrix<f64, NU, NX>,
    /// Reduced stage terms: `R̂` (diagonal), `Q̂` (of `x_{k+1}`), and the slack elimination
    /// weights per row.
    r_hat: SVector<f64, NU>,
    q_hat: SMatrix<f64, NX, NX>,
}

impl<const NX: usize, const NU: usize> Default for Factor<NX, NU> {
    fn default() -> Self {
        Self {
            p_next: SMatrix::zeros(),
            huu_inv: SMatrix::zeros(),
            hux: SMatrix::zeros(),
            k: SMatrix::zeros(),
            r_hat: SVector::zeros(),
            q_hat: SMatrix::zeros(),
        }
    }
}

/// A Newton direction of one stage.
type Direction<const NX: usize, const NU: usize> = Point<NX, NU>;

/// The solver's buffers (allocated once for a horizon).
pub(crate) struct RiccatiIpm<const NX: usize, const NU: usize> {
    z: Vec<Point<NX, NU>>,
    res: Vec<Residual<NX, NU>>,
    fac: Vec<Factor<NX, NU>>,
    dir: Vec<Direction<NX, NU>>,
    aff: Vec<Direction<NX, NU>>,
    /// Linear terms of the LQ problem per stage (`r̂`, `q̂`) and the reduced slack gradients.
    lin_u: Vec<SVector<f64, NU>>,
    lin_x: Vec<SVector<f64, NX>>,
    gs: Vec<[f64; MAX_OBSTACLES_PER_STAGE]>,
    p_lin: Vec<SVector<f64, NX>>,
    kff: Vec<SVector<f64, NU>>,
}

/// The outcome of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct IpmResult {
    pub status: QpStatus,
    pub iterations: u32,
}

impl<const NX: usize, const NU: usize> RiccatiIpm<NX, NU> {
    pub fn new(horizon: usize) -> Self {
        Self {
            z: vec![Point::default(); horizon],
            res: vec![Residual::default(); horizon],
            fac: vec![Factor::default(); horizon],
            dir: vec![Point::default(); horizon],
            aff: vec![Point::default(); horizon],
            lin_u: vec![SVector::zeros(); horizon],
            lin_x: vec![SVector::zeros(); horizon],
            gs: vec![[0.0; MAX_OBSTACLES_PER_STAGE]; horizon],
            p_lin: vec![SVector::zeros(); horizon],
            kff: vec![SVector::zeros(); horizon],
        }
    }

    /// The solution's inputs, states and slacks of stage `k`.
    pub fn stage(&self, k: usize) -> (&SVector<f64, NU>, &SVector<f64, NX>, &[f64]) {
        let p = &self.z[k];
        (&p.u, &p.x, &p.s)
    }

    /// Solves the QP of `stages` from `x0`, starting at the primal guess `(us, xs[1..])`.
    pub fn solve(
        &mut self,
        fixed: &Fixed<NX, NU>,
        stages: &[Stage<NX, NU>],
        x0: &SVector<f64, NX>,
        guess: (&[SVector<f64, NU>], &[SVector<f64, NX>]),
        max_iter: u32,
        tol: f64,
    ) -> IpmResult {
        let n = stages.len();
        self.start(fixed, stages, guess);
        let m_total: usize = stages.iter().map(|s| 2 * NU + 2 * s.count).sum();
        let scale = 1.0 + stages.iter().fold(0.0f64, |m, s| m.max(s.gu.amax()).max(s.gx.amax()));
        let mut best = f64::INFINITY;
        for it in 0..max_iter {
            let (gap, cost) = self.residuals(fixed, stages, x0);
            let mu = gap / m_total as f64;
            let res = self.res_norm(stages);
            if !(res.is_finite() && mu.is_finite()) {
                return IpmResult { status: self.stalled(best), iterations: it };
            }
            let gap_rel = gap / cost.abs().max(1.0);
            best = best.min((res / scale).max(gap_rel));
            // clarabel's rule: residuals relative to the data, the duality gap `Σ t∘λ`
            // relative to the objective.
            if res <= tol * scale && gap_rel <= tol {
                return IpmResult { status: QpStatus::Solved, iterations: it };
            }
            // Predictor (σ = 0).
            if !self.factor(fixed, stages) {
                return IpmResult { status: self.stalled(best), iterations: it };
            }
            self.direction(fixed, stages, 0.0, false);
            std::mem::swap(&mut self.dir, &mut self.aff);
            let alpha_aff = self.max_step(stages, &self.aff);
            let mu_aff = self.complementarity_after(stages, &self.aff, alpha_aff) / m_total as f64;
            let sigma = (mu_aff / mu).powi(3).clamp(0.0, 1.0);
            // Corrector: r_c = t∘λ + Δt_aff∘Δλ_aff − σμ.
            self.direction(fixed, stages, sigma * mu, true);
            let alpha = (0.995 * self.max_step(stages, &self.dir)).min(1.0);
            for k in 0..n {
                let (z, d) = (&mut self.z[k], &self.dir[k]);
                z.u += d.u * alpha;
                z.x += d.x * alpha;
                z.nu += d.nu * alpha;
                z.t_lb += d.t_lb * alpha;
                z.l_lb += d.l_lb * alpha;
                z.t_ub += d.t_ub * alpha;
                z.l_ub += d.l_ub * alpha;
                for j in 0..stages[k].count {
                    z.s[j] += alpha * d.s[j];
                    z.t1[j] += alpha * d.t1[j];
                    z.l1[j] += alpha * d.l1[j];
                    z.t2[j] += alpha * d.t2[j];
                    z.l2[j] += alpha * d.l2[j];
                }
            }
        }
        IpmResult { status: QpStatus::MaxIterations, iterations: max_iter }
    }

    /// The starting point: the primal guess; every row's slack `t` at least [`START_GAP`]
    /// and its dual `λ = μ₀ / t` (all pairs on the central path at [`START_MU`]); a soft
    /// row's slack `s` and the duals of its two rows with `λ1 + λ2 = ρ` (dual feasible in `s`).
    fn start(
        &mut self,
        fixed: &Fixed<NX, NU>,
        stages: &[Stage<NX, NU>],
        guess: (&[SVector<f64, NU>], &[SVector<f64, NX>]),
    ) {
        let [px, py] = fixed.position;
        let mu0 = START_MU;
        for (k, st) in stages.iter().enumerate() {
            let z = &mut self.z[k];
            z.u = guess.0[k];
            z.x = guess.1[k + 1];
            z.nu = SVector::zeros();
            for i in 0..NU {
                z.t_lb[i] = (z.u[i] - fixed.lb[i]).max(START_GAP);
                z.t_ub[i] = (fixed.ub[i] - z.u[i]).max(START_GAP);
                z.l_lb[i] = mu0 / z.t_lb[i];
                z.l_ub[i] = mu0 / z.t_ub[i];
            }
            for (j, row) in st.rows[..st.count].iter().enumerate() {
                let gap = row.n[0] * z.x[px] + row.n[1] * z.x[py] - row.h;
                z.l1[j] = (mu0 / gap.max(START_GAP)).min(0.5 * fixed.rho);
                z.l2[j] = fixed.rho - z.l1[j];
                z.t2[j] = mu0 / z.l2[j];
                z.s[j] = (-gap).max(0.0) + z.t2[j];
                z.t1[j] = (gap + z.s[j]).max(START_GAP);
            }
        }
    }

    /// The outcome when the iteration cannot go on (a non-finite residual or an indefinite
    /// stage, both only after the barrier weights outgrew the precision): `AlmostSolved` when
    /// the iterate had already reached `1e-6` relative, else `Failed`.
    fn stalled(&self, best: f64) -> QpStatus {
        if best <= 1e-6 {
            QpStatus::AlmostSolved
        } else {
            QpStatus::Failed
        }
    }

    /// Fills the residuals; returns `Σ t∘λ` and the objective.
    fn residuals(
        &mut self,
        fixed: &Fixed<NX, NU>,
        stages: &[Stage<NX, NU>],
        x0: &SVector<f64, NX>,
    ) -> (f64, f64) {
        let n = stages.len();
        let [px, py] = fixed.position;
        let (mut gap, mut cost) = (0.0, 0.0);
        for k in 0..n {
            let (st, z) = (&stages[k], &self.z[k]);
            let r = &mut self.res[k];
            let x_prev = if k == 0 { *x0 } else { self.z[k - 1].x };
            r.e = z.x - st.a * x_prev - st.b * z.u - st.c;
            let q = if k + 1 == n { &fixed.px } else { &fixed.qx };
            r.du = fixed.ru.component_mul(&z.u) + st.gu - z.l_lb + z.l_ub - st.b.transpose() * z.nu;
            cost += 0.5 * z.u.dot(&fixed.ru.component_mul(&z.u)) + st.gu.dot(&z.u);
            cost += 0.5 * z.x.dot(&q.component_mul(&z.x)) + st.gx.dot(&z.x);
            cost += fixed.rho * z.s[..st.count].iter().sum::<f64>();
            r.dx = q.component_mul(&z.x) + st.gx + z.nu;
            if k + 1 < n {
                r.dx -= stages[k + 1].a.transpose() * self.z[k + 1].nu;
            }
            r.p_lb = z.u - fixed.lb - z.t_lb;
            r.p_ub = fixed.ub - z.u - z.t_ub;
            gap += z.t_lb.dot(&z.l_lb) + z.t_ub.dot(&z.l_ub);
            for (j, row) in st.rows[..st.count].iter().enumerate() {
                r.dx[px] -= row.n[0] * z.l1[j];
                r.dx[py] -= row.n[1] * z.l1[j];
                r.ds[j] = fixed.rho - z.l1[j] - z.l2[j];
                r.p1[j] = row.n[0] * z.x[px] + row.n[1] * z.x[py] + z.s[j] - row.h - z.t1[j];
                r.p2[j] = z.s[j] - z.t2[j];
                gap += z.t1[j] * z.l1[j] + z.t2[j] * z.l2[j];
            }
        }
        (gap, cost)
    }

    fn res_norm(&self, stages: &[Stage<NX, NU>]) -> f64 {
        let mut m = 0.0f64;
        for (r, st) in self.res.iter().zip(stages) {
            m = m.max(r.du.amax()).max(r.dx.amax()).max(r.e.amax()).max(r.p_lb.amax()).max(r.p_ub.amax());
            for j in 0..st.count {
                m = m.max(r.ds[j].abs()).max(r.p1[j].abs()).max(r.p2[j].abs());
            }
        }
        m
    }

    /// The backward Riccati factorisation of the barrier-weighted Hessians; false when a
    /// stage's `H_uu` is not positive definite (never expected: `R > 0`).
    fn factor(&mut self, fixed: &Fixed<NX, NU>, stages: &[Stage<NX, NU>]) -> bool {
        let n = stages.len();
        let [px, py] = fixed.position;
        for k in 0..n {
            let (st, z, f) = (&stages[k], &self.z[k], &mut self.fac[k]);
            f.r_hat = fixed.ru + z.l_lb.component_div(&z.t_lb) + z.l_ub.component_div(&z.t_ub);
            let q = if k + 1 == n { &fixed.px } else { &fixed.qx };
            f.q_hat = SMatrix::from_diagonal(q);
            for j in 0..st.count {
                let (w1, w2) = (z.l1[j] / z.t1[j], z.l2[j] / z.t2[j]);
                let omega = w1 * w2 / (w1 + w2);
                let nv = st.rows[j].n;
                f.q_hat[(px, px)] += omega * nv[0] * nv[0];
                f.q_hat[(px, py)] += omega * nv[0] * nv[1];
                f.q_hat[(py, px)] += omega * nv[1] * nv[0];
                f.q_hat[(py, py)] += omega * nv[1] * nv[1];
            }
        }
        let mut p = self.fac[n - 1].q_hat;
        for k in (0..n).rev() {
            let st = &stages[k];
            let f = &mut self.fac[k];
            f.p_next = p;
            let pb = p * st.b;
            let huu = SMatrix::<f64, NU, NU>::from_diagonal(&f.r_hat) + st.b.transpose() * pb;
            let Some(chol) = huu.cholesky() else { return false };
            f.huu_inv = chol.inverse();
            f.hux = pb.transpose() * st.a;
            f.k = -(f.huu_inv * f.hux);
            if k > 0 {
                let next = st.a.transpose() * p * st.a + f.hux.transpose() * f.k + self.fac[k - 1].q_hat;
                p = (next + next.transpose()) * 0.5;
            }
        }
        true
    }

    /// One Newton direction into `self.dir` for the complementarity target `target` (`σμ`),
    /// with Mehrotra's second-order term from `self.aff` when `corrector`.
    fn direction(&mut self, fixed: &Fixed<NX, NU>, stages: &[Stage<NX, NU>], target: f64, corrector: bool) {
        let n = stages.len();
        let [px, py] = fixed.position;
        // r_c per row and the reduced linear terms.
        for k in 0..n {
            let (st, z, r) = (&stages[k], &self.z[k], &self.res[k]);
            let a = &self.aff[k];
            let rc =
                |t: f64, l: f64, dt: f64, dl: f64| t * l + if corrector { dt * dl } else { 0.0 } - target;
            let mut lu = r.du;
            for i in 0..NU {
                let g_lb =
                    (rc(z.t_lb[i], z.l_lb[i], a.t_lb[i], a.l_lb[i]) + z.l_lb[i] * r.p_lb[i]) / z.t_lb[i];
                let g_ub =
                    (rc(z.t_ub[i], z.l_ub[i], a.t_ub[i], a.l_ub[i]) + z.l_ub[i] * r.p_ub[i]) / z.t_ub[i];
                lu[i] += g_lb - g_ub;
            }
            let mut lx = r.dx;
            let mut gs = [0.0; MAX_OBSTACLES_PER_STAGE];
            for j in 0..st.count {
                let g1 = (rc(z.t1[j], z.l1[j], a.t1[j], a.l1[j]) + z.l1[j] * r.p1[j]) / z.t1[j];
                let g2 = (rc(z.t2[j], z.l2[j], a.t2[j], a.l2[j]) + z.l2[j] * r.p2[j]) / z.t2[j];
                let (w1, w2) = (z.l1[j] / z.t1[j], z.l2[j] / z.t2[j]);
                gs[j] = r.ds[j] + g1 + g2;
                let coef = g1 - w1 * gs[j] / (w1 + w2);
                lx[px] += st.rows[j].n[0] * coef;
                lx[py] += st.rows[j].n[1] * coef;
            }
            self.lin_u[k] = lu;
            self.lin_x[k] = lx;
            self.gs[k] = gs;
        }
        // Backward: the linear part of the cost-to-go.
        let mut p = self.lin_x[n - 1];
        for k in (0..n).rev() {
            let (st, f) = (&stages[k], &self.fac[k]);
            self.p_lin[k] = p;
            let pf = f.p_next * (-self.res[k].e) + p;
            let hu = self.lin_u[k] + st.b.transpose() * pf;
            self.kff[k] = -(f.huu_inv * hu);
            if k > 0 {
                p = self.lin_x[k - 1] + st.a.transpose() * pf + f.hux.transpose() * self.kff[k];
            }
        }
        // Forward rollout and the recovered slacks and duals.
        let mut dx_prev = SVector::<f64, NX>::zeros();
        for k in 0..n {
            let (st, f, z, r, a) = (&stages[k], &self.fac[k], &self.z[k], &self.res[k], &self.aff[k]);
            let du = f.k * dx_prev + self.kff[k];
            let dx = st.a * dx_prev + st.b * du - r.e;
            let d = &mut self.dir[k];
            d.u = du;
            d.x = dx;
            d.nu = -(f.p_next * dx + self.p_lin[k]);
            let rc =
                |t: f64, l: f64, dt: f64, dl: f64| t * l + if corrector { dt * dl } else { 0.0 } - target;
            for i in 0..NU {
                d.t_lb[i] = du[i] + r.p_lb[i];
                d.l_lb[i] =
                    -(rc(z.t_lb[i], z.l_lb[i], a.t_lb[i], a.l_lb[i]) + z.l_lb[i] * d.t_lb[i]) / z.t_lb[i];
                d.t_ub[i] = -du[i] + r.p_ub[i];
                d.l_ub[i] =
                    -(rc(z.t_ub[i], z.l_ub[i], a.t_ub[i], a.l_ub[i]) + z.l_ub[i] * d.t_ub[i]) / z.t_ub[i];
            }
            for j in 0..st.count {
                let nv = st.rows[j].n;
                let (w1, w2) = (z.l1[j] / z.t1[j], z.l2[j] / z.t2[j]);
                let gdx = nv[0] * dx[px] + nv[1] * dx[py];
                d.s[j] = -(self.gs[k][j] + w1 * gdx) / (w1 + w2);
                d.t1[j] = gdx + d.s[j] + r.p1[j];
                d.t2[j] = d.s[j] + r.p2[j];
                d.l1[j] = -(rc(z.t1[j], z.l1[j], a.t1[j], a.l1[j]) + z.l1[j] * d.t1[j]) / z.t1[j];
                d.l2[j] = -(rc(z.t2[j], z.l2[j], a.t2[j], a.l2[j]) + z.l2[j] * d.t2[j]) / z.t2[j];
            }
            dx_prev = dx;
        }
    }

    /// The largest step in `[0, 1]` keeping every `t` and `λ` non-negative along `d`.
    fn max_step(&self, stages: &[Stage<NX, NU>], d: &[Direction<NX, NU>]) -> f64 {
        let mut alpha = 1.0f64;
        let mut limit = |v: f64, dv: f64| {
            if dv < 0.0 {
                alpha = alpha.min(-v / dv);
            }
        };
        for (k, st) in stages.iter().enumerate() {
            let (z, d) = (&self.z[k], &d[k]);
            for i in 0..NU {
                limit(z.t_lb[i], d.t_lb[i]);
                limit(z.l_lb[i], d.l_lb[i]);
                limit(z.t_ub[i], d.t_ub[i]);
                limit(z.l_ub[i], d.l_ub[i]);
            }
            for j in 0..st.count {
                limit(z.t1[j], d.t1[j]);
                limit(z.l1[j], d.l1[j]);
                limit(z.t2[j], d.t2[j]);
                limit(z.l2[j], d.l2[j]);
            }
        }
        alpha.max(0.0)
    }

    /// `Σ (t + α Δt)(λ + α Δλ)`.
    fn complementarity_after(&self, stages: &[Stage<NX, NU>], d: &[Direction<NX, NU>], alpha: f64) -> f64 {
        let mut g = 0.0;
        for (k, st) in stages.iter().enumerate() {
            let (z, d) = (&self.z[k], &d[k]);
            let prod = |t: f64, dt: f64, l: f64, dl: f64| (t + alpha * dt) * (l + alpha * dl);
            for i in 0..NU {
                g += prod(z.t_lb[i], d.t_lb[i], z.l_lb[i], d.l_lb[i])
                    + prod(z.t_ub[i], d.t_ub[i], z.l_ub[i], d.l_ub[i]);
            }
            for j in 0..st.count {
                g += prod(z.t1[j], d.t1[j], z.l1[j], d.l1[j]) + prod(z.t2[j], d.t2[j], z.l2[j], d.l2[j]);
            }
        }
        g
    }
}
