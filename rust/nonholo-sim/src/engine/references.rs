//! References as the engine samples them: [`SampledAt`], one step's memo of a reference, and
//! [`Shifted`], an environment's time offset and position offset of it.

use std::cell::Cell;

use nonholo::math::Vector2;
use nonholo::reference::{RefSample, Reference};
use serde::{Deserialize, Serialize};

/// One memoised `(time bits, sample)` of [`SampledAt`], empty until asked for.
type Memo = Cell<Option<(u64, RefSample<f64>)>>;

/// How many times besides the step time [`SampledAt`] remembers: the torque cascade's central
/// difference asks for `r(t ± ε)` (two), the lean-aware chord for four more.
const EXTRA_TIMES: usize = 6;

/// A reference with its samples memoised for one step: every environment of a step asks for
/// `r(t)`, and controllers that differentiate numerically also for a few other times that are
/// the same for every environment (`t ± ε`), so the batch samples each of them once per step
/// and chunk instead of once per environment. The sample at the step time `t` is taken at
/// construction; up to [`EXTRA_TIMES`] other times (keyed by their bits) are remembered as they
/// are first asked for, later ones are delegated. A memoised value is the number the reference
/// returned for exactly that time, so results are unchanged. Single-threaded (one per chunk
/// and step): the memo is a set of [`Cell`]s.
pub(crate) struct SampledAt<'a, R> {
    inner: &'a R,
    t: f64,
    sample: RefSample<f64>,
    /// `(time bits, sample)` of the other times asked for, in order of first request.
    extra: [Memo; EXTRA_TIMES],
}

impl<'a, R: Reference<f64>> SampledAt<'a, R> {
    pub(crate) fn new(inner: &'a R, t: f64) -> Self {
        Self { inner, t, sample: inner.sample(t), extra: Default::default() }
    }

    /// The cached sample `r(t)`.
    pub(crate) fn cached(&self) -> &RefSample<f64> {
        &self.sample
    }
}

impl<R: Reference<f64>> Reference<f64> for SampledAt<'_, R> {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<f64> {
        let bits = t.to_bits();
        if bits == self.t.to_bits() {
            return self.sample;
        }
        for slot in &self.extra {
            match slot.get() {
                Some((b, s)) if b == bits => return s,
                Some(_) => {}
                None => {
                    let s = self.inner.sample(t);
                    slot.set(Some((bits, s)));
                    return s;
                }
            }
        }
        self.inner.sample(t)
    }
}

/// A shift of a reference in time and space: `r'(t) = r(t + time_offset) + offset`
/// (a per-environment phase, e.g. robots on one circle at different phases).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Shift {
    /// Added to the time before sampling \[s\].
    pub time_offset: f64,
    /// Added to the sampled position \[m\].
    pub offset: [f64; 2],
}

impl Shift {
    /// True for the identity shift (then references are sampled unshifted, bit for bit).
    pub fn is_identity(&self) -> bool {
        self.time_offset == 0.0 && self.offset == [0.0, 0.0]
    }

    /// Checks that both parts are finite.
    ///
    /// # Errors
    /// [`nonholo::error::Error::NonFinite`] naming `time_offset` or `offset`.
    pub fn validate(&self) -> nonholo::error::Result<()> {
        nonholo::error::check_finite("time_offset", self.time_offset)?;
        nonholo::error::check_finite("offset", self.offset[0])?;
        nonholo::error::check_finite("offset", self.offset[1])?;
        Ok(())
    }

    /// The two shifts applied one after the other (offsets and times add).
    pub fn then(self, other: Shift) -> Shift {
        Shift {
            time_offset: self.time_offset + other.time_offset,
            offset: [self.offset[0] + other.offset[0], self.offset[1] + other.offset[1]],
        }
    }
}

/// A reference shifted by a [`Shift`]: velocity and acceleration are those of the inner
/// reference at the shifted time.
#[derive(Debug, Clone, Copy)]
pub struct Shifted<R> {
    /// The reference.
    pub inner: R,
    /// The shift.
    pub shift: Shift,
}

impl<R: Reference<f64>> Reference<f64> for Shifted<R> {
    #[inline]
    fn sample(&self, t: f64) -> RefSample<f64> {
        let s = self.inner.sample(t + self.shift.time_offset);
        RefSample { pos: s.pos + Vector2::new(self.shift.offset[0], self.shift.offset[1]), ..s }
    }
}
