//! Predictions of obstacles whose motion the controller is not told: each moving obstacle's
//! velocity fitted to its observed positions (`docs/nmpc.md`, "Obstacles of unknown motion").

use nonholo::error::{check_finite, check_positive, Error, Result};
use nonholo::obstacles::ObstacleField;

/// The most moving obstacles whose velocity is estimated (the others are predicted at rest).
pub const MAX_TRACKED: usize = 16;

/// Observations kept per obstacle (the fit uses those within the window).
const HISTORY: usize = 32;

/// How [`super::Nmpc`] predicts the moving obstacles along its horizon.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ObstaclePrediction {
    /// Along their known motion (the field's `pose_at` at each stage's time). The default.
    #[default]
    Known,
    /// From their observed positions only: at every step the controller records each moving
    /// obstacle's current position and fits a constant velocity `v̂` (least squares) to the
    /// observations of the last `window` seconds; stage `k` places the obstacle at
    /// `p(t) + v̂ (t_k − t)` and widens its margin by `growth · (t_k − t)` (the prediction's
    /// uncertainty). One observation gives `v̂ = 0`.
    ConstantVelocity {
        /// Length of the fit's window \[s\] (> 0).
        window: f64,
        /// Margin growth along the horizon [m/s] (≥ 0).
        growth: f64,
    },
}

impl ObstaclePrediction {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] / [`Error::NonFinite`] (`prediction.window`,
    /// `prediction.growth`).
    pub fn validate(&self) -> Result<()> {
        if let Self::ConstantVelocity { window, growth } = *self {
            check_positive("prediction.window", window)?;
            check_finite("prediction.growth", growth)?;
            if window > 1e3 {
                return Err(Error::InvalidParameter {
                    field: "prediction.window",
                    reason: "must be at most 1000 s",
                });
            }
            if !(0.0..=1e9).contains(&growth) {
                return Err(Error::InvalidParameter {
                    field: "prediction.growth",
                    reason: "must be in [0, 1e9]",
                });
            }
        }
        Ok(())
    }
}

/// One obstacle's recent observations (a ring).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Track {
    obstacle: usize,
    len: usize,
    next: usize,
    t: [f64; HISTORY],
    p: [[f64; 2]; HISTORY],
}

impl Default for Track {
    fn default() -> Self {
        Self { obstacle: usize::MAX, len: 0, next: 0, t: [0.0; HISTORY], p: [[0.0; 2]; HISTORY] }
    }
}

/// The velocity estimates of the moving obstacles of a field.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Estimator {
    tracks: [Track; MAX_TRACKED],
    count: usize,
    /// The time of the last observation (an earlier one restarts the estimates).
    last: f64,
    /// Each track's velocity at the last observation.
    velocity: [[f64; 2]; MAX_TRACKED],
}

impl Default for Estimator {
    fn default() -> Self {
        Self {
            tracks: [Track::default(); MAX_TRACKED],
            count: 0,
            last: f64::NEG_INFINITY,
            velocity: [[0.0; 2]; MAX_TRACKED],
        }
    }
}

impl Estimator {
    /// Forgets every observation.
    pub fn clear(&mut self) {
        self.count = 0;
        self.last = f64::NEG_INFINITY;
    }

    /// Records the moving obstacles' positions at `t` and refits their velocities over the
    /// last `window` seconds.
    pub fn observe(&mut self, field: &ObstacleField, t: f64, window: f64) {
        if t < self.last {
            self.clear();
        }
        self.last = t;
        for (slot, &i) in field.moving_indices().iter().take(MAX_TRACKED).enumerate() {
            let track = &mut self.tracks[slot];
            if slot >= self.count || track.obstacle != i {
                *track = Track { obstacle: i, ..Track::default() };
            }
            let at = field.pose_at(i, t).position;
            let p = [at[0], at[1]];
            if p.iter().all(|v| v.is_finite()) {
                track.t[track.next] = t;
                track.p[track.next] = p;
                track.next = (track.next + 1) % HISTORY;
                track.len = (track.len + 1).min(HISTORY);
            }
            self.velocity[slot] = fit(track, t, window);
        }
        self.count = field.moving_indices().len().min(MAX_TRACKED);
    }

    /// The estimated velocity of obstacle `i` (`[0, 0]` when it is not tracked).
    pub fn velocity_of(&self, i: usize) -> [f64; 2] {
        self.tracks[..self.count]
            .iter()
            .position(|tr| tr.obstacle == i)
            .map_or([0.0; 2], |s| self.velocity[s])
    }
}

/// The least-squares slope of the observations within `window` of `t` (0 with fewer than two,
/// or when they are all at one time).
fn fit(track: &Track, t: f64, window: f64) -> [f64; 2] {
    let used = |k: usize| track.t[k] >= t - window;
    let (mut n, mut st, mut sp) = (0.0, 0.0, [0.0; 2]);
    for k in (0..track.len).filter(|&k| used(k)) {
        n += 1.0;
        st += track.t[k];
        sp[0] += track.p[k][0];
        sp[1] += track.p[k][1];
    }
    if n < 2.0 {
        return [0.0; 2];
    }
    let (tm, pm) = (st / n, [sp[0] / n, sp[1] / n]);
    let (mut stt, mut stp) = (0.0, [0.0; 2]);
    for k in (0..track.len).filter(|&k| used(k)) {
        let dt = track.t[k] - tm;
        stt += dt * dt;
        stp[0] += dt * (track.p[k][0] - pm[0]);
        stp[1] += dt * (track.p[k][1] - pm[1]);
    }
    if stt <= 0.0 {
        return [0.0; 2];
    }
    let v = [stp[0] / stt, stp[1] / stt];
    if v.iter().all(|x| x.is_finite()) {
        v
    } else {
        [0.0; 2]
    }
}
