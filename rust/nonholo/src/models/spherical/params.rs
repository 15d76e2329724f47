//! Physical parameters of the pendulum-driven spherical robot (spec `spherical.md` §9).

use crate::error::{check_bounded_non_negative, check_finite, check_scale, Error, Result};
use crate::math::Real;

/// Physical parameters of the spherical robot (spec `spherical.md` §2.1.5, §2.2, §9). Defaults
/// are the spec's §9 values; only `shell_inertia` (0.014) survives in the paper's Table 2, the
/// rest are RECONSTRUCTED.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        bound(serialize = "T: Real + serde::Serialize", deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct SphericalParams<T> {
    /// Shell radius `R` \[m\] (> 0). Default 0.15 m.
    pub radius: T,
    /// Shell mass `m_s` \[kg\] (> 0). Default 1.0 kg.
    pub shell_mass: T,
    /// Central inertia `I_s` of the (isotropic) shell \[kg·m²\] (> 0). Default 0.014 kg·m².
    pub shell_inertia: T,
    /// Pendulum point mass `m_p` \[kg\] (≥ 0). Default 1.0 kg.
    pub pendulum_mass: T,
    /// Pendulum offset `l` below the centre \[m\] (`0 ≤ l < R`: inside the shell). Default 0.05 m.
    /// Model L only (Model O: the potential energy is the constant `m_p g (R − l)`).
    pub pendulum_offset: T,
    /// Rotational inertia `I_f` of the axle frame + pendulum (isotropic) \[kg·m²\] (≥ 0).
    /// Default 0.002 kg·m². Model L only (Model O never turns the frame).
    pub frame_inertia: T,
    /// Gravity `g` \[m/s²\] (≥ 0). Default 9.81.
    pub gravity: T,
    /// Platform heading `ψ₀` of Model O \[rad\] (finite). Default 0. Model O's maps use this
    /// value, not the state's `ψ` component (which Model O keeps constant, `ψ̇ = 0`).
    pub platform_heading: T,
}

impl<T: Real> Default for SphericalParams<T> {
    fn default() -> Self {
        Self {
            radius: T::c(0.15),
            shell_mass: T::c(1.0),
            shell_inertia: T::c(0.014),
            pendulum_mass: T::c(1.0),
            pendulum_offset: T::c(0.05),
            frame_inertia: T::c(0.002),
            gravity: T::c(9.81),
            platform_heading: T::zero(),
        }
    }
}

impl<T: Real> SphericalParams<T> {
    /// Checks every parameter: `radius`, `shell_mass`, `shell_inertia` in `[1e-9, 1e9]`;
    /// `pendulum_mass`, `frame_inertia`, `gravity` in `[0, 1e9]` (the world bounds of
    /// [`crate::error`]: every rate the model forms stays finite); `0 ≤ pendulum_offset < radius`;
    /// `platform_heading` finite.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        check_scale("radius", self.radius)?;
        check_scale("shell_mass", self.shell_mass)?;
        check_scale("shell_inertia", self.shell_inertia)?;
        check_bounded_non_negative("pendulum_mass", self.pendulum_mass)?;
        check_bounded_non_negative("pendulum_offset", self.pendulum_offset)?;
        if self.pendulum_offset >= self.radius {
            return Err(Error::InvalidParameter {
                field: "pendulum_offset",
                reason: "must be < radius (the pendulum hangs inside the shell)",
            });
        }
        check_bounded_non_negative("frame_inertia", self.frame_inertia)?;
        check_bounded_non_negative("gravity", self.gravity)?;
        check_finite("platform_heading", self.platform_heading)?;
        Ok(())
    }

    /// Total mass `m = m_s + m_p` \[kg\].
    #[inline]
    pub fn total_mass(&self) -> T {
        self.shell_mass + self.pendulum_mass
    }

    /// The rolling inertia `J₀ = I_s + (m_s + m_p) R²` \[kg·m²\] (0.059 kg·m² by default), Model
    /// O's `M̄ = J₀ I₂` (spec §2.2).
    #[inline]
    pub fn rolling_inertia(&self) -> T {
        self.shell_inertia + self.total_mass() * self.radius * self.radius
    }
}
