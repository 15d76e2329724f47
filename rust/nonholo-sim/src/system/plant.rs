//! Plants as data ([`PlantSpec`], the `[plant]` table, tagged by `model`) and as the closed
//! sets the engine runs ([`PlanarPlant`], [`SphericalPlant`], [`BuiltPlant`]).

use nonholo::error::Result;
use nonholo::math::{Lane, SMatrix, Vector2, Vector3};
use nonholo::models::{
    DiffDrive, Dynamics, Linearize, ModelInfo, SaturateLanes, SphericalDynamic, SphericalKinematic,
    SphericalModel, SphericalParams, SphericalRobot, Unicycle, UnicycleBounds,
};
use serde::{Deserialize, Serialize};

/// The simulated robot (`[plant]`), tagged by `model`. The controllers' internal model is the
/// plant unless a controller names its own (`model` / `robot`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum PlantSpec {
    /// `model = "unicycle"`: [`Unicycle`] kinematics with box bounds `v_min`, `v_max`,
    /// `omega_max` (default unbounded, TOML `inf`).
    Unicycle(UnicycleBounds<f64>),
    /// `model = "diffdrive"`: [`DiffDrive`], a unicycle driven by two wheel speeds
    /// (`wheel_radius`, `half_width`, `wheel_speed_max`; defaults of spec `formation.md` §2).
    #[serde(rename = "diffdrive")]
    DiffDrive(DiffDrive<f64>),
    /// `model = "spherical"`: the pendulum-driven spherical robot (spec `spherical.md` §2),
    /// torque or velocity inputs.
    Spherical(SphericalSpec),
}

/// The spherical robot's model and parameters (a law's internal model, `robot = { … }`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct SphericalRobotSpec {
    /// `"level"` (Model O, §2.2, default) or `"lean"` (Model L, §2.1).
    pub variant: SphericalModel,
    /// The parameters of spec §9 (`radius`, `shell_mass`, `shell_inertia`, `pendulum_mass`,
    /// `pendulum_offset`, `frame_inertia`, `gravity`, `platform_heading`).
    #[serde(flatten)]
    pub params: SphericalParams<f64>,
}

impl SphericalRobotSpec {
    /// The robot.
    ///
    /// # Errors
    /// A parameter the core refuses, naming it.
    pub fn build(&self) -> Result<SphericalRobot<f64>> {
        SphericalRobot::new(self.variant, self.params)
    }

    /// The spec of `robot`.
    pub fn of(robot: &SphericalRobot<f64>) -> Self {
        Self { variant: robot.model(), params: *robot.params() }
    }
}

/// Parameters of `model = "spherical"`: the robot, its inputs and the torque clamp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SphericalSpec {
    /// The model and its parameters (flat: `variant`, `radius`, …).
    #[serde(flatten)]
    pub robot: SphericalRobotSpec,
    /// `"torque"` (the dynamic plant, inputs `[τ_β, τ_φ]`, state `[x, y, ψ, β, φ, β̇, φ̇]`;
    /// default) or `"velocity"` (the kinematic plant, inputs `[β̇, φ̇]`, state `[x, y, ψ, β, φ]`).
    pub inputs: SphericalInputs,
    /// Torque clamp `|τ_j| ≤ tau_max` \[N·m\] of the torque plant (> 0; `inf` = off, the
    /// default).
    pub tau_max: f64,
}

impl Default for SphericalSpec {
    fn default() -> Self {
        Self { robot: SphericalRobotSpec::default(), inputs: SphericalInputs::Torque, tau_max: f64::INFINITY }
    }
}

/// `inputs` of a spherical plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SphericalInputs {
    /// Motor torques: [`SphericalDynamic`].
    #[default]
    Torque,
    /// Rolling rates: [`SphericalKinematic`].
    Velocity,
}

/// A planar robot with state `[x, y, θ]` and input `[v, ω]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanarPlant {
    /// [`Unicycle`].
    Unicycle(Unicycle<f64>),
    /// [`DiffDrive`].
    DiffDrive(DiffDrive<f64>),
}

/// A spherical plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SphericalPlant {
    /// Velocity inputs.
    Kinematic(SphericalKinematic<f64>),
    /// Torque inputs.
    Dynamic(SphericalDynamic<f64>),
}

impl SphericalPlant {
    /// The robot.
    pub fn robot(&self) -> &SphericalRobot<f64> {
        match self {
            Self::Kinematic(p) => &p.robot,
            Self::Dynamic(p) => p.robot(),
        }
    }
}

/// A built `[plant]`, by family (the families have different state and input sizes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BuiltPlant {
    /// A unicycle or differential drive.
    Planar(PlanarPlant),
    /// The spherical robot.
    Spherical(SphericalPlant),
}

impl PlantSpec {
    /// The `model` tag.
    pub fn model(&self) -> &'static str {
        match self {
            Self::Unicycle(_) => "unicycle",
            Self::DiffDrive(_) => "diffdrive",
            Self::Spherical(_) => "spherical",
        }
    }

    /// The core plant.
    ///
    /// # Errors
    /// A parameter the core refuses, naming it.
    pub fn build(&self) -> Result<BuiltPlant> {
        Ok(match *self {
            Self::Unicycle(b) => BuiltPlant::Planar(PlanarPlant::Unicycle(Unicycle::new(b)?)),
            Self::DiffDrive(d) => BuiltPlant::Planar(PlanarPlant::DiffDrive(DiffDrive::new(
                d.wheel_radius,
                d.half_width,
                d.wheel_speed_max,
            )?)),
            Self::Spherical(s) => {
                let robot = s.robot.build()?;
                BuiltPlant::Spherical(match s.inputs {
                    SphericalInputs::Velocity => {
                        if s.tau_max != f64::INFINITY {
                            return Err(nonholo::error::Error::InvalidParameter {
                                field: "tau_max",
                                reason: "applies to inputs = \"torque\" only (leave it inf)",
                            });
                        }
                        SphericalPlant::Kinematic(SphericalKinematic::new(robot))
                    }
                    SphericalInputs::Torque => {
                        SphericalPlant::Dynamic(SphericalDynamic::new(robot).with_tau_max(s.tau_max)?)
                    }
                })
            }
        })
    }

    /// The spec of a built plant (inverse of [`PlantSpec::build`]).
    pub fn of(plant: &BuiltPlant) -> Self {
        match plant {
            BuiltPlant::Planar(PlanarPlant::Unicycle(m)) => Self::Unicycle(m.bounds),
            BuiltPlant::Planar(PlanarPlant::DiffDrive(m)) => Self::DiffDrive(*m),
            BuiltPlant::Spherical(SphericalPlant::Kinematic(p)) => Self::Spherical(SphericalSpec {
                robot: SphericalRobotSpec::of(&p.robot),
                inputs: SphericalInputs::Velocity,
                tau_max: f64::INFINITY,
            }),
            BuiltPlant::Spherical(SphericalPlant::Dynamic(p)) => Self::Spherical(SphericalSpec {
                robot: SphericalRobotSpec::of(p.robot()),
                inputs: SphericalInputs::Torque,
                tau_max: p.tau_max(),
            }),
        }
    }
}

impl BuiltPlant {
    /// The state component names (`x, y, theta` planar; `x, y, psi, beta, phi[, beta_dot,
    /// phi_dot]` spherical).
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Self::Planar(_) => &["x", "y", "theta"],
            Self::Spherical(SphericalPlant::Kinematic(_)) => &["x", "y", "psi", "beta", "phi"],
            Self::Spherical(SphericalPlant::Dynamic(_)) => {
                &["x", "y", "psi", "beta", "phi", "beta_dot", "phi_dot"]
            }
        }
    }
}

impl Dynamics<f64, 3, 2> for PlanarPlant {
    #[inline]
    fn derivative(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>) -> Vector3<f64> {
        match self {
            Self::Unicycle(m) => m.derivative(t, x, u),
            Self::DiffDrive(m) => m.derivative(t, x, u),
        }
    }

    fn info(&self) -> ModelInfo<3, 2> {
        match self {
            Self::Unicycle(m) => m.info(),
            Self::DiffDrive(m) => m.info(),
        }
    }

    #[inline]
    fn saturate(&self, u: &Vector2<f64>) -> (Vector2<f64>, bool) {
        match self {
            Self::Unicycle(m) => m.saturate(u),
            Self::DiffDrive(m) => m.saturate(u),
        }
    }

    #[inline]
    fn exact_step(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>, dt: f64) -> Option<Vector3<f64>> {
        match self {
            Self::Unicycle(m) => m.exact_step(t, x, u, dt),
            Self::DiffDrive(m) => m.exact_step(t, x, u, dt),
        }
    }

    /// The variant's fused RK4 (bitwise equal to the generic form, one sin/cos pair fewer).
    #[inline]
    fn rk4_step(&self, t: f64, x: &Vector3<f64>, u: &Vector2<f64>, dt: f64) -> Vector3<f64> {
        match self {
            Self::Unicycle(m) => m.rk4_step(t, x, u, dt),
            Self::DiffDrive(m) => m.rk4_step(t, x, u, dt),
        }
    }
}

impl SaturateLanes<f64, 2> for PlanarPlant {
    #[inline(always)]
    fn saturate_lanes<L: Lane<f64>>(&self, u: [L; 2]) -> ([L; 2], L::Mask) {
        match self {
            Self::Unicycle(m) => m.saturate_lanes(u),
            Self::DiffDrive(m) => m.saturate_lanes(u),
        }
    }
}

impl Linearize<f64, 3, 2> for PlanarPlant {
    fn jacobians(
        &self,
        t: f64,
        x: &Vector3<f64>,
        u: &Vector2<f64>,
    ) -> (SMatrix<f64, 3, 3>, SMatrix<f64, 3, 2>) {
        match self {
            Self::Unicycle(m) => m.jacobians(t, x, u),
            Self::DiffDrive(m) => m.jacobians(t, x, u),
        }
    }
}

impl nonholo_mpc::nmpc::NmpcModel<3, 2> for PlanarPlant {
    /// The plant's own reference (`(v_r, ω_r)` for both planar models).
    fn reference(
        &self,
        s: &nonholo::reference::RefSample<f64>,
    ) -> (nonholo::math::SVector<f64, 3>, nonholo::math::SVector<f64, 2>) {
        match self {
            Self::Unicycle(m) => m.reference(s),
            Self::DiffDrive(m) => m.reference(s),
        }
    }

    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn defaults(&self) -> nonholo_mpc::nmpc::ModelDefaults {
        nonholo_mpc::nmpc::ModelDefaults::planar()
    }
}

impl PlanarPlant {
    /// The input limits as unicycle bounds: what the MPC box mappings use. A differential
    /// drive's limit is per wheel; its box is [`DiffDrive::inscribed_bounds`].
    pub fn limits(&self) -> UnicycleBounds<f64> {
        match self {
            Self::Unicycle(m) => m.bounds,
            Self::DiffDrive(m) => m.inscribed_bounds(),
        }
    }
}
