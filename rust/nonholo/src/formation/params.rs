//! The formation method's parameters as data (formation §7, §10–§13), with the report's gains
//! of §13 as the documented defaults per tracking controller and role.

use crate::error::{check_finite, check_positive, Error, Result};

/// Which trajectory-tracking controller (formation §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TtcKind {
    /// Nonlinear PI with dead zone and anti-windup (§7.1).
    Npi,
    /// Fuzzy tracking controller (§7.2).
    Flc,
    /// Pure pursuit (§7.3).
    Pp,
    /// Deviated pursuit (§7.4).
    Dp,
    /// Proportional navigation (§7.5).
    Pn,
}

impl TtcKind {
    /// The five, in the spec's order.
    pub const ALL: [Self; 5] = [Self::Npi, Self::Flc, Self::Pp, Self::Dp, Self::Pn];

    /// The short name (`"npi"`, `"flc"`, `"pp"`, `"dp"`, `"pn"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Npi => "npi",
            Self::Flc => "flc",
            Self::Pp => "pp",
            Self::Dp => "dp",
            Self::Pn => "pn",
        }
    }
}

/// How the nPI turns the vector `e_z + e_zi/T_i` into a speed correction (formation §7.1, §19).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Scalarisation {
    /// The signed projection onto the heading `u·[cos θ, sin θ]` (recommended; default).
    #[default]
    Projection,
    /// The literal norm `‖u‖`.
    Norm,
}

/// The gains of one robot's tracking controller (formation §7, values of §13).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum Ttc {
    /// Nonlinear PI (§7.1, Eq. 2–4, 16).
    Npi {
        /// Proportional gain `K_p` (the leader's; with `variable_kp` the follower's Eq. 16 gain
        /// replaces it).
        kp: f64,
        /// Eq. (16) `(d_c1, d_c2)`: `K_p = (d_c2 − d_c1)/sat(d_min)`; `None`: constant `kp`.
        variable_kp: Option<[f64; 2]>,
        /// Integral time `T_i` \[s\].
        ti: f64,
        /// Dead-zone slope `k` [1/s]: `d = d_0 − min(d_0, v*/k)`.
        k: f64,
        /// Dead-zone size at rest `d_0` \[m\].
        d0: f64,
        /// Speed weight `a_v` [rad/m].
        a_v: f64,
        /// Turn weight `a_ω` [rad/rad].
        a_w: f64,
        /// The scalarisation `φ`.
        scalarisation: Scalarisation,
    },
    /// Fuzzy tracking (§7.2, Eq. 5–6): `ω_{L,D} = K_v v_c ∓ K_ω ω_c`.
    Flc {
        /// `K_v` [rad/s].
        k_v: f64,
        /// `K_ω` [rad/s].
        k_w: f64,
    },
    /// Pure (`delta = 0`) or deviated pursuit (§7.3–7.4): `v_z = K‖e_z‖` (plus `v*` with
    /// `feedforward`), `ω_z = wrap(λ + δ − θ)/T_s`.
    Pursuit {
        /// `K` [1/s].
        k: f64,
        /// Speed weight `a_v`.
        a_v: f64,
        /// Turn weight `a_ω`.
        a_w: f64,
        /// Lead angle `δ` \[rad\] (0: pure pursuit; DP: π/24).
        delta: f64,
        /// Lead on the side of the line of sight's rotation, `δ·sign(λ̇)` (\[N\]; default off).
        delta_follows_los: bool,
        /// Add the virtual robot's speed `v*` (the literal reading; default off, §19).
        feedforward: bool,
    },
    /// Proportional navigation (§7.5, Eq. 8–11).
    Pn {
        /// Speed gain `k` [1/s]: `v_z = k‖r‖`.
        k: f64,
        /// Navigation constant `N`.
        n: f64,
        /// Speed weight `a_v`.
        a_v: f64,
        /// Turn weight `a_ω`.
        a_w: f64,
        /// The spec's fix (\[N\], default on): `ω_z = Nλ̇ + K_ε ε`,
        /// `v_z = k‖r‖ max(cos ε, 0)`, `ε = wrap(λ − θ)`; `false` is plain PN.
        fix: bool,
        /// `K_ε` [1/s] of the fix.
        k_eps: f64,
    },
}

/// The avoidance controllers' gains and the combined controller's weights of one robot
/// (formation §8–§10, values of §13).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Blend {
    /// `K_1^min`: the TTC's floor weight.
    pub k1_min: f64,
    /// `K_2^max`: the OAC's weight at contact.
    pub k2_max: f64,
    /// `K_3^max`: the VAC's weight at contact (0 for the leader).
    pub k3_max: f64,
    /// `d_kO` \[m\]: the OAC acts below this clearance.
    pub d_ko: f64,
    /// `d_kV` \[m\]: the VAC acts below this clearance.
    pub d_kv: f64,
    /// `K_OAC` [rad/s].
    pub k_oac: f64,
    /// `K_VAC` [rad/s] (0 for the leader).
    pub k_vac: f64,
}

/// One robot's controller: tracking gains, blend, and wheel-speed limit.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct RobotGains {
    /// The tracking controller.
    pub ttc: Ttc,
    /// The avoidance gains and the combined controller's weights.
    pub blend: Blend,
    /// Wheel-speed limit `ω_max` [rad/s] (§12: 15 for the leader, 27 for the followers).
    pub wheel_max: f64,
}

/// Which of the report's two roles a gain set is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The leader (no VAC; never yields).
    Leader,
    /// A follower.
    Follower,
}

/// Which set of nPI turn/speed weights (formation §7.1 "consistency note").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum NpiWeights {
    /// `a_v = 1/r_w`, `a_ω = 0.14/r_w` (\[N\], the default: the feedforward is not mis-scaled).
    #[default]
    Consistent,
    /// The report's `a_v = 66.68`, `a_ω = 9.33`.
    Report,
}

impl RobotGains {
    /// The §13 gains of `kind` for `role`, with the nPI weights `weights` and the wheel
    /// radius `wheel_radius` (for [`NpiWeights::Consistent`]). PN gets the spec's fix.
    pub fn spec(kind: TtcKind, role: Role, weights: NpiWeights, wheel_radius: f64) -> Self {
        let leader = role == Role::Leader;
        let wheel_max = if leader { 15.0 } else { 27.0 };
        let blend = |k1_min, k2_max, k3_max, d_ko, d_kv, k_oac, k_vac| Blend {
            k1_min,
            k2_max,
            k3_max: if leader { 0.0 } else { k3_max },
            d_ko,
            d_kv,
            k_oac,
            k_vac: if leader { 0.0 } else { k_vac },
        };
        let pursuit = |k, delta| Ttc::Pursuit {
            k,
            a_v: 12.5,
            a_w: 2.25,
            delta,
            delta_follows_los: false,
            feedforward: false,
        };
        let (ttc, blend) = match (kind, leader) {
            (TtcKind::Npi, _) => {
                let (a_v, a_w) = match weights {
                    NpiWeights::Consistent => (1.0 / wheel_radius, 0.14 / wheel_radius),
                    NpiWeights::Report => (66.68, 9.33),
                };
                let ttc = Ttc::Npi {
                    kp: 5.0,
                    variable_kp: if leader { None } else { Some([0.1, 0.6]) },
                    ti: 0.5,
                    k: 10.0,
                    d0: 0.05,
                    a_v,
                    a_w,
                    scalarisation: Scalarisation::Projection,
                };
                (ttc, blend(0.5, 0.7, 0.7, 0.6, 0.6, 7.5, 15.0))
            }
            (TtcKind::Flc, true) => {
                (Ttc::Flc { k_v: 15.0, k_w: 15.0 }, blend(0.4, 0.6, 0.0, 0.4, 0.4, 7.5, 0.0))
            }
            (TtcKind::Flc, false) => {
                (Ttc::Flc { k_v: 27.0, k_w: 27.0 }, blend(0.4, 0.6, 0.8, 0.4, 0.4, 24.0, 20.0))
            }
            (TtcKind::Pp, true) => (pursuit(5.0, 0.0), blend(0.5, 0.6, 0.0, 0.6, 0.6, 9.0, 0.0)),
            (TtcKind::Pp, false) => (pursuit(4.0, 0.0), blend(0.5, 0.8, 0.8, 0.4, 0.6, 12.0, 22.5)),
            (TtcKind::Dp, true) => (pursuit(4.0, DP_DELTA), blend(0.5, 0.6, 0.0, 0.6, 0.6, 12.0, 0.0)),
            (TtcKind::Dp, false) => (pursuit(4.0, DP_DELTA), blend(0.5, 0.8, 0.8, 0.4, 0.6, 12.0, 22.5)),
            (TtcKind::Pn, _) => {
                let k = if leader { 3.0 } else { 2.0 };
                let ttc = Ttc::Pn { k, n: 4.0, a_v: 20.0, a_w: 2.4, fix: true, k_eps: 2.0 };
                let blend = if leader {
                    blend(0.5, 0.6, 0.0, 0.6, 0.6, 6.0, 0.0)
                } else {
                    blend(0.5, 0.6, 0.6, 0.4, 0.6, 9.0, 7.5)
                };
                (ttc, blend)
            }
        };
        Self { ttc, blend, wheel_max }
    }

    /// The TTC kind of these gains.
    pub fn kind(&self) -> TtcKind {
        match self.ttc {
            Ttc::Npi { .. } => TtcKind::Npi,
            Ttc::Flc { .. } => TtcKind::Flc,
            Ttc::Pursuit { delta: 0.0, .. } => TtcKind::Pp,
            Ttc::Pursuit { .. } => TtcKind::Dp,
            Ttc::Pn { .. } => TtcKind::Pn,
        }
    }

    /// Checks every number (finite, in range).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_positive("wheel_max", self.wheel_max)?;
        check_bounded("wheel_max", self.wheel_max)?;
        match self.ttc {
            Ttc::Npi { kp, variable_kp, ti, k, d0, a_v, a_w, .. } => {
                check_gain("ttc.kp", kp)?;
                check_positive("ttc.ti", ti)?;
                check_positive("ttc.k", k)?;
                check_gain("ttc.d0", d0)?;
                check_gain("ttc.a_v", a_v)?;
                check_gain("ttc.a_w", a_w)?;
                if let Some([d1, d2]) = variable_kp {
                    check_positive("ttc.variable_kp", d1)?;
                    check_bounded("ttc.variable_kp", d2)?;
                    if d2 <= d1 {
                        return Err(Error::InvalidParameter {
                            field: "ttc.variable_kp",
                            reason: "needs d_c1 < d_c2",
                        });
                    }
                }
            }
            Ttc::Flc { k_v, k_w } => {
                check_gain("ttc.k_v", k_v)?;
                check_gain("ttc.k_w", k_w)?;
            }
            Ttc::Pursuit { k, a_v, a_w, delta, .. } => {
                check_gain("ttc.k", k)?;
                check_gain("ttc.a_v", a_v)?;
                check_gain("ttc.a_w", a_w)?;
                check_finite("ttc.delta", delta)?;
                if delta.abs() >= core::f64::consts::FRAC_PI_2 {
                    return Err(Error::InvalidParameter {
                        field: "ttc.delta",
                        reason: "must be in (-pi/2, pi/2)",
                    });
                }
            }
            Ttc::Pn { k, n, a_v, a_w, k_eps, .. } => {
                check_gain("ttc.k", k)?;
                check_gain("ttc.n", n)?;
                check_gain("ttc.a_v", a_v)?;
                check_gain("ttc.a_w", a_w)?;
                check_gain("ttc.k_eps", k_eps)?;
            }
        }
        let b = &self.blend;
        for (field, v) in [("blend.k1_min", b.k1_min), ("blend.k2_max", b.k2_max), ("blend.k3_max", b.k3_max)]
        {
            check_finite(field, v)?;
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::InvalidParameter { field, reason: "must be in [0, 1]" });
            }
        }
        check_positive("blend.d_ko", b.d_ko)?;
        check_positive("blend.d_kv", b.d_kv)?;
        check_bounded("blend.d_ko", b.d_ko)?;
        check_bounded("blend.d_kv", b.d_kv)?;
        check_gain("blend.k_oac", b.k_oac)?;
        check_gain("blend.k_vac", b.k_vac)
    }
}

/// The lead angle of deviated pursuit, `δ = π/24` (§7.4 \[S\]).
pub const DP_DELTA: f64 = core::f64::consts::PI / 24.0;

/// The largest magnitude a gain or a distance may have (the products stay far from overflow).
pub const MAX_GAIN: f64 = 1e6;

/// A finite gain in `[0, MAX_GAIN]`.
fn check_gain(field: &'static str, v: f64) -> Result<()> {
    check_finite(field, v)?;
    if v < 0.0 {
        return Err(Error::InvalidParameter { field, reason: "must be >= 0" });
    }
    check_bounded(field, v)
}

/// At most [`MAX_GAIN`].
fn check_bounded(field: &'static str, v: f64) -> Result<()> {
    if v > MAX_GAIN {
        return Err(Error::InvalidParameter { field, reason: "must be at most 1e6" });
    }
    Ok(())
}

/// Which convoy supervisor (formation §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SupervisorMode {
    /// The report's: current pose only, changes applied at once.
    Report,
    /// Look-ahead entry, whole-future exit, rate-limited `p`, `q` (\[N\], default).
    #[default]
    Improved,
}

/// The formation supervisor's parameters (formation §5).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SupervisorParams {
    /// Report or improved mode.
    pub mode: SupervisorMode,
    /// Entry margin `m_in` \[m\] (0.02).
    pub margin_in: f64,
    /// Exit margin `m_out` \[m\] (0.08).
    pub margin_out: f64,
    /// Convoy spacing `Δp` \[m\] (0.8).
    pub spacing: f64,
    /// Entry look-ahead `L_in` \[m\] (0.5, improved mode).
    pub lookahead: f64,
    /// Samples of the entry look-ahead (6).
    pub entry_samples: usize,
    /// Samples of the exit check along the known future (9).
    pub exit_samples: usize,
    /// `|q̇|` limit [m/s] (0.4, improved mode).
    pub q_rate: f64,
    /// `|ṗ|` limit [m/s] (0.3, improved mode).
    pub p_rate: f64,
}

impl Default for SupervisorParams {
    fn default() -> Self {
        Self {
            mode: SupervisorMode::Improved,
            margin_in: 0.02,
            margin_out: 0.08,
            spacing: 0.8,
            lookahead: 0.5,
            entry_samples: 6,
            exit_samples: 9,
            q_rate: 0.4,
            p_rate: 0.3,
        }
    }
}

impl SupervisorParams {
    /// Checks every number.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_gain("supervisor.margin_in", self.margin_in)?;
        check_gain("supervisor.margin_out", self.margin_out)?;
        check_gain("supervisor.spacing", self.spacing)?;
        check_gain("supervisor.lookahead", self.lookahead)?;
        check_positive("supervisor.q_rate", self.q_rate)?;
        check_positive("supervisor.p_rate", self.p_rate)?;
        for (field, n) in
            [("supervisor.entry_samples", self.entry_samples), ("supervisor.exit_samples", self.exit_samples)]
        {
            if !(1..=1000).contains(&n) {
                return Err(Error::InvalidParameter { field, reason: "must be in 1..=1000" });
            }
        }
        Ok(())
    }
}

/// The vehicle priority (stop) rule's parameters (formation §11).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PriorityParams {
    /// Apply the rule (default on; off only for the §18 item 9 sanity check).
    pub enabled: bool,
    /// Act below this clearance `d_prio` \[m\] (0.4).
    pub distance: f64,
    /// The farthest collision point `s_max` \[m\] (1.5).
    pub reach: f64,
    /// Release hysteresis \[m\] (\[N\]; 0 = off, default): a stopped follower moves again only
    /// above `d_prio` + this.
    pub hysteresis: f64,
}

impl Default for PriorityParams {
    fn default() -> Self {
        Self { enabled: true, distance: 0.4, reach: 1.5, hysteresis: 0.0 }
    }
}

impl PriorityParams {
    /// Checks every number.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_gain("priority.distance", self.distance)?;
        check_gain("priority.reach", self.reach)?;
        check_gain("priority.hysteresis", self.hysteresis)
    }
}
