//! The spherical robot in scenario files (spec `spherical.md`): `model = "spherical"` plants
//! and the `taylor_predictive` / `spherical_fl` laws, each with the obstacle term of §5 and,
//! on the torque plant, the Lyapunov torque layer of §4 (`docs/scenarios.md`).

use std::sync::Arc;

use nonholo::control::{
    Avoidance, ObstacleFeedback, SphericalFl, SphericalFlSettings, SphericalLaw, TaylorPredictive,
    TaylorSettings, TorqueCascade, TorqueSettings, TrackingPoint,
};
use nonholo::models::{
    SphericalDynamic, SphericalKinematic, SphericalModel, SphericalParams, SphericalRobot,
};
use nonholo::obstacles::ObstacleField;
use nonholo::potential::TanhRepulsion;
use serde::Deserialize;

use crate::scenario::error::ScenarioError;

/// Parameters of `model = "spherical"`; defaults: [`SphericalParams::default`] (spec §9),
/// `variant = "level"`, `inputs = "torque"`, no torque clamp.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SphericalSpec {
    /// `"level"` (Model O, §2.2, default) or `"lean"` (Model L, §2.1).
    pub variant: VariantSpec,
    /// `"torque"` (the dynamic plant, inputs `[τ_β, τ_φ]`, state `[x, y, ψ, β, φ, β̇, φ̇]`;
    /// default) or `"velocity"` (the kinematic plant, inputs `[β̇, φ̇]`, state `[x, y, ψ, β, φ]`).
    pub inputs: InputsSpec,
    /// Shell radius `R` \[m\]. Default 0.15.
    pub radius: f64,
    /// Shell mass `m_s` \[kg\]. Default 1.0.
    pub shell_mass: f64,
    /// Shell inertia `I_s` \[kg·m²\]. Default 0.014.
    pub shell_inertia: f64,
    /// Pendulum mass `m_p` \[kg\]. Default 1.0.
    pub pendulum_mass: f64,
    /// Pendulum offset `l` \[m\] (Model L). Default 0.05.
    pub pendulum_offset: f64,
    /// Frame inertia `I_f` \[kg·m²\] (Model L). Default 0.002.
    pub frame_inertia: f64,
    /// Gravity \[m/s²\]. Default 9.81.
    pub gravity: f64,
    /// Platform heading `ψ₀` of Model O \[rad\]. Default 0.
    pub platform_heading: f64,
    /// Torque clamp `|τ_j| ≤ tau_max` \[N·m\] of the torque plant (> 0; `inf` = off, the default).
    pub tau_max: f64,
}

impl Default for SphericalSpec {
    fn default() -> Self {
        let p = SphericalParams::<f64>::default();
        Self {
            variant: VariantSpec::Level,
            inputs: InputsSpec::Torque,
            radius: p.radius,
            shell_mass: p.shell_mass,
            shell_inertia: p.shell_inertia,
            pendulum_mass: p.pendulum_mass,
            pendulum_offset: p.pendulum_offset,
            frame_inertia: p.frame_inertia,
            gravity: p.gravity,
            platform_heading: p.platform_heading,
            tau_max: f64::INFINITY,
        }
    }
}

/// `variant` of a spherical plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariantSpec {
    /// [`SphericalModel::Level`] (Model O).
    #[default]
    Level,
    /// [`SphericalModel::Lean`] (Model L).
    Lean,
}

/// `inputs` of a spherical plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputsSpec {
    /// Motor torques: [`SphericalDynamic`].
    #[default]
    Torque,
    /// Rolling rates: [`SphericalKinematic`].
    Velocity,
}

/// A built spherical plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SphericalPlant {
    /// Velocity inputs.
    Kinematic(SphericalKinematic<f64>),
    /// Torque inputs.
    Dynamic(SphericalDynamic<f64>),
}

impl SphericalSpec {
    /// State component names of the plant, in the order of a row of `initial.states`.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self.inputs {
            InputsSpec::Torque => &["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"],
            InputsSpec::Velocity => &["x", "y", "psi", "beta", "phi"],
        }
    }

    /// The robot model (also the controllers' internal model).
    ///
    /// # Errors
    /// [`ScenarioError::Core`] at `plant` for a parameter the core refuses.
    pub fn robot(&self) -> Result<SphericalRobot<f64>, ScenarioError> {
        let model = match self.variant {
            VariantSpec::Level => SphericalModel::Level,
            VariantSpec::Lean => SphericalModel::Lean,
        };
        let params = SphericalParams {
            radius: self.radius,
            shell_mass: self.shell_mass,
            shell_inertia: self.shell_inertia,
            pendulum_mass: self.pendulum_mass,
            pendulum_offset: self.pendulum_offset,
            frame_inertia: self.frame_inertia,
            gravity: self.gravity,
            platform_heading: self.platform_heading,
        };
        SphericalRobot::new(model, params).map_err(ScenarioError::core("plant"))
    }

    /// The plant.
    ///
    /// # Errors
    /// As [`SphericalSpec::robot`], and `plant.tau_max` unless > 0.
    pub fn build(&self) -> Result<SphericalPlant, ScenarioError> {
        let robot = self.robot()?;
        Ok(match self.inputs {
            InputsSpec::Velocity => SphericalPlant::Kinematic(SphericalKinematic::new(robot)),
            InputsSpec::Torque => SphericalPlant::Dynamic(
                SphericalDynamic::new(robot)
                    .with_tau_max(self.tau_max)
                    .map_err(ScenarioError::core("plant"))?,
            ),
        })
    }
}

/// `repulsion = { eta, sigma }`: the bounded tanh field of spec §5 (Eq. 35).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RepulsionSpec {
    /// Gain `η` \[m\]. Default 4.0.
    pub eta: f64,
    /// Steepness `σ` \[1/m\]. Default 2.0.
    pub sigma: f64,
}

impl Default for RepulsionSpec {
    fn default() -> Self {
        let d = TanhRepulsion::<f64>::default();
        Self { eta: d.eta, sigma: d.sigma }
    }
}

/// `tracking_point`: which point of the robot tracks the reference.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrackingPointSpec {
    /// `{ kind = "centre" }`: the shell's centre (the paper's laws; default).
    #[default]
    Centre,
    /// `{ kind = "lean_aware", lookahead, window, max_angle, speed_floor }`: a point ahead along
    /// the heading ([`TrackingPoint::LeanAware`], the Model L fix of `docs/spherical.md`); an
    /// omitted field takes the default of [`TrackingPoint::lean_aware`].
    LeanAware {
        /// `ℓ` \[m\].
        lookahead: Option<f64>,
        /// `T_w` \[s\].
        window: Option<f64>,
        /// `α_max` \[rad\].
        max_angle: Option<f64>,
        /// `v_f` \[m/s\].
        speed_floor: Option<f64>,
    },
}

impl TrackingPointSpec {
    fn build(self) -> TrackingPoint<f64> {
        match (self, TrackingPoint::<f64>::lean_aware()) {
            (
                Self::LeanAware { lookahead, window, max_angle, speed_floor },
                TrackingPoint::LeanAware { lookahead: l, window: w, max_angle: a, speed_floor: v },
            ) => TrackingPoint::LeanAware {
                lookahead: lookahead.unwrap_or(l),
                window: window.unwrap_or(w),
                max_angle: max_angle.unwrap_or(a),
                speed_floor: speed_floor.unwrap_or(v),
            },
            _ => TrackingPoint::Centre,
        }
    }
}

/// `torque = { gains, fd_step }`: the Lyapunov torque layer of spec §4 (torque plant only).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TorqueSpec {
    /// Gains `K = diag(k_β, k_φ)` \[1/s\] (> 0). Default `[10, 10]`.
    pub gains: [f64; 2],
    /// Step of the central differences for `v̇_d` (> 0). Default 1e-6.
    pub fd_step: f64,
}

impl Default for TorqueSpec {
    fn default() -> Self {
        let t = TorqueSettings::<f64>::default();
        Self { gains: t.gains, fd_step: t.fd_step }
    }
}

/// Parameters of `kind = "taylor_predictive"` (spec §3.1, the paper's "MPC").
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaylorSpec {
    /// Horizon `h` \[s\] (> 0). Default 0.5.
    pub horizon: f64,
    /// Input weight `w_u` (≥ 0). Default 0.
    pub control_weight: f64,
    /// Add the repulsive field of the scenario's obstacles to the error (§5). Default `true`
    /// (no effect without obstacles).
    pub avoid_obstacles: bool,
    /// The field's parameters.
    pub repulsion: RepulsionSpec,
    /// The tracked point. Default the centre.
    pub tracking_point: TrackingPointSpec,
    /// The torque layer (torque plant only).
    pub torque: TorqueSpec,
}

impl Default for TaylorSpec {
    fn default() -> Self {
        let d = TaylorSettings::<f64>::default();
        Self {
            horizon: d.horizon,
            control_weight: d.control_weight,
            avoid_obstacles: true,
            repulsion: RepulsionSpec::default(),
            tracking_point: TrackingPointSpec::default(),
            torque: TorqueSpec::default(),
        }
    }
}

/// Parameters of `kind = "spherical_fl"` (spec §3.2, the paper's "FLC").
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SphericalFlSpec {
    /// Gains `[k₁, k₂]` \[1/s\] (> 0). Default `[2, 2]`.
    pub gains: [f64; 2],
    /// `"tanh"` (Eq. 47, default) or `"linear"`.
    pub obstacle_feedback: FeedbackSpec,
    /// As [`TaylorSpec::avoid_obstacles`].
    pub avoid_obstacles: bool,
    /// The field's parameters.
    pub repulsion: RepulsionSpec,
    /// The tracked point. Default the centre.
    pub tracking_point: TrackingPointSpec,
    /// The torque layer (torque plant only).
    pub torque: TorqueSpec,
}

impl Default for SphericalFlSpec {
    fn default() -> Self {
        Self {
            gains: SphericalFlSettings::<f64>::default().gains,
            obstacle_feedback: FeedbackSpec::Tanh,
            avoid_obstacles: true,
            repulsion: RepulsionSpec::default(),
            tracking_point: TrackingPointSpec::default(),
            torque: TorqueSpec::default(),
        }
    }
}

/// `obstacle_feedback` of `spherical_fl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedbackSpec {
    /// [`ObstacleFeedback::Tanh`].
    #[default]
    Tanh,
    /// [`ObstacleFeedback::Linear`].
    Linear,
}

/// A built spherical controller: the kinematic law alone, or inside the torque cascade.
// The cascade carries its Model O constants (`LevelCascade`); the enum is built once per
// scenario run, so its size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum SphericalController {
    /// For the velocity-input plant.
    Kinematic(SphericalLaw<f64>),
    /// For the torque plant.
    Torque(TorqueCascade<SphericalLaw<f64>>),
}

/// The obstacles a law sees and the robot's disc radius.
pub(crate) struct LawContext<'a> {
    pub(crate) robot: SphericalRobot<f64>,
    pub(crate) field: &'a Arc<ObstacleField>,
    pub(crate) robot_radius: f64,
    pub(crate) torque: bool,
}

/// Wraps `law` with the obstacle term and the tracking point, then (torque plant) the torque
/// layer: the one assembly both laws share.
fn finish(
    law: SphericalLaw<f64>,
    (avoid, repulsion, point, torque): (bool, RepulsionSpec, TrackingPointSpec, TorqueSpec),
    cx: &LawContext<'_>,
    path: &str,
) -> Result<SphericalController, ScenarioError> {
    let avoidance = if avoid && !cx.field.is_empty() {
        let rep = TanhRepulsion { eta: repulsion.eta, sigma: repulsion.sigma };
        Some(
            Avoidance::new(cx.field.clone(), cx.robot_radius)
                .and_then(|a| a.with_repulsion(rep))
                .map_err(ScenarioError::core(&format!("{path}.repulsion")))?,
        )
    } else {
        None
    };
    let point_err = format!("{path}.tracking_point");
    let point = point.build();
    let law = match law {
        SphericalLaw::Taylor(l) => {
            let l = l.with_tracking_point(point).map_err(ScenarioError::core(&point_err))?;
            SphericalLaw::Taylor(match avoidance {
                Some(a) => l.with_avoidance(a),
                None => l,
            })
        }
        SphericalLaw::Fl(l) => {
            let l = l.with_tracking_point(point).map_err(ScenarioError::core(&point_err))?;
            SphericalLaw::Fl(match avoidance {
                Some(a) => l.with_avoidance(a),
                None => l,
            })
        }
    };
    if !cx.torque {
        return Ok(SphericalController::Kinematic(law));
    }
    let settings =
        TorqueSettings { gains: torque.gains, fd_step: torque.fd_step, ..TorqueSettings::default() };
    let cascade =
        TorqueCascade::new(law, settings).map_err(ScenarioError::core(&format!("{path}.torque")))?;
    Ok(SphericalController::Torque(cascade))
}

impl TaylorSpec {
    /// The law for the scenario's robot.
    pub(crate) fn build(
        &self,
        cx: &LawContext<'_>,
        path: &str,
    ) -> Result<SphericalController, ScenarioError> {
        let settings = TaylorSettings { horizon: self.horizon, control_weight: self.control_weight };
        let law = TaylorPredictive::new(cx.robot, settings).map_err(ScenarioError::core(path))?;
        finish(
            SphericalLaw::Taylor(law),
            (self.avoid_obstacles, self.repulsion, self.tracking_point, self.torque),
            cx,
            path,
        )
    }
}

impl SphericalFlSpec {
    /// The law for the scenario's robot.
    pub(crate) fn build(
        &self,
        cx: &LawContext<'_>,
        path: &str,
    ) -> Result<SphericalController, ScenarioError> {
        let obstacle_feedback = match self.obstacle_feedback {
            FeedbackSpec::Tanh => ObstacleFeedback::Tanh,
            FeedbackSpec::Linear => ObstacleFeedback::Linear,
        };
        let settings = SphericalFlSettings { gains: self.gains, obstacle_feedback };
        let law = SphericalFl::new(cx.robot, settings).map_err(ScenarioError::core(path))?;
        finish(
            SphericalLaw::Fl(law),
            (self.avoid_obstacles, self.repulsion, self.tracking_point, self.torque),
            cx,
            path,
        )
    }
}
