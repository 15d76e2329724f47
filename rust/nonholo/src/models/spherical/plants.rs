//! The spherical robot as a plant for the integrators and the simulator: velocity inputs
//! ([`SphericalKinematic`]) or torque inputs ([`SphericalDynamic`]).

use super::{SphericalModel, SphericalRobot};
use crate::error::{Error, Result};
use crate::math::{clamp_lanes, Lane, Real, SMatrix, SVector, Vector2};
use crate::models::{Dynamics, Linearize, ModelInfo, SaturateLanes};

/// Angle states: `ψ` and `β` wrap for both models (no map depends on `β`, and only `sin`/`cos`
/// of `ψ` enter), `φ` too for Model O (a pure rolling angle there); Model L's lean `φ` is not
/// wrapped (its valid domain is `|φ| < π/2` anyway).
fn angle_states(model: SphericalModel) -> &'static [usize] {
    match model {
        SphericalModel::Level => &[2, 3, 4],
        SphericalModel::Lean => &[2, 3],
    }
}

/// The spherical robot driven by its velocity inputs `v = [β̇, φ̇]` (kinematic plant, spec
/// §2.1.2 / §2.2, Eq. 1): state `q = [x, y, ψ, β, φ]`,
///
/// $$\dot q = S(q)\, v.$$
///
/// [`Dynamics::check_state`] returns [`Error::Singular`] when Model L leaves its valid domain
/// (`|cos φ| ≤ 0.05`), so the simulator halts the run instead of integrating into the
/// singularity.
///
/// ```
/// use nonholo::models::{Dynamics, SphericalKinematic, SphericalRobot};
/// use nonholo::math::{SVector, Vector2};
/// let plant = SphericalKinematic::new(SphericalRobot::<f64>::default()); // Model O, ψ₀ = 0
/// let qd = plant.derivative(0.0, &SVector::zeros(), &Vector2::new(2.0, 1.0));
/// // ẋ = R β̇, ẏ = −R φ̇.
/// assert!((qd[0] - 0.3).abs() < 1e-15 && (qd[1] + 0.15).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalKinematic<T> {
    /// The robot (model and parameters).
    pub robot: SphericalRobot<T>,
}

impl<T: Real> Default for SphericalKinematic<T> {
    fn default() -> Self {
        Self::new(SphericalRobot::default())
    }
}

impl<T: Real> SphericalKinematic<T> {
    /// The kinematic plant of `robot`.
    pub fn new(robot: SphericalRobot<T>) -> Self {
        Self { robot }
    }
}

impl<T: Real> Dynamics<T, 5, 2> for SphericalKinematic<T> {
    #[inline]
    fn derivative(&self, _t: T, x: &SVector<T, 5>, u: &Vector2<T>) -> SVector<T, 5> {
        self.robot.s_matrix(x) * u
    }

    fn info(&self) -> ModelInfo<5, 2> {
        ModelInfo {
            name: "spherical_kinematic",
            state_names: ["x", "y", "psi", "beta", "phi"],
            state_units: ["m", "m", "rad", "rad", "rad"],
            input_names: ["beta_dot", "phi_dot"],
            input_units: ["rad/s", "rad/s"],
            angle_states: angle_states(self.robot.model()),
        }
    }

    /// No input bounds: returns `u` unchanged.
    #[inline]
    fn saturate(&self, u: &Vector2<T>) -> (Vector2<T>, bool) {
        (*u, false)
    }

    /// # Errors
    /// See [`SphericalRobot::check_configuration`].
    #[inline]
    fn check_state(&self, x: &SVector<T, 5>) -> Result<()> {
        self.robot.check_configuration(x)
    }
}

impl<T: Real> Linearize<T, 5, 2> for SphericalKinematic<T> {
    /// `A = ∂(S(q) v)/∂q` ([`SphericalRobot::velocity_jacobian`]: zero for Model O), `B = S(q)`.
    #[inline]
    fn jacobians(&self, _t: T, x: &SVector<T, 5>, u: &Vector2<T>) -> (SMatrix<T, 5, 5>, SMatrix<T, 5, 2>) {
        (self.robot.velocity_jacobian(x, u), self.robot.s_matrix(x))
    }
}

/// The spherical robot driven by its motor torques `τ = [τ_β, τ_φ]` (spec §2.3): state
/// `z = [q, v] = [x, y, ψ, β, φ, β̇, φ̇]`,
///
/// $$\dot z = \begin{bmatrix} S(q)\,v \\ \bar M(q)^{-1}\big(\bar B\tau - \bar n(q, v)\big)\end{bmatrix},
///   \qquad \bar B = I_2.$$
///
/// [`Dynamics::saturate`] clips each torque to `|τ_j| ≤ tau_max` (default `∞`: off, as in the
/// paper, spec §4). [`Dynamics::check_state`] as for [`SphericalKinematic`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalDynamic<T> {
    robot: SphericalRobot<T>,
    tau_max: T,
}

impl<T: Real> Default for SphericalDynamic<T> {
    fn default() -> Self {
        Self::new(SphericalRobot::default())
    }
}

impl<T: Real> SphericalDynamic<T> {
    /// The torque-driven plant of `robot`, without a torque limit.
    pub fn new(robot: SphericalRobot<T>) -> Self {
        Self { robot, tau_max: T::c(f64::INFINITY) }
    }

    /// The same plant with the torque limit `|τ_j| ≤ tau_max` \[N·m\] (`∞` = off).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"tau_max"`) unless `tau_max > 0` (NaN refused).
    pub fn with_tau_max(mut self, tau_max: T) -> Result<Self> {
        if tau_max.is_nan() || tau_max <= T::zero() {
            return Err(Error::InvalidParameter { field: "tau_max", reason: "must be > 0 (inf = off)" });
        }
        self.tau_max = tau_max;
        Ok(self)
    }

    /// The robot.
    #[inline]
    pub fn robot(&self) -> &SphericalRobot<T> {
        &self.robot
    }

    /// The torque limit \[N·m\] (`∞` = off).
    #[inline]
    pub fn tau_max(&self) -> T {
        self.tau_max
    }

    /// Splits `z` into `q` and `v`.
    #[inline]
    pub fn split(z: &SVector<T, 7>) -> (SVector<T, 5>, Vector2<T>) {
        (z.fixed_rows::<5>(0).into_owned(), z.fixed_rows::<2>(5).into_owned())
    }

    /// Joins `q` and `v` into `z`.
    #[inline]
    pub fn join(q: &SVector<T, 5>, v: &Vector2<T>) -> SVector<T, 7> {
        SVector::<T, 7>::from([q[0], q[1], q[2], q[3], q[4], v[0], v[1]])
    }

    /// One classical RK4 step of Model O (level platform) under a zero-order hold, over lanes
    /// (`L = T`: one robot), before angle wrapping: the operations of
    /// [`crate::integrate::rk4`] on [`Dynamics::derivative`] in the same order, with what is
    /// constant for Model O (`S`, `M̄ = J₀ I₂`, `n̄ = 0`, so `v̇` is the same at every stage and
    /// `k₃ = k₂`) settled once. [`Dynamics::rk4_step`] calls it for Model O, the batch
    /// simulator's lane kernel for several robots at a time.
    ///
    /// The caller makes sure the robot is Model O (for Model L the result is meaningless).
    #[inline(always)]
    pub fn level_rk4_lanes<L: Lane<T>>(&self, z: [L; 7], u: [L; 2], dt: T) -> [L; 7] {
        let (q0, v0) = (SVector::<T, 5>::zeros(), Vector2::zeros());
        let sm = self.robot.s_matrix(&q0);
        let m = self.robot.reduced_mass_diagonal(&q0);
        let n = self.robot.reduced_bias(&q0, &v0);
        let s = |i: usize, j: usize| L::splat(sm[(i, j)]);
        // q̇ = S v, row by row as the matrix product forms it.
        let qdot = |v: [L; 2]| -> [L; 5] { core::array::from_fn(|i| s(i, 0) * v[0] + s(i, 1) * v[1]) };
        // v̇ = M̄⁻¹(τ − n̄), the same at every stage.
        let a = [(u[0] - L::splat(n[0])) / L::splat(m[0]), (u[1] - L::splat(n[1])) / L::splat(m[1])];
        let (half, dt_l) = (L::splat(dt * T::c(0.5)), L::splat(dt));
        let v = [z[5], z[6]];
        let k1 = qdot(v);
        let v2 = [v[0] + a[0] * half, v[1] + a[1] * half];
        let k2 = qdot(v2);
        // k₃ = f(z + k₂ h/2) has the velocity v + a h/2 = v₂ again: k₃ = k₂.
        let v4 = [v[0] + a[0] * dt_l, v[1] + a[1] * dt_l];
        let k4 = qdot(v4);
        let (two, sixth) = (L::splat(T::c(2.0)), L::splat(dt / T::c(6.0)));
        let comb = |x: L, k1: L, k2: L, k4: L| x + (k1 + (k2 + k2) * two + k4) * sixth;
        let mut next = z;
        for i in 0..5 {
            next[i] = comb(z[i], k1[i], k2[i], k4[i]);
        }
        next[5] = comb(z[5], a[0], a[0], a[0]);
        next[6] = comb(z[6], a[1], a[1], a[1]);
        next
    }

    /// Mechanical energy `½ vᵀ M̄ v + U` of state `z` (conserved without torque, spec §2.1.6).
    #[inline]
    pub fn energy(&self, z: &SVector<T, 7>) -> T {
        let (q, v) = Self::split(z);
        self.robot.kinetic_energy(&q, &v) + self.robot.potential_energy(&q)
    }
}

impl<T: Real> Dynamics<T, 7, 2> for SphericalDynamic<T> {
    #[inline]
    fn derivative(&self, _t: T, x: &SVector<T, 7>, u: &Vector2<T>) -> SVector<T, 7> {
        let (q, v) = Self::split(x);
        let (qd, vd) = self.robot.state_rates(&q, &v, u);
        Self::join(&qd, &vd)
    }

    /// Model O through [`SphericalDynamic::level_rk4_lanes`] (the same bits as the generic
    /// RK4, with the constant maps settled once); Model L the generic RK4.
    #[inline]
    fn rk4_step(&self, t: T, x: &SVector<T, 7>, u: &Vector2<T>, dt: T) -> SVector<T, 7>
    where
        Self: Sized,
    {
        match self.robot.model() {
            SphericalModel::Level => {
                let z = [x[0], x[1], x[2], x[3], x[4], x[5], x[6]];
                SVector::<T, 7>::from(self.level_rk4_lanes(z, [u[0], u[1]], dt))
            }
            SphericalModel::Lean => crate::integrate::rk4(self, t, x, u, dt),
        }
    }

    fn info(&self) -> ModelInfo<7, 2> {
        ModelInfo {
            name: "spherical_dynamic",
            state_names: ["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"],
            state_units: ["m", "m", "rad", "rad", "rad", "rad/s", "rad/s"],
            input_names: ["tau_beta", "tau_phi"],
            input_units: ["N m", "N m"],
            angle_states: angle_states(self.robot.model()),
        }
    }

    /// Clips each torque to `[−tau_max, tau_max]` ([`SaturateLanes::saturate_lanes`] on one
    /// robot).
    #[inline]
    fn saturate(&self, u: &Vector2<T>) -> (Vector2<T>, bool) {
        let ([a, b], clipped) = self.saturate_lanes([u[0], u[1]]);
        (Vector2::new(a, b), clipped)
    }

    /// # Errors
    /// See [`SphericalRobot::check_configuration`]; also [`Error::NonFinite`] for a
    /// non-finite velocity.
    #[inline]
    fn check_state(&self, x: &SVector<T, 7>) -> Result<()> {
        let (q, v) = Self::split(x);
        if !crate::math::all_finite(&v) {
            return Err(Error::NonFinite { field: "state" });
        }
        self.robot.check_configuration(&q)
    }
}

impl<T: Real> SaturateLanes<T, 2> for SphericalDynamic<T> {
    /// Each torque clamped to `[−tau_max, tau_max]`; clipped where either was.
    #[inline(always)]
    fn saturate_lanes<L: Lane<T>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        let (lo, hi) = (L::splat(-self.tau_max), L::splat(self.tau_max));
        let (a, ca) = clamp_lanes(u[0], lo, hi);
        let (b, cb) = clamp_lanes(u[1], lo, hi);
        ([a, b], ca | cb)
    }
}
