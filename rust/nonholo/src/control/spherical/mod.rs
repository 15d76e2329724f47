//! Controllers of the pendulum-driven spherical robot (spec `spherical.md` §3–§5).
//!
//! Kinematic laws `v_d = κ(t, q)` ([`KinematicLaw`]): [`TaylorPredictive`] (the paper's
//! "MPC", §3.1) and [`SphericalFl`] (feedback linearisation, §3.2), each with the optional
//! obstacle modification of §5 ([`Avoidance`], feature `alloc`). Each is a
//! `Controller<T, 5, 2>` for the velocity-driven [`SphericalKinematic`] plant and the outer loop
//! of [`TorqueCascade`] (§4), the `Controller<T, 7, 2>` of the torque-driven
//! [`SphericalDynamic`] plant.
//!
//! Both laws invert the 2×2 map from `v = [β̇, φ̇]` to the velocity of the tracked point. With
//! [`TrackingPoint::Centre`] (the paper's laws, the default) that point is the centre; with
//! [`TrackingPoint::LeanAware`] it is a point ahead of the centre along the heading, which damps
//! Model L's lean (see its documentation).
//!
//! [`SphericalKinematic`]: crate::models::SphericalKinematic
//! [`SphericalDynamic`]: crate::models::SphericalDynamic

#[cfg(feature = "alloc")]
mod avoidance;
mod flc;
mod taylor;
mod torque;

#[cfg(feature = "alloc")]
pub use avoidance::Avoidance;
pub use flc::{ObstacleFeedback, SphericalFl, SphericalFlSettings};
pub use taylor::{TaylorPredictive, TaylorSettings};
pub use torque::{
    velocity_lyapunov, CascadeRecord, LevelCascade, LevelMotion, TorqueCascade, TorqueSettings,
};

use crate::control::{Command, Context, ControlStatus, Controller};
use crate::error::{check_positive, Error, Result};
use crate::math::{all_finite, exact_reciprocal, Lane, Matrix2, Real, SVector, Vector2};
use crate::models::{SphericalModel, SphericalRobot};
use crate::reference::{RefSample, Reference};

/// `|F|` above which the repulsive field counts as active ([`LawOutput::mode`] = 1) \[m\].
pub const FIELD_ACTIVE_THRESHOLD: f64 = 1e-3;

/// What a kinematic law returns: the desired velocity and the repulsive force it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput<T: Real> {
    /// `v_d = [β̇_d, φ̇_d]` \[rad/s\].
    pub velocity: Vector2<T>,
    /// The repulsive force `F` of §5 added to the error \[m\] (zero without avoidance).
    pub force: Vector2<T>,
}

impl<T: Real> LawOutput<T> {
    /// 0 when no obstacle force acts, 1 when the repulsive field is active
    /// (`|F| > FIELD_ACTIVE_THRESHOLD`).
    #[inline]
    pub fn mode(&self) -> u8 {
        u8::from(self.force.norm() > T::c(FIELD_ACTIVE_THRESHOLD))
    }
}

/// A kinematic law `v_d = κ(t, q)` of the spherical robot: pure in `(t, q)` (the torque
/// cascade differentiates it numerically).
pub trait KinematicLaw<T: Real> {
    /// Evaluates the law: desired velocity and the repulsive force used.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `q` (`"state"`) or reference (`"reference"`);
    /// [`Error::Singular`] outside the robot's valid domain (Model L, `|cos φ| ≤ 0.05`).
    fn evaluate(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<LawOutput<T>>;

    /// The desired velocity `v_d = [β̇_d, φ̇_d]` (see [`KinematicLaw::evaluate`]).
    ///
    /// # Errors
    /// As [`KinematicLaw::evaluate`].
    #[inline]
    fn desired_velocity(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<Vector2<T>> {
        Ok(self.evaluate(t, q, reference)?.velocity)
    }

    /// The robot model the law inverts.
    fn robot(&self) -> &SphericalRobot<T>;

    /// The law as constants when it is Model O's centre-point law without obstacles (then
    /// `v_d` is an affine function of `r`, `ṙ` and the position with constant coefficients, and
    /// [`LevelLaw::velocity_lanes`] computes it, several robots at a time if wanted); `None`
    /// otherwise. Default `None`.
    #[inline]
    fn level_law(&self) -> Option<LevelLaw<T>> {
        None
    }
}

/// A kinematic law of Model O (level platform, spec §2.2) tracking the centre without
/// obstacles, settled into constants: `G` is constant there, so the law's map from the
/// demanded velocity `χ = (r − p)/h + ṙ` (spec §3.1, Eq. 23–25; `F = 0`) to `v_d` is a constant
/// 2×2 matrix. [`LevelLaw::velocity_lanes`] evaluates it in the same floating-point operations,
/// in the same order, as the law's general path (frame, then the inverse or the normal
/// equations), so both give the same bits; it is the single definition behind the law's
/// Model O evaluation and the batch simulator's lane kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelLaw<T> {
    /// The error gain's divisor: `χ = (e + F)/h + ṙ` (Taylor: the horizon).
    horizon: T,
    /// `1/h` when it is exact ([`exact_reciprocal`]: `h` a power of two, as the default 0.5
    /// s): then `·/h` is `·(1/h)`, the same bits.
    inv_horizon: Option<T>,
    map: LevelMap<T>,
}

/// How [`LevelLaw`] maps `χ` to `v_d`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LevelMap<T> {
    /// `v_d = G⁻¹ χ` with `G⁻¹` as [`Tracker::inverse_map`] forms it (row-major).
    Inverse([T; 4]),
    /// `v_d = adj(N)(h² Gᵀχ)/det N`, `N = h²GᵀG + w_u I` (the Taylor law with `w_u > 0`):
    /// `Gᵀ` and `adj N` row-major.
    Normal { gt: [T; 4], hh: T, adj: [T; 4], det: T },
}

impl<T: Real> LevelLaw<T> {
    /// The law `v_d = G⁻¹((r − p)/h + ṙ)` of Model O's constant map `g`.
    pub(crate) fn inverse(tracker: &Tracker<T>, horizon: T, g: Matrix2<T>) -> Self {
        let frame =
            TrackFrame { error: Vector2::zeros(), rdot: Vector2::zeros(), map: g, force: Vector2::zeros() };
        let m = tracker.inverse_map(&frame);
        let map = LevelMap::Inverse([m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]);
        Self { horizon, inv_horizon: exact_reciprocal(horizon), map }
    }

    /// The Taylor law with input weight `w > 0`: `v_d = (h²GᵀG + wI)⁻¹ h² Gᵀ χ`.
    pub(crate) fn normal(horizon: T, w: T, g: Matrix2<T>) -> Self {
        let h = horizon;
        // The same expressions as `TaylorPredictive::evaluate`'s general path.
        let normal = g.transpose() * g * (h * h) + Matrix2::identity() * w;
        let det = normal[(0, 0)] * normal[(1, 1)] - normal[(0, 1)] * normal[(1, 0)];
        let adj = [normal[(1, 1)], -normal[(0, 1)], -normal[(1, 0)], normal[(0, 0)]];
        let gt = [g[(0, 0)], g[(1, 0)], g[(0, 1)], g[(1, 1)]];
        Self {
            horizon,
            inv_horizon: exact_reciprocal(horizon),
            map: LevelMap::Normal { gt, hh: h * h, adj, det },
        }
    }

    /// `v_d` at the centre `p = (x, y)` for the reference position `pos` and velocity `vel`,
    /// over lanes (`L = T`: one robot). The caller checks the inputs and the output finite (as
    /// the law's frame and output do).
    #[inline(always)]
    pub fn velocity_lanes<L: Lane<T>>(&self, x: L, y: L, pos: &Vector2<T>, vel: &Vector2<T>) -> [L; 2] {
        let zero = L::splat(T::zero());
        // χ = (e + F)/h + ṙ, e = r − p, F = 0 (added, as the general path does: it turns a
        // −0 error into +0).
        let (e0, e1) = (L::splat(pos[0]) - x + zero, L::splat(pos[1]) - y + zero);
        let (s0, s1) = match self.inv_horizon {
            Some(inv) => (e0 * L::splat(inv), e1 * L::splat(inv)),
            None => (e0 / L::splat(self.horizon), e1 / L::splat(self.horizon)),
        };
        let (c0, c1) = (s0 + L::splat(vel[0]), s1 + L::splat(vel[1]));
        match self.map {
            LevelMap::Inverse(m) => {
                let s = L::splat;
                [s(m[0]) * c0 + s(m[1]) * c1, s(m[2]) * c0 + s(m[3]) * c1]
            }
            LevelMap::Normal { gt, hh, adj, det } => {
                let s = L::splat;
                let r0 = (s(gt[0]) * c0 + s(gt[1]) * c1) * s(hh);
                let r1 = (s(gt[2]) * c0 + s(gt[3]) * c1) * s(hh);
                [(s(adj[0]) * r0 + s(adj[1]) * r1) / s(det), (s(adj[2]) * r0 + s(adj[3]) * r1) / s(det)]
            }
        }
    }

    /// The law on one robot through [`LevelLaw::velocity_lanes`], with the checks of the
    /// general path (finite state, finite reference, finite output), for `q` and `r = r(t)`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] (`"state"` or `"reference"`), as the general path.
    #[inline]
    pub(crate) fn evaluate(&self, q: &SVector<T, 5>, r: &RefSample<T>) -> Result<Vector2<T>> {
        let [v0, v1] = self.velocity_lanes(q[0], q[1], &r.pos, &r.vel);
        let v = Vector2::new(v0, v1);
        if all_finite(&v) {
            Ok(v)
        } else {
            Err(Error::NonFinite { field: "reference" })
        }
    }
}

/// Which point of the robot a law drives onto the reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        tag = "kind",
        rename_all = "snake_case",
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub enum TrackingPoint<T> {
    /// The shell's centre `p = [x, y]` tracks `r` (the paper's position-only laws, spec §3;
    /// default). For Model L the heading and lean are then internal dynamics with the neutrally
    /// stable behaviour of spec §2.1.7: with obstacles they can drive `φ` to ±π/2.
    #[default]
    Centre,
    /// Model L only (NEW, not in the paper; see `docs/spherical.md`): the point
    /// `p_ℓ = p + ℓ(cos ψ, sin ψ)` a distance `ℓ = lookahead` ahead of the centre along the
    /// heading tracks the reference shifted by `ℓ` along its direction,
    /// `r_ℓ = r + ℓ σ(D)`, with `D ≈ ṙ` the Richardson central-chord estimate of the reference
    /// velocity over the half-width `T_w = window`,
    /// `D = (8[r(t+T_w/2) − r(t−T_w/2)] − [r(t+T_w) − r(t−T_w)])/(6T_w) = ṙ + O(T_w⁴)`
    /// (exactly `∥ ṙ` on straight stretches, turning before the reference at corners; only `r`
    /// and `ṙ` enter, so `v_d` stays continuous where the acceleration jumps), and
    /// `σ(D) = (D/|D|)(1 − e^{−|D|²/v_f²})` (no shift for a reference at rest).
    ///
    /// For Model L, `ṗ_ℓ = Rβ̇c_φ e_ψ + (−ℓβ̇s_φ − Rφ̇) n_ψ` (`e_ψ = (c_ψ, s_ψ)`,
    /// `n_ψ = (−s_ψ, c_ψ)`), so `G_ℓ = G + ℓ n_ψ [−s_φ, 0]` (still `det G_ℓ = −R² c_φ`). For a
    /// demanded `ṗ_ℓ = w_f e_ψ + w_n n_ψ` the inversion gives `β̇ = w_f/(R c_φ)` and
    ///
    /// $$\dot\phi = -\frac{\ell\, w_f}{R^2}\tan\phi - \frac{w_n}{R}:$$
    ///
    /// while the demand points forward (`w_f > 0`) the lean relaxes to
    /// `tan φ_eq = −(R/ℓ) w_n/w_f`. On a straight reference at speed `V`, heading `θ`, in scaled
    /// time `ϑ = Vt/R` with `δ = ψ − θ`, exact tracking leaves the internal dynamics
    ///
    /// $$\frac{d\delta}{d\vartheta} = -\cos\delta\tan\phi,\qquad
    ///   \frac{d\phi}{d\vartheta} = \sin\delta - \frac{\ell}{R}\cos\delta\tan\phi,$$
    ///
    /// spec §2.1.7's neutrally stable lean oscillator with the damping `ℓ/R` (damping ratio
    /// `ℓ/(2R)` at the origin); `H = cos δ cos φ` is no longer conserved but non-decreasing,
    /// `dH/dϑ = (ℓ/R) cos²δ sin²φ / cos φ`. The damping only acts forward: for `|δ| > π/2` it is
    /// negative, and `δ = ±π/2` (a demand purely sideways, as after a stop-and-turn vertex of
    /// the diamond) is invariant, with `φ → ±π/2`. Hence the demand is limited to the forward
    /// cone `|∠(χ, e_ψ)| ≤ α_max` (`max_angle`; `χ` rotated onto the nearer edge), which bounds the lean
    /// equilibrium:
    ///
    /// $$|\phi_{eq}| \le \arctan\!\Big(\frac{R}{\ell}\tan\alpha_{max}\Big)$$
    ///
    /// (60° = 1.047 rad for `ℓ = R`, `α_max = 60°`; the measured peak is 1.05 rad). A backward
    /// demand turns the robot round on a forward arc instead of reversing it. At perfect
    /// tracking (`p = r`, `ψ` along the reference) `p_ℓ = r_ℓ` and the cone is inactive, so the
    /// tracking error still converges on smooth references; at stop-and-turn corners the
    /// centre leaves the reference briefly (≤ 0.28 m on the §6 diamond).
    LeanAware {
        /// `ℓ` \[m\], > 0.
        #[cfg_attr(feature = "serde", serde(default = "lean::lookahead"))]
        lookahead: T,
        /// Half-width `T_w` \[s\] (> 0) of the central-chord estimate of the reference direction
        /// (anticipates corners by `T_w`).
        #[cfg_attr(feature = "serde", serde(default = "lean::window"))]
        window: T,
        /// Half-angle `α_max` \[rad\] of the forward cone the demand is limited to, in `(0, π/2)`.
        #[cfg_attr(feature = "serde", serde(default = "lean::max_angle"))]
        max_angle: T,
        /// `v_f` \[m/s\], > 0: below this estimated reference speed the shift shrinks to 0.
        #[cfg_attr(feature = "serde", serde(default = "lean::speed_floor"))]
        speed_floor: T,
    },
}

/// The defaults of [`TrackingPoint::lean_aware`], one function per field (also the defaults of
/// an omitted field in a serialized `lean_aware` point).
mod lean {
    use crate::math::Real;
    pub(super) fn lookahead<T: Real>() -> T {
        T::c(0.15)
    }
    pub(super) fn window<T: Real>() -> T {
        T::c(1.0)
    }
    pub(super) fn max_angle<T: Real>() -> T {
        T::c(60f64.to_radians())
    }
    pub(super) fn speed_floor<T: Real>() -> T {
        T::c(0.01)
    }
}

impl<T: Real> TrackingPoint<T> {
    /// The lean-aware point with the measured defaults (see `docs/spherical.md`):
    /// `ℓ = 0.15 m` (`ℓ = R` at the default radius: damping ratio ½, lean bound = `α_max`;
    /// larger `ℓ` damps more but lets the centre cut closer to obstacles), `T_w = 1 s`,
    /// `α_max = 60°`, `v_f = 0.01 m/s`.
    pub fn lean_aware() -> Self {
        Self::LeanAware {
            lookahead: lean::lookahead(),
            window: lean::window(),
            max_angle: lean::max_angle(),
            speed_floor: lean::speed_floor(),
        }
    }

    /// Checks `lookahead`, `window`, `speed_floor` finite and > 0, `max_angle` in `(0, π/2)`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if let Self::LeanAware { lookahead, window, max_angle, speed_floor } = *self {
            check_positive("lookahead", lookahead)?;
            check_positive("window", window)?;
            check_positive("max_angle", max_angle)?;
            if max_angle >= T::frac_pi_2() {
                return Err(Error::InvalidParameter { field: "max_angle", reason: "must be < pi/2" });
            }
            check_positive("speed_floor", speed_floor)?;
        }
        Ok(())
    }
}

/// The tracked point's error, reference velocity and input map at one `(t, q)`, with the
/// repulsive force; the common first half of both laws.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TrackFrame<T: Real> {
    /// `r_t − p_t` (unmodified).
    pub error: Vector2<T>,
    /// `ṙ_t`.
    pub rdot: Vector2<T>,
    /// `G_t = ∂ṗ_t/∂v`.
    pub map: Matrix2<T>,
    /// The repulsive force `F` on the centre (zero without avoidance).
    pub force: Vector2<T>,
}

/// Robot, tracking point and optional obstacle term: what both kinematic laws share.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tracker<T: Real> {
    pub robot: SphericalRobot<T>,
    pub point: TrackingPoint<T>,
    #[cfg(feature = "alloc")]
    pub avoidance: Option<Avoidance>,
}

impl<T: Real> Tracker<T> {
    pub fn new(robot: SphericalRobot<T>) -> Self {
        Self {
            robot,
            point: TrackingPoint::Centre,
            #[cfg(feature = "alloc")]
            avoidance: None,
        }
    }

    /// Sets the tracking point (refused for Model O, whose heading never turns).
    pub fn set_point(&mut self, point: TrackingPoint<T>) -> Result<()> {
        point.validate()?;
        if matches!(point, TrackingPoint::LeanAware { .. }) && self.robot.model() == SphericalModel::Level {
            return Err(Error::Unsupported {
                what: "lean-aware tracking point with Model O (level platform)",
            });
        }
        self.point = point;
        Ok(())
    }

    /// True when an obstacle term is attached.
    #[inline]
    pub fn has_avoidance(&self) -> bool {
        #[cfg(feature = "alloc")]
        {
            self.avoidance.is_some()
        }
        #[cfg(not(feature = "alloc"))]
        {
            false
        }
    }

    /// The repulsive force on the centre `p` at `t` (zero without avoidance).
    #[inline]
    fn force(&self, p: &Vector2<T>, t: T) -> Vector2<T> {
        #[cfg(feature = "alloc")]
        if let Some(a) = &self.avoidance {
            return a.force(p, t);
        }
        let _ = (p, t);
        Vector2::zeros()
    }

    /// Checks `q` and samples the reference at `t`, checked finite.
    #[inline]
    pub fn checked_sample(
        &self,
        t: T,
        q: &SVector<T, 5>,
        reference: &dyn Reference<T>,
    ) -> Result<RefSample<T>> {
        self.robot.check_configuration(q)?;
        let r = reference.sample(t);
        if sample_finite(&r) {
            Ok(r)
        } else {
            Err(Error::NonFinite { field: "reference" })
        }
    }

    /// Checks `q`, samples the reference and forms the tracked point's frame.
    pub fn frame(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<TrackFrame<T>> {
        let r = self.checked_sample(t, q, reference)?;
        let p = Vector2::new(q[0], q[1]);
        let force = self.force(&p, t);
        let g = self.robot.position_map(q);
        Ok(match self.point {
            TrackingPoint::Centre => TrackFrame { error: r.pos - p, rdot: r.vel, map: g, force },
            TrackingPoint::LeanAware { lookahead: l, window, speed_floor, .. } => {
                let (sp, cp) = q[2].sincos();
                let sf = q[4].sin();
                let p_l = p + Vector2::new(cp, sp) * l;
                // G_ℓ = G + ℓ n_ψ [−s_φ, 0]: only the β̇ column changes.
                let mut map = g;
                map[(0, 0)] += l * sp * sf;
                map[(1, 0)] -= l * cp * sf;
                let (d, d_rate) = chord_direction(reference, t, window);
                let (shift, shift_rate) = tangent_shift(&d, &d_rate, speed_floor);
                let r_l = r.pos + shift * l;
                let rdot_l = r.vel + shift_rate * l;
                TrackFrame { error: r_l - p_l, rdot: rdot_l, map, force }
            }
        })
    }

    /// Limits the demanded velocity `χ` of the tracked point to the forward cone
    /// `|∠(χ, e_ψ)| ≤ α_max` ([`TrackingPoint::LeanAware`]; the centre point is not limited).
    /// Outside the cone `χ` is rotated onto its nearer edge, keeping `|χ|`.
    #[inline]
    pub fn limit_demand(&self, q: &SVector<T, 5>, chi: Vector2<T>) -> Vector2<T> {
        match self.point {
            TrackingPoint::Centre => chi,
            TrackingPoint::LeanAware { max_angle, .. } => {
                let (sp, cp) = q[2].sincos();
                let (wf, wn) = (cp * chi[0] + sp * chi[1], -sp * chi[0] + cp * chi[1]);
                let norm = chi.norm();
                let (sa, ca) = max_angle.sincos();
                // Inside the cone: wf ≥ |χ| cos α_max and wf > 0.
                if wf >= norm * ca {
                    return chi;
                }
                let side = if wn >= T::zero() { T::one() } else { -T::one() };
                let (bf, bn) = (norm * ca, side * norm * sa);
                Vector2::new(cp * bf - sp * bn, sp * bf + cp * bn)
            }
        }
    }

    /// The law's output, checked finite (a reference sampled at another time, e.g. by the
    /// lean-aware chord, may be non-finite).
    #[inline]
    pub fn output(&self, velocity: Vector2<T>, force: Vector2<T>) -> Result<LawOutput<T>> {
        if all_finite(&velocity) {
            Ok(LawOutput { velocity, force })
        } else {
            Err(Error::NonFinite { field: "reference" })
        }
    }

    /// `G_t⁻¹` of a frame by the explicit 2×2 inverse (`q` was checked valid, so
    /// `|det G_t| = R²|cos φ| > 0.05 R²` for both points).
    #[inline]
    pub fn inverse_map(&self, frame: &TrackFrame<T>) -> Matrix2<T> {
        let g = frame.map;
        let det = g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)];
        Matrix2::new(g[(1, 1)], -g[(0, 1)], -g[(1, 0)], g[(0, 0)]) / det
    }
}

/// True when position, velocity and acceleration of `r` are finite (what the laws require of a
/// reference sample).
#[inline]
pub(crate) fn sample_finite<T: Real>(r: &RefSample<T>) -> bool {
    all_finite(&r.pos) && all_finite(&r.vel) && all_finite(&r.acc)
}

/// The reference direction estimate of [`TrackingPoint::LeanAware`]: the Richardson
/// combination of two central chords of half-widths `T_w/2` and `T_w`,
///
/// $$D(t) = \frac{8\,[r(t + T_w/2) - r(t - T_w/2)] - [r(t + T_w) - r(t - T_w)]}{6\,T_w}
///   = \dot r(t) + O(T_w^4),$$
///
/// and its rate `Ḋ` (the same combination of `ṙ`). On straight stretches `D ∥ ṙ` exactly; near a
/// corner `D` turns before the reference does (by up to `T_w`). Only `r` and `ṙ` enter, so `D`
/// is C¹ wherever `ṙ` is continuous (the diamond's acceleration jumps do not reach `v_d`).
#[inline]
fn chord_direction<T: Real>(reference: &dyn Reference<T>, t: T, window: T) -> (Vector2<T>, Vector2<T>) {
    let half = window * T::c(0.5);
    let (a, b) = (reference.sample(t + half), reference.sample(t - half));
    let (c, d) = (reference.sample(t + window), reference.sample(t - window));
    let scale = T::one() / (T::c(6.0) * window);
    let eight = T::c(8.0);
    let dir = ((a.pos - b.pos) * eight - (c.pos - d.pos)) * scale;
    let rate = ((a.vel - b.vel) * eight - (c.vel - d.vel)) * scale;
    (dir, rate)
}

/// The unit shift of [`TrackingPoint::LeanAware`] along a direction estimate `d` (a velocity)
/// and its time derivative from `ḋ`: `σ(d) = (d/|d|)(1 − e^{−|d|²/v_f²})`, `σ̇ = Dσ(d) ḋ`.
/// `σ → d/|d|` above a few `v_f` (bias `e^{−(|d|/v_f)²}`), and `σ ≈ d|d|/v_f²` near rest, so
/// `Dσ(0) = 0`: a reference at rest gets no shift, and the shift stays C¹.
#[inline]
fn tangent_shift<T: Real>(rdot: &Vector2<T>, rddot: &Vector2<T>, speed_floor: T) -> (Vector2<T>, Vector2<T>) {
    let s2 = rdot.norm_squared();
    let inv_v2 = T::one() / (speed_floor * speed_floor);
    let x = s2 * inv_v2;
    // σ = ṙ g(s), g(s) = (1 − e^{−s²/v²})/s; Dσ a = g a + s g'(s) t̂ (t̂·a) = g a + k ṙ (ṙ·a)
    // with k = g'(s)/s. Near rest use the series g ≈ (s/v²)(1 − x/2), k ≈ (1/v²)(1 − 3x/2)/s.
    let (g, k) = if x < T::c(1e-4) {
        let s = s2.sqrt();
        let half = T::c(0.5);
        let g = s * inv_v2 * (T::one() - half * x);
        // k·s = (1/v²)(1 − 3x/2) + O(x²); k = that / s (s > 0), and k ṙ(ṙ·a) → 0 as s → 0.
        let ks = inv_v2 * (T::one() - T::c(1.5) * x);
        (g, if s > T::zero() { ks / s } else { T::zero() })
    } else {
        let s = s2.sqrt();
        let ex = (-x).exp();
        let one_minus = -(-x).exp_m1();
        let g = one_minus / s;
        // g'(s) = [2x e^{−x} − (1 − e^{−x})]/s², k = g'(s)/s.
        let k = (T::c(2.0) * x * ex - one_minus) / (s2 * s);
        (g, k)
    };
    let shift = rdot * g;
    let rate = rddot * g + rdot * (k * rdot.dot(rddot));
    (shift, rate)
}

/// The command of a kinematic law for the velocity-driven plant (no input bounds: status Ok;
/// the law's output is already checked finite).
#[inline]
fn kinematic_command<T: Real>(out: &LawOutput<T>) -> Result<Command<T, 2>> {
    Ok(Command { u: out.velocity, status: ControlStatus::Ok })
}

/// Either kinematic law, as one type (dispatch once per call in the simulator and bindings).
#[derive(Debug, Clone, PartialEq)]
pub enum SphericalLaw<T: Real> {
    /// See [`TaylorPredictive`].
    Taylor(TaylorPredictive<T>),
    /// See [`SphericalFl`].
    Fl(SphericalFl<T>),
}

impl<T: Real> From<TaylorPredictive<T>> for SphericalLaw<T> {
    fn from(l: TaylorPredictive<T>) -> Self {
        Self::Taylor(l)
    }
}

impl<T: Real> From<SphericalFl<T>> for SphericalLaw<T> {
    fn from(l: SphericalFl<T>) -> Self {
        Self::Fl(l)
    }
}

impl<T: Real> KinematicLaw<T> for SphericalLaw<T> {
    #[inline]
    fn evaluate(&self, t: T, q: &SVector<T, 5>, reference: &dyn Reference<T>) -> Result<LawOutput<T>> {
        match self {
            Self::Taylor(l) => l.evaluate(t, q, reference),
            Self::Fl(l) => l.evaluate(t, q, reference),
        }
    }

    fn robot(&self) -> &SphericalRobot<T> {
        match self {
            Self::Taylor(l) => l.robot(),
            Self::Fl(l) => l.robot(),
        }
    }

    #[inline]
    fn level_law(&self) -> Option<LevelLaw<T>> {
        match self {
            Self::Taylor(l) => l.level_law(),
            Self::Fl(l) => l.level_law(),
        }
    }
}

impl<T: Real> Controller<T, 5, 2> for SphericalLaw<T> {
    fn control(&mut self, ctx: &Context<'_, T, 5>) -> Result<Command<T, 2>> {
        match self {
            Self::Taylor(l) => l.control(ctx),
            Self::Fl(l) => l.control(ctx),
        }
    }

    fn mode(&self) -> u8 {
        match self {
            Self::Taylor(l) => Controller::mode(l),
            Self::Fl(l) => Controller::mode(l),
        }
    }

    fn is_memoryless(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::RefSample;

    /// `r(t) = a t⁴ + b t³ + c t` per axis: the Richardson chord is exact up to degree 4.
    struct Quartic;
    impl Reference<f64> for Quartic {
        fn sample(&self, t: f64) -> RefSample<f64> {
            let pos = Vector2::new(0.3 * t.powi(4) - t.powi(3) + 2.0 * t, -0.2 * t.powi(4) + 0.5 * t);
            let vel = Vector2::new(1.2 * t.powi(3) - 3.0 * t * t + 2.0, -0.8 * t.powi(3) + 0.5);
            let acc = Vector2::new(3.6 * t * t - 6.0 * t, -2.4 * t * t);
            RefSample { pos, vel, acc }
        }
    }

    #[test]
    fn chord_direction_is_exact_for_quartics_and_its_rate_is_its_derivative() {
        for t in [-1.0, 0.0, 0.4, 1.7] {
            for w in [0.1, 0.5, 1.0] {
                let (d, rate) = chord_direction(&Quartic, t, w);
                let s = Quartic.sample(t);
                assert!((d - s.vel).norm() < 1e-12 * (1.0 + s.vel.norm()), "t={t}, w={w}: {d} vs {}", s.vel);
                // D(t) = ṙ(t) exactly, so Ḋ = r̈.
                assert!((rate - s.acc).norm() < 1e-11 * (1.0 + s.acc.norm()));
            }
        }
    }

    #[test]
    fn tangent_shift_rate_is_the_time_derivative() {
        // A direction estimate d(t) passing through rest (|d| → 0 at t = 0) and speeds ≫ v_f.
        let d = |t: f64| Vector2::new(0.02 * t + 0.3 * t * t, -0.01 * t + 0.05 * t.powi(3));
        let dd = |t: f64| Vector2::new(0.02 + 0.6 * t, -0.01 + 0.15 * t * t);
        let vf = 0.01;
        for t in [-2.0, -0.3, -1e-3, -1e-5, 0.0, 2e-6, 0.05, 0.4, 3.0] {
            let (s, rate) = tangent_shift(&d(t), &dd(t), vf);
            let h = 1e-7;
            let fd = (tangent_shift(&d(t + h), &dd(t + h), vf).0
                - tangent_shift(&d(t - h), &dd(t - h), vf).0)
                / (2.0 * h);
            assert!((rate - fd).norm() < 1e-5 * (1.0 + fd.norm()), "t={t}: {rate} vs {fd}");
            assert!(s.norm() <= 1.0);
            if d(t).norm() > 5.0 * vf {
                assert!((s - d(t).normalize()).norm() < 1e-10, "t={t}");
            }
        }
        let (s, rate) = tangent_shift(&Vector2::zeros(), &Vector2::new(1.0, 2.0), vf);
        assert_eq!((s, rate), (Vector2::zeros(), Vector2::zeros()));
    }

    /// The Taylor law through its general path only (frame, inverse or normal equations).
    #[derive(Clone)]
    struct General(TaylorPredictive<f64>);
    impl KinematicLaw<f64> for General {
        fn evaluate(&self, t: f64, q: &SVector<f64, 5>, r: &dyn Reference<f64>) -> Result<LawOutput<f64>> {
            self.0.evaluate_general(t, q, r)
        }
        fn robot(&self) -> &SphericalRobot<f64> {
            self.0.robot()
        }
    }

    /// Model O's settled law, cascade and RK4 ([`LevelLaw`], [`LevelCascade`],
    /// `SphericalDynamic::level_rk4_lanes`) give the general paths' bits, on one robot and on
    /// every lane, for several platform headings, input weights, gains and states (zeros of
    /// both signs, large values, non-finite ones: the errors must be the general path's too).
    #[test]
    fn level_forms_equal_the_general_paths_bit_for_bit() {
        use crate::control::{TorqueCascade, TorqueSettings};
        use crate::integrate::rk4;
        use crate::math::F64Lanes;
        use crate::models::{Dynamics, SphericalDynamic, SphericalParams};
        use crate::reference::Spiral;

        let reference = Spiral::new(1.0, 0.15, 0.2, [0.3, -0.1]).unwrap();
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 4.0
        };
        let specials = [0.0, -0.0, 1e300, -1e-300, f64::INFINITY, f64::NAN];
        let mut checked = 0;
        for psi0 in [0.0, 0.7, -2.9, core::f64::consts::FRAC_PI_2] {
            let params = SphericalParams { platform_heading: psi0, ..SphericalParams::default() };
            let robot = SphericalRobot::new(SphericalModel::Level, params).unwrap();
            let plant = SphericalDynamic::new(robot);
            for (h, w, gains) in [(0.4, 0.0, [10.0, 10.0]), (0.5, 0.0, [10.0, 10.0]), (0.5, 2e-3, [3.0, 7.5])]
            {
                let law =
                    TaylorPredictive::new(robot, TaylorSettings { horizon: h, control_weight: w }).unwrap();
                let settings = TorqueSettings { gains, ..TorqueSettings::default() };
                let fast = TorqueCascade::new(law.clone(), settings).unwrap();
                let general = TorqueCascade::new(General(law.clone()), settings).unwrap();
                let level = *fast.level().unwrap();
                assert!(general.level().is_none());
                for i in 0..3000 {
                    let mut z = SVector::<f64, 7>::from_fn(|_, _| next());
                    if i % 7 == 0 {
                        z[i / 7 % 7] = specials[i / 49 % specials.len()];
                    }
                    let t = next().abs() * 10.0;
                    let q = SphericalDynamic::split(&z).0;
                    // The law, the motion and the torque: same Ok bits or the same error.
                    match (law.evaluate(t, &q, &reference), law.evaluate_general(t, &q, &reference)) {
                        (Ok(a), Ok(b)) => {
                            assert_eq!(a.velocity.map(f64::to_bits), b.velocity.map(f64::to_bits))
                        }
                        (Err(a), Err(b)) => assert_eq!(a, b),
                        (a, b) => panic!("law at {z}: {a:?} vs {b:?}"),
                    }
                    let (a, b) = (fast.torque(t, &z, &reference), general.torque(t, &z, &reference));
                    match (&a, &b) {
                        (Ok(_), Ok(_)) | (Err(_), Err(_)) => {}
                        _ => panic!("torque at {z}: {a:?} vs {b:?}"),
                    }
                    if let (Err(a), Err(b)) = (&a, &b) {
                        assert_eq!(a, b);
                    }
                    if let (Ok(a), Ok(b)) = (&a, &b) {
                        let bits = |r: &CascadeRecord<f64>| {
                            (r.torque.map(f64::to_bits), r.desired_acceleration.map(f64::to_bits))
                        };
                        assert_eq!(bits(a), bits(b));
                        checked += 1;
                        // Eight lanes of the same state give the scalar bits.
                        let r = [0.0, 1.0, -1.0].map(|d| reference.sample(t + d * settings.fd_step));
                        let lanes: [F64Lanes<8>; 7] = core::array::from_fn(|j| F64Lanes([z[j]; 8]));
                        let ql = [lanes[0], lanes[1], lanes[2], lanes[3], lanes[4]];
                        let m = level.motion_lanes(ql, [lanes[5], lanes[6]], [&r[0], &r[1], &r[2]]);
                        let tau = level.torque_lanes(&m, [lanes[5], lanes[6]]);
                        assert!(tau
                            .iter()
                            .zip(a.torque.iter())
                            .all(|(l, s)| l.0.iter().all(|x| x.to_bits() == s.to_bits())));
                    }
                    // Model O's RK4 equals the generic RK4.
                    let u = Vector2::new(next(), next());
                    let (fast_z, gen_z) = (plant.rk4_step(t, &z, &u, 5e-3), rk4(&plant, t, &z, &u, 5e-3));
                    assert_eq!(fast_z.map(f64::to_bits), gen_z.map(f64::to_bits), "rk4 at {z}");
                }
            }
        }
        assert!(checked > 30_000, "{checked}");
    }
}
