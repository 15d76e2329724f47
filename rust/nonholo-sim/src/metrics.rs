//! Metrics: pure functions over sampled signals and recorded [`Trajectory`]s.
//!
//! The statistics follow spec `spherical.md` §8: for samples `z_k`, `k = 0…N−1`, on the uniform
//! grid of the whole run (transients included),
//!
//! $$\mathrm{RMS} = \sqrt{\tfrac1N\textstyle\sum_k z_k^2},\qquad
//!   \mathrm{MAE} = \tfrac1N\textstyle\sum_k |z_k|,\qquad
//!   \mathrm{MSE} = \tfrac1N\textstyle\sum_k z_k^2 = \mathrm{RMS}^2 .$$
//!
//! Conventions: a *mean* over no samples is `NaN` (like NumPy), a *sum* over no samples is `0`.
//! "Never" (a run that does not settle) is `f64::INFINITY`. In JSON both become `null`.
//!
//! [`trajectory_metrics`] collects every metric of one environment under stable keys;
//! [`batch_metrics`] does it for all environments of a batch.
//!
//! ```
//! use nonholo_sim::metrics::{mae, mse, rms};
//! let z = [3.0, -4.0];
//! assert_eq!(mse(&z), 12.5);
//! assert!((rms(&z) - 12.5f64.sqrt()).abs() < 1e-15);
//! assert_eq!(mae(&z), 3.5);
//! ```

use std::cmp::Ordering;
use std::collections::BTreeMap;

use nonholo::error::{check_positive, Result};
use serde::{Deserialize, Serialize};

use crate::engine::Trajectory;

/// Mean squared value, $\tfrac1N\sum_k z_k^2$ (`NaN` for an empty slice).
pub fn mse(z: &[f64]) -> f64 {
    if z.is_empty() {
        return f64::NAN;
    }
    z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64
}

/// Root mean square, $\sqrt{\tfrac1N\sum_k z_k^2}$, computed as `mse(z).sqrt()` so that
/// `rms² = mse` to rounding (`NaN` for an empty slice).
pub fn rms(z: &[f64]) -> f64 {
    mse(z).sqrt()
}

/// Mean absolute value, $\tfrac1N\sum_k |z_k|$ (`NaN` for an empty slice). Always `≤ rms(z)`.
pub fn mae(z: &[f64]) -> f64 {
    if z.is_empty() {
        return f64::NAN;
    }
    z.iter().map(|v| v.abs()).sum::<f64>() / z.len() as f64
}

/// Largest absolute value, $\max_k |z_k|$ (`NaN` for an empty slice or if any sample is NaN).
pub fn max_abs(z: &[f64]) -> f64 {
    if z.is_empty() {
        return f64::NAN;
    }
    // Unlike `f64::max`, propagate NaN: a NaN sample must not hide behind a finite maximum.
    z.iter().fold(0.0, |m: f64, v| if m.is_nan() || v.is_nan() { f64::NAN } else { m.max(v.abs()) })
}

/// Settling time: the first sample time `t_k` from which `err_norm` stays strictly below
/// `threshold` until the end of the run,
///
/// $$t_s = \min\{\,t_k : \|e_j\| < \varepsilon\ \ \forall j \ge k\,\}.$$
///
/// Returns `t[0]` if the signal starts (and stays) below the threshold, `f64::INFINITY` if the
/// last sample is not below it (never settled; a NaN sample counts as not below), and `NaN` for
/// empty series.
///
/// ```
/// use nonholo_sim::metrics::settling_time;
/// let t = [0.0, 1.0, 2.0, 3.0];
/// assert_eq!(settling_time(&t, &[1.0, 0.01, 0.2, 0.01], 0.05), 3.0);
/// assert_eq!(settling_time(&t, &[1.0, 0.5, 0.2, 0.1], 0.05), f64::INFINITY);
/// ```
///
/// # Panics
/// If `t` and `err_norm` have different lengths.
pub fn settling_time(t: &[f64], err_norm: &[f64], threshold: f64) -> f64 {
    assert_eq!(t.len(), err_norm.len(), "settling_time: t and err_norm lengths differ");
    if t.is_empty() {
        return f64::NAN;
    }
    // The last sample not strictly below the threshold (NaN included); settled right after it.
    let below = |e: &f64| e.partial_cmp(&threshold) == Some(Ordering::Less);
    let settled_from = err_norm.iter().rposition(|e| !below(e)).map_or(0, |k| k + 1);
    t.get(settled_from).copied().unwrap_or(f64::INFINITY)
}

/// Reach time: the first sample time at which `err_norm` is strictly below `threshold`
/// (how fast the start-up error is removed, whatever happens later, e.g. near obstacles),
///
/// $$t_r = \min\{\,t_k : \|e_k\| < \varepsilon\,\}.$$
///
/// `f64::INFINITY` if no sample is below it, `NaN` for empty series.
///
/// ```
/// use nonholo_sim::metrics::reach_time;
/// let t = [0.0, 1.0, 2.0, 3.0];
/// assert_eq!(reach_time(&t, &[1.0, 0.01, 0.2, 0.01], 0.05), 1.0);
/// assert_eq!(reach_time(&t, &[1.0, 0.5, 0.2, 0.1], 0.05), f64::INFINITY);
/// ```
///
/// # Panics
/// If `t` and `err_norm` have different lengths.
pub fn reach_time(t: &[f64], err_norm: &[f64], threshold: f64) -> f64 {
    assert_eq!(t.len(), err_norm.len(), "reach_time: t and err_norm lengths differ");
    if t.is_empty() {
        return f64::NAN;
    }
    let below = |e: &f64| e.partial_cmp(&threshold) == Some(Ordering::Less);
    err_norm.iter().position(below).map_or(f64::INFINITY, |k| t[k])
}

/// Control effort of an input series, $\sum_k \|u_k\|^2\,\Delta t$ (a left Riemann sum of
/// $\int \|u\|^2 dt$; `0` for an empty series).
///
/// `u` holds the inputs row after row (`T × nu`, any `nu`: only the squares are summed).
pub fn control_effort(u: &[f64], dt: f64) -> f64 {
    u.iter().map(|v| v * v).sum::<f64>() * dt
}

/// RMS of the input increments, $\sqrt{\tfrac{1}{T-1}\sum_{k=1}^{T-1}\|u_k - u_{k-1}\|^2}$,
/// for `u` stored row after row (`T × nu`). `NaN` with fewer than two rows.
///
/// # Panics
/// If `nu == 0` or `u.len()` is not a multiple of `nu`.
pub fn delta_u_rms(u: &[f64], nu: usize) -> f64 {
    assert!(nu > 0 && u.len().is_multiple_of(nu), "delta_u_rms: u.len() must be a multiple of nu > 0");
    let rows = u.len() / nu;
    if rows < 2 {
        return f64::NAN;
    }
    let sum: f64 = u
        .chunks_exact(nu)
        .zip(u.chunks_exact(nu).skip(1))
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum::<f64>())
        .sum();
    (sum / (rows - 1) as f64).sqrt()
}

/// Settings of [`trajectory_metrics`]. In scenario files: the optional `[metrics]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricSettings {
    /// Threshold `ε` \[m\] on the tracking-error norm for [`settling_time`] (> 0). Default 0.05 m.
    pub settle_threshold: f64,
}

impl Default for MetricSettings {
    fn default() -> Self {
        Self { settle_threshold: 0.05 }
    }
}

impl MetricSettings {
    /// Checks that `settle_threshold` is finite and positive.
    ///
    /// # Errors
    /// [`nonholo::error::Error::InvalidParameter`] / [`nonholo::error::Error::NonFinite`]
    /// naming `settle_threshold`.
    pub fn validate(&self) -> Result<()> {
        check_positive("settle_threshold", self.settle_threshold)?;
        Ok(())
    }
}

/// Every metric of robot `robot` of `traj` (robot `env · K + agent`, see
/// [`Trajectory::robot`]; with one agent per environment, the environment), under stable keys:
///
/// | key | meaning |
/// | --- | --- |
/// | `rms_ex`, `rms_ey`, `mae_ex`, `mae_ey`, `mse_ex`, `mse_ey` | [`rms`], [`mae`], [`mse`] of the tracking-error components `e = r − p` (all `T + 1` samples) \[m, m²\] |
/// | `max_ex`, `max_ey` | [`max_abs`] of each error component \[m\] |
/// | `final_error` | `‖e‖` at the last sample \[m\] |
/// | `max_error` | largest `‖e‖` over the run \[m\] |
/// | `settling_time` | [`settling_time`] of `‖e‖` with [`MetricSettings::settle_threshold`] \[s\] (`inf` = never) |
/// | `reach_time` | [`reach_time`] of `‖e‖` with the same threshold: first time below it \[s\] (`inf` = never) |
/// | `rms_<n>`, `mae_<n>`, `mse_<n>`, `max_<n>` | the same statistics of input component `n` for every name in [`Trajectory::input_names`] (`v`, `omega`, …; `T` samples) |
/// | `control_effort` | [`control_effort`] of the inputs with the trajectory's sample period |
/// | `delta_u_rms` | [`delta_u_rms`] of the inputs |
/// | `halted` | `1` if the simulator halted this robot, else `0` |
/// | `min_clearance`, `collisions`, `time_in_collision` | the obstacle monitor's smallest clearance of the robot disc \[m\] (`inf` without obstacles), contact onsets and time in contact \[s\] |
/// | `min_robot_clearance`, `robot_collisions`, `time_in_robot_collision` | the same between this robot and the other robots of its environment (only with several agents per environment) |
///
/// The error is the one the simulator recorded ([`Trajectory::err`]), i.e. of the point each
/// controller tracks (the look-ahead point for feedback linearisation). A thinned trajectory
/// (`stride > 1`) gives the statistics of the recorded samples.
///
/// `settings` is used as given (call [`MetricSettings::validate`] first; a threshold `≤ 0`
/// simply never settles).
///
/// # Panics
/// If `robot >= traj.n_robots()` or the trajectory's buffers are inconsistent with its shape.
pub fn trajectory_metrics(
    traj: &Trajectory,
    robot: usize,
    settings: &MetricSettings,
) -> BTreeMap<String, f64> {
    let n = traj.n_robots();
    assert!(robot < n, "trajectory_metrics: robot {robot} out of range (n_robots = {n})");
    let ex = traj.error_series(robot, 0);
    let ey = traj.error_series(robot, 1);
    let norm: Vec<f64> = ex.iter().zip(&ey).map(|(x, y)| x.hypot(*y)).collect();
    let inputs: Vec<Vec<f64>> = (0..traj.nu).map(|i| traj.input_series(robot, i)).collect();
    // Inputs of this environment, row after row (T × nu).
    let u: Vec<f64> = (0..traj.steps()).flat_map(|k| inputs.iter().map(move |s| s[k])).collect();
    let halted = traj.halts.iter().any(|h| traj.robot(h.env, h.agent) == robot);

    let mut m = BTreeMap::new();
    // One line per metric; keys are part of the public interface (JSON reports, Python).
    put_stats(&mut m, "ex", &ex);
    put_stats(&mut m, "ey", &ey);
    put(&mut m, "final_error", norm.last().copied().unwrap_or(f64::NAN));
    put(&mut m, "max_error", max_abs(&norm));
    put(&mut m, "settling_time", settling_time(&traj.t, &norm, settings.settle_threshold));
    put(&mut m, "reach_time", reach_time(&traj.t, &norm, settings.settle_threshold));
    for (name, series) in traj.input_names.iter().zip(&inputs) {
        put_stats(&mut m, name, series);
    }
    put(&mut m, "control_effort", control_effort(&u, traj.dt));
    put(&mut m, "delta_u_rms", if traj.nu > 0 { delta_u_rms(&u, traj.nu) } else { f64::NAN });
    put(&mut m, "halted", if halted { 1.0 } else { 0.0 });
    // Collision monitoring (every step, not only recorded samples); no obstacles: ∞, 0, 0.
    let contacts = traj.contacts.as_ref();
    put(&mut m, "min_clearance", contacts.map_or(f64::INFINITY, |c| c.min_clearance[robot]));
    put(&mut m, "collisions", contacts.map_or(0.0, |c| c.collisions[robot] as f64));
    put(&mut m, "time_in_collision", contacts.map_or(0.0, |c| c.time_in_collision[robot]));
    if let Some(c) = traj.robot_contacts.as_ref() {
        put(&mut m, "min_robot_clearance", c.min_clearance[robot]);
        put(&mut m, "robot_collisions", c.collisions[robot] as f64);
        put(&mut m, "time_in_robot_collision", c.time_in_collision[robot]);
    }
    m
}

/// [`trajectory_metrics`] of every robot of `traj`, in robot order (environments, then agents).
pub fn batch_metrics(traj: &Trajectory, settings: &MetricSettings) -> Vec<BTreeMap<String, f64>> {
    (0..traj.n_robots()).map(|robot| trajectory_metrics(traj, robot, settings)).collect()
}

fn put(m: &mut BTreeMap<String, f64>, key: &str, value: f64) {
    m.insert(key.to_owned(), value);
}

/// `rms_<name>`, `mae_<name>`, `mse_<name>`, `max_<name>` of one signal.
fn put_stats(m: &mut BTreeMap<String, f64>, name: &str, z: &[f64]) {
    put(m, &format!("rms_{name}"), rms(z));
    put(m, &format!("mae_{name}"), mae(z));
    put(m, &format!("mse_{name}"), mse(z));
    put(m, &format!("max_{name}"), max_abs(z));
}
