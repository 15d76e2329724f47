//! What [`super::Nmpc`] needs of a plant model: its RK4 step with exact sensitivities, and the
//! state and input a reference sample asks for.

use crate::linalg::{SMatrix, SVector, Vector2};
use nonholo::models::{DiffDrive, Linearize, SphericalKinematic, SphericalModel, Unicycle};
use nonholo::reference::RefSample;

/// A model's default weights and input box: what [`super::NmpcSettings`] uses for each of `q`,
/// `r`, `p`, `u_min`, `u_max` left empty ([`super::NmpcSettings::with_model_defaults`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDefaults {
    /// Stage state weights.
    pub q: Vec<f64>,
    /// Input weights.
    pub r: Vec<f64>,
    /// Terminal state weights.
    pub p: Vec<f64>,
    /// Input lower bounds.
    pub u_min: Vec<f64>,
    /// Input upper bounds.
    pub u_max: Vec<f64>,
}

impl ModelDefaults {
    /// The planar models' (unicycle, differential drive; input `(v, ω)`): the NMPC benchmark's
    /// `Q = P = diag(10, 10, 0.1)`, `R = diag(0.1, 0.1)`, `|v| ≤ 1 m/s`, `|ω| ≤ 2 rad/s`.
    pub fn planar() -> Self {
        Self {
            q: vec![10.0, 10.0, 0.1],
            r: vec![0.1, 0.1],
            p: vec![10.0, 10.0, 0.1],
            u_min: vec![-1.0, -2.0],
            u_max: vec![1.0, 2.0],
        }
    }

    /// The spherical robot's kinematics (state `[x, y, ψ, β, φ]`, input `[β̇, φ̇]`, shell
    /// radius `radius`): the planar weights on the position only (`ψ`, `β`, `φ` free),
    /// `R = R² I` (weight 1 on the shell's rolling speed `R u`), `|R u_j| ≤ 3 m/s`. On the
    /// moving-obstacle spiral through the torque layer (`docs/nmpc.md`) the planar `0.1`
    /// (`0.1 R²`) needs 1.6× the torque for no better tracking (the torque layer's lag).
    pub fn spherical(radius: f64) -> Self {
        let (w, r, u) = (10.0, radius * radius, 3.0 / radius);
        Self {
            q: vec![w, w, 0.0, 0.0, 0.0],
            r: vec![r, r],
            p: vec![w, w, 0.0, 0.0, 0.0],
            u_min: vec![-u, -u],
            u_max: vec![u, u],
        }
    }
}

/// A model [`super::Nmpc`] can predict with: [`Linearize`] (analytic `∂f/∂x`, `∂f/∂u`), plus the
/// reference state and input of a trajectory sample and where the position sits in the state.
pub trait NmpcModel<const NX: usize, const NU: usize>: Linearize<f64, NX, NU> {
    /// The state `x_ref` and input `u_ref` that follow the reference sample `s` exactly.
    fn reference(&self, s: &RefSample<f64>) -> (SVector<f64, NX>, SVector<f64, NU>);

    /// The indices of the position `(x, y)` in the state (the obstacle constraints' point).
    fn position(&self) -> [usize; 2] {
        [0, 1]
    }

    /// The index of the heading in the state, when the state has one (the deadlock escape
    /// points its detour guess along the detour). Default: none.
    fn heading(&self) -> Option<usize> {
        None
    }

    /// The weights and input box used where the settings leave them empty.
    fn defaults(&self) -> ModelDefaults;
}

impl NmpcModel<3, 2> for Unicycle<f64> {
    /// `x_ref = (x_r, y_r, θ_r)` with `θ_r` the velocity direction, `u_ref = (v_r, ω_r)`.
    fn reference(&self, s: &RefSample<f64>) -> (SVector<f64, 3>, SVector<f64, 2>) {
        (SVector::<f64, 3>::new(s.pos[0], s.pos[1], s.heading()), Vector2::new(s.speed(), s.turn_rate()))
    }

    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn defaults(&self) -> ModelDefaults {
        ModelDefaults::planar()
    }
}

impl NmpcModel<3, 2> for DiffDrive<f64> {
    /// The unicycle's reference: a differential drive's input is `(v, ω)` too (its wheels
    /// realise it).
    fn reference(&self, s: &RefSample<f64>) -> (SVector<f64, 3>, SVector<f64, 2>) {
        (SVector::<f64, 3>::new(s.pos[0], s.pos[1], s.heading()), Vector2::new(s.speed(), s.turn_rate()))
    }

    fn heading(&self) -> Option<usize> {
        Some(2)
    }

    fn defaults(&self) -> ModelDefaults {
        ModelDefaults::planar()
    }
}

impl NmpcModel<5, 2> for SphericalKinematic<f64> {
    /// `x_ref = (x_r, y_r, ψ_r, 0, 0)` and `u_ref = G(q_r)⁻¹ v_r`, the rolling rates that move
    /// the centre with the reference velocity: Model O `G` is constant (`ψ_r = ψ₀`); Model L's
    /// is taken upright (`φ = 0`) with the axle across the velocity (`ψ_r` its direction), so
    /// `u_ref = (|v_r| / R, 0)`. Only the position carries weight by default
    /// ([`ModelDefaults::spherical`]), so the angles of `x_ref` matter only to a user's own
    /// weights.
    fn reference(&self, s: &RefSample<f64>) -> (SVector<f64, 5>, SVector<f64, 2>) {
        let psi = match self.robot.model() {
            SphericalModel::Level => self.robot.params().platform_heading,
            SphericalModel::Lean => s.heading(),
        };
        let q = SVector::<f64, 5>::new(s.pos[0], s.pos[1], psi, 0.0, 0.0);
        // Both maps are invertible at φ = 0 (`det G = −R²`).
        let g_inv = self.robot.position_map_inverse(&q).unwrap_or_else(|_| SMatrix::zeros());
        (q, g_inv * Vector2::new(s.vel[0], s.vel[1]))
    }

    /// Model L's heading `ψ` (state 2); Model O has none (it rolls in any direction).
    fn heading(&self) -> Option<usize> {
        (self.robot.model() == SphericalModel::Lean).then_some(2)
    }

    fn defaults(&self) -> ModelDefaults {
        ModelDefaults::spherical(self.robot.params().radius)
    }
}

/// One RK4 step of `model` under a zero-order hold with its exact sensitivities:
/// `(x⁺, ∂x⁺/∂x, ∂x⁺/∂u)`. `x⁺` is [`nonholo::models::Dynamics::rk4_step`] (the plant's own
/// step, bit for bit); the Jacobians differentiate the four stages
/// `k₁ = f(x, u)`, `k₂ = f(x + ½Δt k₁, u)`, `k₃ = f(x + ½Δt k₂, u)`, `k₄ = f(x + Δt k₃, u)`
/// by the chain rule, `∂k_{i+1} = A_{i+1}(I + c Δt ∂k_i) …` (`docs/nmpc.md`).
pub fn rk4_linearized<M: Linearize<f64, NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    t: f64,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
    dt: f64,
) -> (SVector<f64, NX>, SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>) {
    let half = 0.5 * dt;
    let eye = SMatrix::<f64, NX, NX>::identity();
    let k1 = model.derivative(t, x, u);
    let (a1, b1) = model.jacobians(t, x, u);
    let x2 = x + k1 * half;
    let k2 = model.derivative(t + half, &x2, u);
    let (a2, b2) = model.jacobians(t + half, &x2, u);
    let (k2x, k2u) = (a2 * (eye + a1 * half), a2 * b1 * half + b2);
    let x3 = x + k2 * half;
    let k3 = model.derivative(t + half, &x3, u);
    let (a3, b3) = model.jacobians(t + half, &x3, u);
    let (k3x, k3u) = (a3 * (eye + k2x * half), a3 * k2u * half + b3);
    let x4 = x + k3 * dt;
    let (a4, b4) = model.jacobians(t + dt, &x4, u);
    let (k4x, k4u) = (a4 * (eye + k3x * dt), a4 * k3u * dt + b4);
    let w = dt / 6.0;
    let ad = eye + (a1 + (k2x + k3x) * 2.0 + k4x) * w;
    let bd = (b1 + (k2u + k3u) * 2.0 + k4u) * w;
    (model.rk4_step(t, x, u, dt), ad, bd)
}
