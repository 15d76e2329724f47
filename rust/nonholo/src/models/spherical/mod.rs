//! The pendulum-driven spherical robot (spec `spherical.md` §2): two plant models behind one
//! interface ([`SphericalRobot`]) and two plants for the simulator: [`SphericalKinematic`]
//! (velocity inputs `v = [β̇, φ̇]`) and [`SphericalDynamic`] (torque inputs `τ = [τ_β, τ_φ]`).
//!
//! Generalised coordinates `q = [x, y, ψ, β, φ]` (centre position, heading, shell rolling angle
//! about the axle, lean / sideways rolling angle) and `v = [β̇, φ̇]`, with `q̇ = S(q) v`
//! (§2.1.4). Both models reduce to `M̄(q) v̇ + n̄(q, v) = B̄ τ` with `B̄ = I₂` (§2.1.6).
//!
//! | model | spec | `det G` | valid domain | use |
//! | --- | --- | --- | --- | --- |
//! | [`SphericalModel::Level`] (Model O, default) | §2.2 | `−R²` | everywhere | scenarios, metrics |
//! | [`SphericalModel::Lean`] (Model L) | §2.1 | `−R² cos φ` | `\|cos φ\| > 0.05` | physics, dynamics tests |

mod lean;
mod level;
mod params;
mod plants;

pub use params::SphericalParams;
pub use plants::{SphericalDynamic, SphericalKinematic};

use crate::error::{Error, Result};
use crate::math::{Matrix2, Real, SMatrix, SVector, Vector2};

/// Model L's valid domain is `|cos φ| > VALID_LEAN_MARGIN` (spec §2.3): beyond it the position
/// map `G` is numerically singular and the laws of §3 blow up.
pub const VALID_LEAN_MARGIN: f64 = 0.05;

/// Which plant model the robot follows (spec `spherical.md` §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SphericalModel {
    /// Model O, "level platform / omnidirectional" (§2.2, default): the pendulum's platform stays
    /// level with constant heading `ψ₀`, `G` is a constant rotation times `R`, and every paper
    /// scenario runs. The default because the paper's position-only laws need an everywhere
    /// invertible `G`.
    #[default]
    Level,
    /// Model L, "lean-to-turn" (§2.1, physically faithful, "paper" mode): the axle is fixed in the
    /// shell, so the lean `φ` turns the heading (`ψ̇ = −β̇ sin φ`). The tilt torque `τ_φ` acts on
    /// `φ`, which shell and frame share, so it has no reaction body inside the robot: it enters
    /// like an external generalised force (`B = [0₃ₓ₂; I₂]`, Eq. 10). `G` is singular at
    /// `cos φ = 0`.
    Lean,
}

impl SphericalModel {
    /// `"level"` or `"lean"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Level => "level",
            Self::Lean => "lean",
        }
    }

    /// Parses `"level"` (alias `"o"`) or `"lean"` (alias `"l"`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"model"`) for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "level" | "o" | "O" => Ok(Self::Level),
            "lean" | "l" | "L" => Ok(Self::Lean),
            _ => Err(Error::InvalidParameter { field: "model", reason: "expected 'level' or 'lean'" }),
        }
    }
}

/// The spherical robot's geometry and mass model: the common interface of spec §2.3 (`S`, `G`,
/// `M̄`, `n̄`, `B̄ = I₂`, validity), plus the full-coordinate Lagrange quantities `A`, `M`, `n`,
/// `Ṡ` (Eq. 2–10) for tests and analysis.
///
/// ```
/// use nonholo::models::{SphericalModel, SphericalParams, SphericalRobot};
/// use nonholo::math::SVector;
/// let robot = SphericalRobot::<f64>::new(SphericalModel::Lean, SphericalParams::default()).unwrap();
/// let q = SVector::<f64, 5>::new(0.0, 0.0, 0.3, 0.0, 0.2);
/// // The constraints annihilate the admissible velocities: A S = 0.
/// assert!((robot.constraint_matrix(&q) * robot.s_matrix(&q)).norm() < 1e-15);
/// // det G = −R² cos φ.
/// assert!((robot.position_map(&q).determinant() + 0.15f64.powi(2) * 0.2f64.cos()).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphericalRobot<T> {
    model: SphericalModel,
    params: SphericalParams<T>,
    /// `(sin ψ₀, cos ψ₀)` of `platform_heading`, settled at construction (Model O's maps).
    platform_sin_cos: (T, T),
}

impl<T: Real> Default for SphericalRobot<T> {
    /// Model O with the §9 parameters.
    fn default() -> Self {
        let params = SphericalParams::default();
        Self { model: SphericalModel::Level, params, platform_sin_cos: params.platform_heading.sincos() }
    }
}

impl<T: Real> SphericalRobot<T> {
    /// A robot following `model` with `params`.
    ///
    /// # Errors
    /// When `params` do not [validate](SphericalParams::validate).
    pub fn new(model: SphericalModel, params: SphericalParams<T>) -> Result<Self> {
        params.validate()?;
        Ok(Self { model, params, platform_sin_cos: params.platform_heading.sincos() })
    }

    /// The plant model.
    #[inline]
    pub fn model(&self) -> SphericalModel {
        self.model
    }

    /// The physical parameters.
    #[inline]
    pub fn params(&self) -> &SphericalParams<T> {
        &self.params
    }

    /// A configuration at rest at `position`: `[x, y, ψ, 0, 0]` with `ψ = platform_heading` for
    /// Model O and `ψ = heading` for Model L (pass the reference direction, spec §6).
    pub fn initial_configuration(&self, position: Vector2<T>, heading: T) -> SVector<T, 5> {
        let psi = match self.model {
            SphericalModel::Level => self.params.platform_heading,
            SphericalModel::Lean => heading,
        };
        SVector::<T, 5>::new(position[0], position[1], psi, T::zero(), T::zero())
    }

    /// `S(q)` (5×2, rank 2) of `q̇ = S(q) v` (Eq. 4–5; §2.2 for Model O).
    #[inline]
    pub fn s_matrix(&self, q: &SVector<T, 5>) -> SMatrix<T, 5, 2> {
        match self.model {
            SphericalModel::Level => level::s_matrix(&self.params, self.platform_sin_cos),
            SphericalModel::Lean => lean::s_matrix(&self.params, q),
        }
    }

    /// `Ṡ = dS/dt` along `q̇ = S(q) v` (zero for Model O).
    #[inline]
    pub fn s_matrix_rate(&self, q: &SVector<T, 5>, v: &Vector2<T>) -> SMatrix<T, 5, 2> {
        match self.model {
            SphericalModel::Level => SMatrix::zeros(),
            SphericalModel::Lean => lean::s_matrix_rate(&self.params, q, v),
        }
    }

    /// `∂(S(q) v)/∂q` (5×5), the state Jacobian of the kinematic model `q̇ = S(q) v`: zero for
    /// Model O (`S` constant), the `ψ` and `φ` columns for Model L.
    #[inline]
    pub fn velocity_jacobian(&self, q: &SVector<T, 5>, v: &Vector2<T>) -> SMatrix<T, 5, 5> {
        match self.model {
            SphericalModel::Level => SMatrix::zeros(),
            SphericalModel::Lean => lean::velocity_jacobian(&self.params, q, v),
        }
    }

    /// The position map `G(q) = ∂(ẋ, ẏ)/∂(β̇, φ̇)`, the first two rows of `S` (§2.1.4):
    /// Model L `G = R[[c_ψ c_φ, s_ψ], [s_ψ c_φ, −c_ψ]]` (`det G = −R² c_φ`), Model O the same
    /// with `φ = 0`, `ψ = ψ₀` (`det G = −R²`).
    #[inline]
    pub fn position_map(&self, q: &SVector<T, 5>) -> Matrix2<T> {
        self.s_matrix(q).fixed_view::<2, 2>(0, 0).into_owned()
    }

    /// `G(q)⁻¹`: Model L `(1/R)[[c_ψ/c_φ, s_ψ/c_φ], [s_ψ, −c_ψ]]`, Model O `Gᵀ/R²`.
    ///
    /// # Errors
    /// [`Error::Singular`] (`"position map G"`) outside the valid domain (Model L with
    /// `|cos φ| ≤ 0.05`).
    #[inline]
    pub fn position_map_inverse(&self, q: &SVector<T, 5>) -> Result<Matrix2<T>> {
        let r = self.params.radius;
        match self.model {
            SphericalModel::Level => Ok(self.position_map(q).transpose() / (r * r)),
            SphericalModel::Lean => {
                let (sp, cp) = q[2].sincos();
                if !self.is_valid(q) {
                    return Err(Error::Singular { what: "position map G (|cos phi| <= 0.05)" });
                }
                let cf = q[4].cos();
                let a = T::one() / (r * cf);
                Ok(Matrix2::new(cp * a, sp * a, sp / r, -cp / r))
            }
        }
    }

    /// The constraint matrix `A(q)` (3×5) of `A q̇ = 0` (Eq. 2–3), `A S = 0`.
    #[inline]
    pub fn constraint_matrix(&self, q: &SVector<T, 5>) -> SMatrix<T, 3, 5> {
        match self.model {
            SphericalModel::Level => level::constraint_matrix(&self.params, self.platform_sin_cos),
            SphericalModel::Lean => lean::constraint_matrix(&self.params, q),
        }
    }

    /// The input matrix `B = [0₃ₓ₂; I₂]` (Eq. 10): `τ_β` acts between shell and frame about
    /// the axle, `τ_φ` on `φ`; `B̄ = SᵀB = I₂`.
    #[inline]
    pub fn input_matrix(&self) -> SMatrix<T, 5, 2> {
        let mut b = SMatrix::<T, 5, 2>::zeros();
        b[(3, 0)] = T::one();
        b[(4, 1)] = T::one();
        b
    }

    /// The mass matrix `M(q)` (5×5) of the unconstrained Lagrangian (Eq. 8; Model O
    /// `diag(m, m, I_s + I_f, I_s, I_s)`).
    #[inline]
    pub fn mass_matrix(&self, q: &SVector<T, 5>) -> SMatrix<T, 5, 5> {
        match self.model {
            SphericalModel::Level => level::mass_matrix(&self.params),
            SphericalModel::Lean => lean::mass_matrix(&self.params, q),
        }
    }

    /// `n(q, q̇)`: Coriolis/centripetal + gravity (Eq. 9; zero for Model O), so that
    /// `M q̈ + n = B τ + Aᵀ λ` (Eq. 7).
    #[inline]
    pub fn bias(&self, q: &SVector<T, 5>, qdot: &SVector<T, 5>) -> SVector<T, 5> {
        match self.model {
            SphericalModel::Level => SVector::zeros(),
            SphericalModel::Lean => lean::bias(&self.params, q, qdot),
        }
    }

    /// The reduced mass matrix `M̄ = SᵀMS` (Eq. 15), diagonal for both models; see
    /// [`SphericalRobot::reduced_mass_diagonal`].
    #[inline]
    pub fn reduced_mass(&self, q: &SVector<T, 5>) -> Matrix2<T> {
        match self.model {
            SphericalModel::Level => level::reduced_mass(&self.params),
            SphericalModel::Lean => lean::reduced_mass(&self.params, q),
        }
    }

    /// The diagonal of `M̄` (both models' `M̄` are diagonal): Model O `J₀ (1, 1)`, Model L
    ///
    /// $$\bar M_{11} = (I_s + mR^2)c^2 + I_f s^2 + 2 m_p R l\, c s^2 + m_p l^2 s^4,\qquad
    ///   \bar M_{22} = I_s + I_f + mR^2 - 2 m_p R l\, c + m_p l^2$$
    #[inline]
    pub fn reduced_mass_diagonal(&self, q: &SVector<T, 5>) -> Vector2<T> {
        match self.model {
            SphericalModel::Level => Vector2::repeat(self.params.rolling_inertia()),
            SphericalModel::Lean => lean::reduced_mass_diag(&self.params, q),
        }
    }

    /// The reduced bias `n̄ = Sᵀ(M Ṡ v + n)` at `q̇ = S v` (Eq. 15, closed form of §2.1.6;
    /// zero for Model O).
    #[inline]
    pub fn reduced_bias(&self, q: &SVector<T, 5>, v: &Vector2<T>) -> Vector2<T> {
        match self.model {
            SphericalModel::Level => level::reduced_bias(),
            SphericalModel::Lean => lean::reduced_bias(&self.params, q, v),
        }
    }

    /// The reduced acceleration `v̇ = M̄⁻¹(B̄ τ − n̄)` (Eq. 15 solved; `M̄` is diagonal and
    /// positive inside the valid domain).
    #[inline]
    pub fn reduced_acceleration(&self, q: &SVector<T, 5>, v: &Vector2<T>, tau: &Vector2<T>) -> Vector2<T> {
        let m = self.reduced_mass_diagonal(q);
        let rhs = tau - self.reduced_bias(q, v);
        Vector2::new(rhs[0] / m[0], rhs[1] / m[1])
    }

    /// `q̇ = S(q) v` and `v̇ = M̄⁻¹(τ − n̄)` together (the torque plant's derivative), sharing one
    /// evaluation of the trigonometric functions between `S`, `M̄` and `n̄`.
    #[inline]
    pub fn state_rates(
        &self,
        q: &SVector<T, 5>,
        v: &Vector2<T>,
        tau: &Vector2<T>,
    ) -> (SVector<T, 5>, Vector2<T>) {
        match self.model {
            SphericalModel::Level => (self.s_matrix(q) * v, self.reduced_acceleration(q, v, tau)),
            SphericalModel::Lean => {
                let t = lean::Trig::of(q);
                let m = lean::reduced_mass_diag_trig(&self.params, &t);
                let rhs = tau - lean::reduced_bias_trig(&self.params, &t, v);
                (lean::s_matrix_trig(&self.params, &t) * v, Vector2::new(rhs[0] / m[0], rhs[1] / m[1]))
            }
        }
    }

    /// Kinetic energy `½ vᵀ M̄ v` (= `½ q̇ᵀ M q̇` at `q̇ = S v`).
    #[inline]
    pub fn kinetic_energy(&self, q: &SVector<T, 5>, v: &Vector2<T>) -> T {
        let m = self.reduced_mass_diagonal(q);
        T::c(0.5) * (m[0] * v[0] * v[0] + m[1] * v[1] * v[1])
    }

    /// Potential energy `U` (Model L `m_p g (R − l cos φ)`, Model O the constant `m_p g (R − l)`).
    #[inline]
    pub fn potential_energy(&self, q: &SVector<T, 5>) -> T {
        match self.model {
            SphericalModel::Level => level::potential_energy(&self.params),
            SphericalModel::Lean => lean::potential_energy(&self.params, q),
        }
    }

    /// `|cos φ|` for Model L (valid when `> 0.05`); `1` for Model O (always valid).
    #[inline]
    pub fn lean_margin(&self, q: &SVector<T, 5>) -> T {
        match self.model {
            SphericalModel::Level => T::one(),
            SphericalModel::Lean => q[4].cos().abs(),
        }
    }

    /// True inside the valid domain: `lean_margin(q) > 0.05` (always for Model O; NaN is invalid).
    #[inline]
    pub fn is_valid(&self, q: &SVector<T, 5>) -> bool {
        self.lean_margin(q) > T::c(VALID_LEAN_MARGIN)
    }

    /// [`SphericalRobot::is_valid`] as a `Result`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] (`"state"`) for a non-finite `q`, [`Error::Singular`]
    /// (`"spherical robot lean (|cos phi| <= 0.05, Model L)"`) outside the valid domain.
    #[inline]
    pub fn check_configuration(&self, q: &SVector<T, 5>) -> Result<()> {
        if !crate::math::all_finite(q) {
            return Err(Error::NonFinite { field: "state" });
        }
        if self.is_valid(q) {
            Ok(())
        } else {
            Err(Error::Singular { what: "spherical robot lean (|cos phi| <= 0.05, Model L)" })
        }
    }
}
