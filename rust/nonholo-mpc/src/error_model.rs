//! The unicycle tracking-error model of spec `mpc-apf.md` §8: Kanayama error, nonlinear error
//! dynamics in auxiliary inputs, linearisation about `e = 0, u = 0`, and discretisation.

use crate::linalg::{DMatrix, SMatrix, Vector2, Vector3};
use nonholo::math::{sin_cos_f64, wrap_angle};
use nonholo::models::UnicycleBounds;

/// Tracking error in the robot frame (§8.1, Kanayama 1990):
///
/// $$e = \begin{bmatrix}\cos\theta&\sin\theta&0\\-\sin\theta&\cos\theta&0\\0&0&1\end{bmatrix}
///       (q_r - q),\qquad e_3 \leftarrow \operatorname{wrap}(e_3)$$
///
/// `e₁ > 0`: reference ahead; `e₂ > 0`: reference to the left; `e₃`: heading error.
pub fn tracking_error(q: &Vector3<f64>, q_r: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = sin_cos_f64(q[2]);
    let (dx, dy) = (q_r[0] - q[0], q_r[1] - q[1]);
    Vector3::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(q_r[2] - q[2]))
}

/// Physical inputs from auxiliary ones (§8.3): `v = v_r cos e₃ − u₁`, `ω = ω_r − u₂`.
pub fn physical_inputs(u_aux: &Vector2<f64>, e3: f64, v_r: f64, w_r: f64) -> Vector2<f64> {
    Vector2::new(v_r * e3.cos() - u_aux[0], w_r - u_aux[1])
}

/// Auxiliary inputs from physical ones (§8.3): `u₁ = v_r cos e₃ − v`, `u₂ = ω_r − ω`.
pub fn auxiliary_inputs(u: &Vector2<f64>, e3: f64, v_r: f64, w_r: f64) -> Vector2<f64> {
    Vector2::new(v_r * e3.cos() - u[0], w_r - u[1])
}

/// Nonlinear error dynamics in auxiliary inputs (§8.2–§8.3):
///
/// $$\dot e = \begin{bmatrix}0&\omega_r&0\\-\omega_r&0&0\\0&0&0\end{bmatrix}e
///   + \begin{bmatrix}0\\ \sin e_3\\0\end{bmatrix}v_r
///   + \begin{bmatrix}1&-e_2\\0&e_1\\0&1\end{bmatrix}u$$
pub fn error_dynamics(e: &Vector3<f64>, u_aux: &Vector2<f64>, v_r: f64, w_r: f64) -> Vector3<f64> {
    Vector3::new(
        w_r * e[1] + u_aux[0] - e[1] * u_aux[1],
        -w_r * e[0] + v_r * e[2].sin() + e[0] * u_aux[1],
        u_aux[1],
    )
}

/// Continuous linearisation about `e = 0, u = 0` (§8.4):
/// `A_c = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]]`, `B_c = [[1, 0], [0, 0], [0, 1]]`.
pub fn linearization(v_r: f64, w_r: f64) -> (SMatrix<f64, 3, 3>, SMatrix<f64, 3, 2>) {
    let a = SMatrix::<f64, 3, 3>::new(0.0, w_r, 0.0, -w_r, 0.0, v_r, 0.0, 0.0, 0.0);
    let b = SMatrix::<f64, 3, 2>::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    (a, b)
}

/// How the continuous model is discretised (§8.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Discretization {
    /// `A = I + T A_c`, `B = T B_c` (the spec's default, as in Klančar & Škrjanc 2007).
    #[default]
    #[serde(rename = "euler")]
    Euler,
    /// Exact zero-order hold: `[A B] ` from `exp([[A_c, B_c], [0, 0]] T)` (option of §8.5).
    #[serde(rename = "zoh")]
    ZeroOrderHold,
}

/// The box on the auxiliary inputs that keeps the physical inputs within `limits` at the
/// operating point `(v_r, ω_r)` (spec `mpc-apf.md` §9.1, with `cos e₃ ≈ 1`):
///
/// $$\underline u = (v_r - v_{max},\ \omega_r - \omega_{max}),\qquad
///   \overline u = (v_r - v_{min},\ \omega_r + \omega_{max}).$$
///
/// The one mapping of the crate (the online MPC's [`crate::online::InputBounds::FromLimits`],
/// the explicit builder's operating points, the MPC + APF supervisor's defaults).
///
/// ```
/// use nonholo::models::UnicycleBounds;
/// let limits = UnicycleBounds { v_min: 0.0, v_max: 0.6, omega_max: 1.2 };
/// let (lo, hi) = nonholo_mpc::error_model::aux_bounds(&limits, 0.45, -0.3);
/// assert!((lo[0] + 0.15).abs() < 1e-15 && (hi[1] - 0.9).abs() < 1e-15);
/// ```
pub fn aux_bounds(limits: &UnicycleBounds<f64>, v_r: f64, omega_r: f64) -> ([f64; 2], [f64; 2]) {
    ([v_r - limits.v_max, omega_r - limits.omega_max], [v_r - limits.v_min, omega_r + limits.omega_max])
}

/// The discrete model `e_{k+1} = A e_k + B u_k` for period `period` (§8.5).
pub fn discretize(
    v_r: f64,
    w_r: f64,
    period: f64,
    method: Discretization,
) -> (SMatrix<f64, 3, 3>, SMatrix<f64, 3, 2>) {
    let (ac, bc) = linearization(v_r, w_r);
    match method {
        Discretization::Euler => (SMatrix::identity() + ac * period, bc * period),
        Discretization::ZeroOrderHold => {
            let mut m = DMatrix::<f64>::zeros(5, 5);
            m.view_mut((0, 0), (3, 3)).copy_from(&(ac * period));
            m.view_mut((0, 3), (3, 2)).copy_from(&(bc * period));
            let e = expm(&m);
            (e.fixed_view::<3, 3>(0, 0).into_owned(), e.fixed_view::<3, 2>(0, 3).into_owned())
        }
    }
}

/// Matrix exponential by scaling and squaring with a degree-18 Taylor series (ample for the
/// small, well-scaled matrices of a sampled kinematic model).
fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let norm = m.iter().map(|v| v.abs()).sum::<f64>().max(1e-300);
    let squarings = norm.log2().ceil().max(0.0) as i32 + 1;
    let scaled = m / 2f64.powi(squarings);
    let n = m.nrows();
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..=18 {
        term = &term * &scaled / k as f64;
        sum += &term;
    }
    for _ in 0..squarings {
        sum = &sum * &sum;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_model_matches_the_spec_numbers() {
        // §8.5: T = 0.02, v_r = 0.45, ω_r = −0.3.
        let (a, b) = discretize(0.45, -0.3, 0.02, Discretization::Euler);
        let want_a = SMatrix::<f64, 3, 3>::new(1.0, -0.006, 0.0, 0.006, 1.0, 0.009, 0.0, 0.0, 1.0);
        assert!((a - want_a).abs().max() < 1e-15);
        assert!((b - SMatrix::<f64, 3, 2>::new(0.02, 0.0, 0.0, 0.0, 0.0, 0.02)).abs().max() < 1e-15);
    }

    #[test]
    fn linearization_equals_finite_differences_of_the_nonlinear_dynamics() {
        let (ac, bc) = linearization(0.45, -0.3);
        let h = 1e-7;
        for j in 0..3 {
            let mut ep = Vector3::zeros();
            ep[j] = h;
            let d = (error_dynamics(&ep, &Vector2::zeros(), 0.45, -0.3)
                - error_dynamics(&-ep, &Vector2::zeros(), 0.45, -0.3))
                / (2.0 * h);
            assert!((d - ac.column(j)).norm() < 1e-9, "column {j}");
        }
        for j in 0..2 {
            let mut up = Vector2::zeros();
            up[j] = h;
            let d = (error_dynamics(&Vector3::zeros(), &up, 0.45, -0.3)
                - error_dynamics(&Vector3::zeros(), &-up, 0.45, -0.3))
                / (2.0 * h);
            assert!((d - bc.column(j)).norm() < 1e-9, "column {j}");
        }
    }

    #[test]
    fn error_dynamics_agree_with_differentiating_the_kanayama_error() {
        // ė from §8.2 equals d/dt of tracking_error along robot and reference unicycle motion.
        let (q, qr) = (Vector3::new(0.3, -0.2, 0.4), Vector3::new(0.5, 0.1, 0.9));
        let (v, w, v_r, w_r) = (0.4, 0.2, 0.45, -0.3);
        let h = 1e-6;
        let step = |q: &Vector3<f64>, v: f64, w: f64, dt: f64| {
            Vector3::new(q[0] + v * q[2].cos() * dt, q[1] + v * q[2].sin() * dt, q[2] + w * dt)
        };
        let fd = (tracking_error(&step(&q, v, w, h), &step(&qr, v_r, w_r, h))
            - tracking_error(&step(&q, v, w, -h), &step(&qr, v_r, w_r, -h)))
            / (2.0 * h);
        let e = tracking_error(&q, &qr);
        let u = auxiliary_inputs(&Vector2::new(v, w), e[2], v_r, w_r);
        assert!((fd - error_dynamics(&e, &u, v_r, w_r)).norm() < 1e-8);
        assert!((physical_inputs(&u, e[2], v_r, w_r) - Vector2::new(v, w)).norm() < 1e-15);
    }

    #[test]
    fn zoh_agrees_with_euler_to_first_order_and_with_fine_euler_steps() {
        let (v_r, w_r, t) = (0.45, -0.3, 0.02);
        let (az, bz) = discretize(v_r, w_r, t, Discretization::ZeroOrderHold);
        let (ae, be) = discretize(v_r, w_r, t, Discretization::Euler);
        assert!((az - ae).abs().max() < 1e-3 && (bz - be).abs().max() < 1e-3);
        // 10,000 Euler sub-steps of the continuous model converge to the exact hold.
        let (ac, bc) = linearization(v_r, w_r);
        let n = 10_000;
        let (mut a, mut b) = (SMatrix::<f64, 3, 3>::identity(), SMatrix::<f64, 3, 2>::zeros());
        for _ in 0..n {
            b += a * bc * (t / n as f64);
            a += ac * a * (t / n as f64);
        }
        assert!((az - a).abs().max() < 1e-7 && (bz - b).abs().max() < 1e-7);
        // A rotation about the reference: the 2×2 block is exactly a rotation by ω_r T.
        let (s, c) = (w_r * t).sin_cos();
        assert!((az[(0, 0)] - c).abs() < 1e-15 && (az[(0, 1)] - s).abs() < 1e-15);
    }
}
