//! The Lyapunov-based torque layer of the spherical robot (spec `spherical.md` §4, Eq. 26–33).

use super::{sample_finite, KinematicLaw, LawOutput, LevelLaw};
use crate::control::{Command, Context, ControlStatus, Controller};
use crate::error::{check_positive, Error, Result};
use crate::math::{all_finite, clamp, Lane, Real, SVector, Vector2};
use crate::models::{SphericalDynamic, SphericalModel, SphericalRobot};
use crate::reference::{RefSample, Reference};

/// Settings of [`TorqueCascade`] (spec §4, §9).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct TorqueSettings<T> {
    /// Kinetic gains `K = diag(k_β, k_φ)` \[1/s\] (> 0). Default `[10, 10]` (RECONSTRUCTED).
    pub gains: [T; 2],
    /// Central-difference step `ε` of `v̇_d` (> 0). Default `1e-6` for `f64` (spec §4); for
    /// `f32`, `ε_mach^{1/3} ≈ 5e-3` (a `1e-6` step would cancel every digit).
    pub fd_step: T,
    /// Torque limit `|τ_j| ≤ tau_max` \[N·m\] (> 0; default `∞` = off, as in the paper).
    pub tau_max: T,
}

impl<T: Real> Default for TorqueSettings<T> {
    fn default() -> Self {
        let eps = T::default_epsilon();
        let fd_step = if eps < T::c(1e-10) { T::c(1e-6) } else { eps.cbrt() };
        Self { gains: [T::c(10.0), T::c(10.0)], fd_step, tau_max: T::c(f64::INFINITY) }
    }
}

impl<T: Real> TorqueSettings<T> {
    /// Checks the gains and `fd_step` finite and > 0, `tau_max > 0` (may be `∞`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_positive("gains", self.gains[0])?;
        check_positive("gains", self.gains[1])?;
        check_positive("fd_step", self.fd_step)?;
        if self.tau_max.is_nan() || self.tau_max <= T::zero() {
            return Err(Error::InvalidParameter { field: "tau_max", reason: "must be > 0 (inf = off)" });
        }
        Ok(())
    }
}

/// The velocity-error Lyapunov function `V₂ = ½ e_vᵀ e_v`, `e_v = v_d − v` (Eq. 27).
#[inline]
pub fn velocity_lyapunov<T: Real>(desired: &Vector2<T>, v: &Vector2<T>) -> T {
    T::c(0.5) * (desired - v).norm_squared()
}

/// What the cascade computed at its last evaluation (for logs and plots).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeRecord<T: Real> {
    /// `v_d` \[rad/s\].
    pub desired_velocity: Vector2<T>,
    /// `v̇_d` \[rad/s²\].
    pub desired_acceleration: Vector2<T>,
    /// The repulsive force of the kinematic law \[m\].
    pub force: Vector2<T>,
    /// The torque before the clamp \[N·m\].
    pub torque: Vector2<T>,
    /// `V₂ = ½|v_d − v|²`.
    pub lyapunov: T,
}

impl<T: Real> Default for CascadeRecord<T> {
    fn default() -> Self {
        let z = Vector2::zeros();
        Self { desired_velocity: z, desired_acceleration: z, force: z, torque: z, lyapunov: T::zero() }
    }
}

/// The torque cascade of spec §4: a [`KinematicLaw`] `K` gives `v_d = κ(t, q)`, and the
/// Lyapunov-based kinetic law (Eq. 26–33) tracks it through the reduced dynamics
/// `M̄ v̇ + n̄ = B̄ τ`, `B̄ = I₂`:
///
/// $$e_v = v_d - v,\qquad \tau = \bar B^{-1}\big[\bar M(q)(\dot v_d + K e_v) + \bar n(q, v)\big],$$
///
/// so with the exact model `ė_v = −K e_v`, `V₂ = ½e_vᵀe_v` and `V̇₂ = −e_vᵀKe_v < 0`
/// (Eq. 33). The total derivative of `v_d` along the motion (RECONSTRUCTED procedure, spec §4)
/// is taken by central differences with step `ε`:
///
/// $$\dot v_d \approx \frac{\kappa(t+\varepsilon, q) - \kappa(t-\varepsilon, q)}{2\varepsilon} +
///   \frac{\kappa(t, q+\varepsilon\dot q) - \kappa(t, q-\varepsilon\dot q)}{2\varepsilon},
///   \qquad \dot q = S(q)\,v.$$
///
/// The cascade's own robot model (`M̄`, `n̄`, `S`) is a separate value from the plant's (and by
/// default a copy of the law's; see [`TorqueCascade::with_robot`] for model-mismatch runs). A
/// clamp `|τ_j| ≤ tau_max` reports [`ControlStatus::Saturated`]. A singular position map (Model
/// L leaving its valid domain) is an `Err` (the simulator halts the run).
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueCascade<K, T: Real = f64> {
    law: K,
    robot: SphericalRobot<T>,
    settings: TorqueSettings<T>,
    /// The cascade as constants when law and torque layer both use Model O and the law is a
    /// [`LevelLaw`] (settled whenever the law or the robot is set).
    level: Option<LevelCascade<T>>,
    last: CascadeRecord<T>,
    last_mode: u8,
}

impl<T: Real, K: KinematicLaw<T>> TorqueCascade<K, T> {
    /// The cascade of `law`, with a copy of the law's robot model for `M̄`, `n̄`, `S`.
    ///
    /// # Errors
    /// When `settings` do not [validate](TorqueSettings::validate).
    pub fn new(law: K, settings: TorqueSettings<T>) -> Result<Self> {
        settings.validate()?;
        let robot = *law.robot();
        let level = LevelCascade::of(&law, &robot, &settings);
        Ok(Self { law, robot, settings, level, last: CascadeRecord::default(), last_mode: 0 })
    }

    /// The same cascade with another internal robot model for the torque layer (the kinematic
    /// law keeps its own).
    pub fn with_robot(mut self, robot: SphericalRobot<T>) -> Self {
        self.robot = robot;
        self.level = LevelCascade::of(&self.law, &robot, &self.settings);
        self
    }

    /// The cascade as constants ([`LevelCascade`]) when the law is a [`LevelLaw`] and the
    /// torque layer's robot is Model O too; `None` otherwise.
    #[inline]
    pub fn level(&self) -> Option<&LevelCascade<T>> {
        self.level.as_ref()
    }

    /// The kinematic law.
    pub fn law(&self) -> &K {
        &self.law
    }

    /// The torque layer's robot model.
    pub fn robot(&self) -> &SphericalRobot<T> {
        &self.robot
    }

    /// The settings.
    pub fn settings(&self) -> &TorqueSettings<T> {
        &self.settings
    }

    /// The record of the last [`Controller::control`] call.
    pub fn last_record(&self) -> &CascadeRecord<T> {
        &self.last
    }

    /// `V₂ = ½|v_d − v|²` at the last [`Controller::control`] call (Eq. 27).
    pub fn last_lyapunov(&self) -> T {
        self.last.lyapunov
    }

    /// `v_d = κ(t, q)` and its total derivative `v̇_d` along `q̇ = S(q) v` (central differences,
    /// see the type's documentation).
    ///
    /// # Errors
    /// As [`KinematicLaw::evaluate`], at `(t, q)` or at a perturbed point.
    pub fn desired_motion(
        &self,
        t: T,
        q: &SVector<T, 5>,
        v: &Vector2<T>,
        reference: &dyn Reference<T>,
    ) -> Result<(LawOutput<T>, Vector2<T>)> {
        if let Some(motion) = self.level.as_ref().and_then(|l| l.motion(t, q, v, reference)) {
            return Ok(motion);
        }
        let out = self.law.evaluate(t, q, reference)?;
        let eps = self.settings.fd_step;
        let two_eps = eps + eps;
        let k = |t: T, q: &SVector<T, 5>| self.law.desired_velocity(t, q, reference);
        let d_t = (k(t + eps, q)? - k(t - eps, q)?) / two_eps;
        let dq = self.robot.s_matrix(q) * v * eps;
        let d_q = (k(t, &(q + dq))? - k(t, &(q - dq))?) / two_eps;
        Ok((out, d_t + d_q))
    }

    /// The unclamped torque (Eq. 31) and the record, for state `z = [q, v]` at `t`.
    ///
    /// # Errors
    /// As [`TorqueCascade::desired_motion`]; [`Error::NonFinite`] for a non-finite state.
    pub fn torque(&self, t: T, z: &SVector<T, 7>, reference: &dyn Reference<T>) -> Result<CascadeRecord<T>> {
        if !all_finite(z) {
            return Err(Error::NonFinite { field: "state" });
        }
        let (q, v) = SphericalDynamic::split(z);
        let (out, vd_dot) = self.desired_motion(t, &q, &v, reference)?;
        let e_v = out.velocity - v;
        let [kb, kf] = self.settings.gains;
        let m = self.robot.reduced_mass_diagonal(&q);
        let n = self.robot.reduced_bias(&q, &v);
        let [t0, t1] = torque_lanes(
            [m[0], m[1]],
            [n[0], n[1]],
            [out.velocity[0], out.velocity[1]],
            [vd_dot[0], vd_dot[1]],
            [v[0], v[1]],
            [kb, kf],
        );
        let torque = Vector2::new(t0, t1);
        Ok(CascadeRecord {
            desired_velocity: out.velocity,
            desired_acceleration: vd_dot,
            force: out.force,
            torque,
            lyapunov: T::c(0.5) * e_v.norm_squared(),
        })
    }
}

/// The kinetic law of Eq. 31 over lanes: `τ = M̄ (v̇_d + K e_v) + n̄`, `e_v = v_d − v`
/// (diagonal `M̄ = diag(m)`, gains `k`); the single definition of the cascade's torque.
#[inline(always)]
pub(crate) fn torque_lanes<T: Real, L: Lane<T>>(
    m: [L; 2],
    n: [L; 2],
    desired: [L; 2],
    rate: [L; 2],
    v: [L; 2],
    k: [T; 2],
) -> [L; 2] {
    let e = [desired[0] - v[0], desired[1] - v[1]];
    [m[0] * (rate[0] + L::splat(k[0]) * e[0]) + n[0], m[1] * (rate[1] + L::splat(k[1]) * e[1]) + n[1]]
}

/// What [`LevelCascade::motion_lanes`] computes for one state: `v_d`, its total derivative
/// `v̇_d`, and the perturbed configurations `q ± ε S v` the derivative evaluated the law at
/// (the general path requires them finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelMotion<L> {
    /// `v_d = κ(t, q)`.
    pub velocity: [L; 2],
    /// `v̇_d` by central differences along `t` and along `q̇ = S v`.
    pub rate: [L; 2],
    /// `q + ε S v`.
    pub q_plus: [L; 5],
    /// `q − ε S v`.
    pub q_minus: [L; 5],
}

/// A [`TorqueCascade`] whose law is a [`LevelLaw`] and whose torque layer uses Model O, settled
/// into constants (`S`, `M̄ = J₀ I₂`, `n̄ = 0` are constant for Model O): the single definition
/// of that cascade's arithmetic, over lanes ([`LevelCascade::motion_lanes`],
/// [`LevelCascade::torque_lanes`]). The cascade's scalar path calls it with one `f64`, the
/// batch simulator's lane kernel with several robots, so both give the same bits (and those of
/// the general path: the same operations in the same order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelCascade<T: Real> {
    law: LevelLaw<T>,
    /// The torque layer's `S` (row-major, 5×2).
    s: [T; 10],
    /// `diag M̄`.
    mass: [T; 2],
    /// `n̄` (zero for Model O; kept so the torque is the general path's `… + n̄`).
    bias: [T; 2],
    gains: [T; 2],
    eps: T,
    tau_max: T,
}

impl<T: Real> LevelCascade<T> {
    /// The constants of `law` under the torque layer `robot`, when both are Model O's.
    fn of<K: KinematicLaw<T>>(
        law: &K,
        robot: &SphericalRobot<T>,
        settings: &TorqueSettings<T>,
    ) -> Option<Self> {
        let level = law.level_law()?;
        if robot.model() != SphericalModel::Level {
            return None;
        }
        let (q, v) = (SVector::<T, 5>::zeros(), Vector2::zeros());
        let sm = robot.s_matrix(&q);
        let m = robot.reduced_mass_diagonal(&q);
        let n = robot.reduced_bias(&q, &v);
        Some(Self {
            law: level,
            s: core::array::from_fn(|i| sm[(i / 2, i % 2)]),
            mass: [m[0], m[1]],
            bias: [n[0], n[1]],
            gains: settings.gains,
            eps: settings.fd_step,
            tau_max: settings.tau_max,
        })
    }

    /// The central-difference step `ε`: the law is evaluated at `t` and `t ± ε`.
    #[inline]
    pub fn fd_step(&self) -> T {
        self.eps
    }

    /// The cascade's torque limit (`∞` = off).
    #[inline]
    pub fn tau_max(&self) -> T {
        self.tau_max
    }

    /// `v_d` and `v̇_d` (see [`TorqueCascade::desired_motion`]) for configurations `q` and
    /// velocities `v` over lanes, from the reference samples `r = [r(t), r(t + ε), r(t − ε)]`.
    /// The caller checks inputs and outputs finite.
    #[inline(always)]
    pub fn motion_lanes<L: Lane<T>>(&self, q: [L; 5], v: [L; 2], r: [&RefSample<T>; 3]) -> LevelMotion<L> {
        let k = |x: L, y: L, r: &RefSample<T>| self.law.velocity_lanes(x, y, &r.pos, &r.vel);
        let velocity = k(q[0], q[1], r[0]);
        let two_eps = L::splat(self.eps + self.eps);
        let (p, m) = (k(q[0], q[1], r[1]), k(q[0], q[1], r[2]));
        let d_t = [(p[0] - m[0]) / two_eps, (p[1] - m[1]) / two_eps];
        // dq = (S v) ε, row by row as the matrix product forms it.
        let (s, eps) = (self.s, L::splat(self.eps));
        let dq: [L; 5] =
            core::array::from_fn(|i| (L::splat(s[2 * i]) * v[0] + L::splat(s[2 * i + 1]) * v[1]) * eps);
        let q_plus: [L; 5] = core::array::from_fn(|i| q[i] + dq[i]);
        let q_minus: [L; 5] = core::array::from_fn(|i| q[i] - dq[i]);
        let (p, m) = (k(q_plus[0], q_plus[1], r[0]), k(q_minus[0], q_minus[1], r[0]));
        let d_q = [(p[0] - m[0]) / two_eps, (p[1] - m[1]) / two_eps];
        LevelMotion { velocity, rate: [d_t[0] + d_q[0], d_t[1] + d_q[1]], q_plus, q_minus }
    }

    /// The unclamped torque (Eq. 31) of a [`LevelMotion`] at velocities `v`, over lanes.
    #[inline(always)]
    pub fn torque_lanes<L: Lane<T>>(&self, motion: &LevelMotion<L>, v: [L; 2]) -> [L; 2] {
        let (m, n) = (self.mass.map(L::splat), self.bias.map(L::splat));
        torque_lanes(m, n, motion.velocity, motion.rate, v, self.gains)
    }

    /// `(v_d, v̇_d)` of one robot when every input and output is finite (then the general path
    /// would return the same numbers); `None` otherwise (the general path then reports the
    /// error).
    #[inline]
    fn motion(
        &self,
        t: T,
        q: &SVector<T, 5>,
        v: &Vector2<T>,
        reference: &dyn Reference<T>,
    ) -> Option<(LawOutput<T>, Vector2<T>)> {
        let r = [reference.sample(t), reference.sample(t + self.eps), reference.sample(t - self.eps)];
        if !r.iter().all(sample_finite) {
            return None;
        }
        let m = self.motion_lanes([q[0], q[1], q[2], q[3], q[4]], [v[0], v[1]], [&r[0], &r[1], &r[2]]);
        // q ± ε S v finite implies q finite; a finite v̇_d implies the four perturbed laws finite.
        let finite = |xs: &[T]| xs.iter().all(|x| x.is_finite());
        if !(finite(&m.velocity) && finite(&m.rate) && finite(&m.q_plus) && finite(&m.q_minus)) {
            return None;
        }
        let velocity = Vector2::new(m.velocity[0], m.velocity[1]);
        Some((LawOutput { velocity, force: Vector2::zeros() }, Vector2::new(m.rate[0], m.rate[1])))
    }
}

impl<T: Real, K: KinematicLaw<T>> Controller<T, 7, 2> for TorqueCascade<K, T> {
    /// The torque for the [`SphericalDynamic`] plant, clamped to `tau_max`
    /// ([`ControlStatus::Saturated`] when clipped).
    fn control(&mut self, ctx: &Context<'_, T, 7>) -> Result<Command<T, 2>> {
        let rec = self.torque(ctx.t, ctx.x, ctx.reference)?;
        if !all_finite(&rec.torque) {
            return Err(Error::NonFinite { field: "reference" });
        }
        let lim = self.settings.tau_max;
        let (a, ca) = clamp(rec.torque[0], -lim, lim);
        let (b, cb) = clamp(rec.torque[1], -lim, lim);
        self.last = rec;
        self.last_mode = LawOutput { velocity: rec.desired_velocity, force: rec.force }.mode();
        let status = if ca || cb { ControlStatus::Saturated } else { ControlStatus::Ok };
        Ok(Command { u: Vector2::new(a, b), status })
    }

    fn reset(&mut self) {
        self.last = CascadeRecord::default();
        self.last_mode = 0;
    }

    /// The torque is a function of the context (kinematic laws evaluate through `&self`); the
    /// last record is only reported.
    fn is_memoryless(&self) -> bool {
        true
    }

    /// 0: no obstacle force; 1: the repulsive field is active (`|F| > 1e-3`).
    fn mode(&self) -> u8 {
        self.last_mode
    }
}
