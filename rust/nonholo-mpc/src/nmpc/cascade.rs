//! The spherical robot's NMPC through the Lyapunov torque layer: [`NmpcCascade`]
//! (`docs/nmpc.md`, "The spherical robot").

use super::{Nmpc, NmpcSettings};
use crate::linalg::Vector2;
use nonholo::control::{CascadeRecord, Command, Context, ControlStatus, Controller, TorqueSettings};
use nonholo::error::{Error, Result};
use nonholo::math::{all_finite, clamp};
use nonholo::models::{SphericalDynamic, SphericalKinematic, SphericalRobot};

/// The NMPC of the spherical robot's kinematics `q̇ = S(q) v` driving the torque plant
/// ([`SphericalDynamic`]) through the kinetic law of spec `spherical.md` §4 (Eq. 31):
///
/// $$v_d = u_0,\qquad \dot v_d = \frac{u_1 - u_0}{\Delta t},\qquad
///   \tau = \bar M(q)\big(\dot v_d + K (v_d - v)\big) + \bar n(q, v),$$
///
/// where `u_0, u_1` are the first two inputs of the plan the NMPC computes from the measured
/// configuration `q` at every call (the plan's own rate replaces the central differences the
/// [`nonholo::control::TorqueCascade`] takes of a pure law: an NMPC is not a function of
/// `(t, q)` alone, and re-solving it at `t ± ε` would cost two solves and disturb its warm
/// start). `TorqueSettings::fd_step` is unused. With the exact model `ė_v = −K e_v`, as for the
/// paper's laws. A clamp `|τ_j| ≤ tau_max` reports [`ControlStatus::Saturated`]; otherwise the
/// status is the NMPC's ([`super::NmpcStatus::control_status`]).
#[derive(Debug)]
pub struct NmpcCascade {
    nmpc: Nmpc<SphericalKinematic<f64>, 5, 2>,
    robot: SphericalRobot<f64>,
    settings: TorqueSettings<f64>,
    last: CascadeRecord<f64>,
}

impl NmpcCascade {
    /// The cascade of an NMPC on `law_robot`'s kinematics with `nmpc` settings; the torque
    /// layer uses `torque_robot`'s `M̄`, `n̄` (pass the same robot for the exact model).
    ///
    /// # Errors
    /// [`TorqueSettings::validate`]'s, [`Nmpc::new`]'s.
    pub fn new(
        law_robot: SphericalRobot<f64>,
        nmpc: NmpcSettings,
        torque_robot: SphericalRobot<f64>,
        settings: TorqueSettings<f64>,
    ) -> Result<Self> {
        settings.validate()?;
        let nmpc = Nmpc::new(SphericalKinematic::new(law_robot), nmpc)?;
        Ok(Self { nmpc, robot: torque_robot, settings, last: CascadeRecord::default() })
    }

    /// The NMPC (its plan, settings, last outcome).
    pub fn nmpc(&self) -> &Nmpc<SphericalKinematic<f64>, 5, 2> {
        &self.nmpc
    }

    /// The torque layer's settings.
    pub fn settings(&self) -> &TorqueSettings<f64> {
        &self.settings
    }

    /// The record of the last [`Controller::control`] call (`force` is zero: the obstacles
    /// are constraints of the NMPC, not a field).
    pub fn last_record(&self) -> &CascadeRecord<f64> {
        &self.last
    }
}

impl Controller<f64, 7, 2> for NmpcCascade {
    /// The torque for state `z = [q, v]`: one NMPC step from `q`, then Eq. 31 on its plan.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite state, [`Error::Singular`] when the torque
    /// layer's robot leaves its valid domain (Model L): the simulator halts the run, as for
    /// the paper's cascade.
    fn control(&mut self, ctx: &Context<'_, f64, 7>) -> Result<Command<f64, 2>> {
        if !all_finite(ctx.x) {
            return Err(Error::NonFinite { field: "state" });
        }
        let (q, v) = SphericalDynamic::split(ctx.x);
        self.robot.check_configuration(&q)?;
        let vd = self.nmpc.step(ctx.t, &q, ctx.reference, ctx.obstacles);
        let (_, us) = self.nmpc.plan();
        let rate = match us {
            [u0, u1, ..] => (u1 - u0) / self.nmpc.settings().dt,
            _ => Vector2::zeros(),
        };
        let m = self.robot.reduced_mass_diagonal(&q);
        let n = self.robot.reduced_bias(&q, &v);
        let [kb, kf] = self.settings.gains;
        let e = vd - v;
        let torque = Vector2::new(m[0] * (rate[0] + kb * e[0]) + n[0], m[1] * (rate[1] + kf * e[1]) + n[1]);
        if !all_finite(&torque) {
            return Err(Error::NonFinite { field: "torque" });
        }
        let lim = self.settings.tau_max;
        let (a, ca) = clamp(torque[0], -lim, lim);
        let (b, cb) = clamp(torque[1], -lim, lim);
        self.last = CascadeRecord {
            desired_velocity: vd,
            desired_acceleration: rate,
            force: Vector2::zeros(),
            torque,
            lyapunov: 0.5 * e.norm_squared(),
        };
        let info = self.nmpc.info();
        let status =
            if ca || cb { ControlStatus::Saturated } else { info.status.control_status(info.qp_status) };
        Ok(Command { u: Vector2::new(a, b), status })
    }

    fn reset(&mut self) {
        self.nmpc.clear();
        self.last = CascadeRecord::default();
    }

    /// The NMPC's mode ([`super::MODE_PLAN`], [`super::MODE_FALLBACK`]).
    fn mode(&self) -> u8 {
        self.nmpc.mode
    }
}
