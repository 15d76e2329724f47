//! Batch calls on bare planar models — one integration step or the derivative of `N` rows of
//! `(x, u)` — through the same lane forms the kernels use (8 rows per lane group, AVX2 when the
//! CPU has it) and rayon over chunks of rows: bit for bit [`Integrator::step`] /
//! [`Dynamics::derivative`] row by row, at the speed of the rollout.

use nonholo::error::{Error, Result};
use nonholo::integrate::Integrator;
use nonholo::math::{wrap_angle_lanes, F64Lanes, Lane, Vector2, Vector3};
use nonholo::models::{Dynamics, Unicycle};
use rayon::prelude::*;

use super::kernels::{Isa, RunLanes};
use crate::system::PlanarPlant;

/// Rows per rayon task.
const ROWS_PER_TASK: usize = 4096;
/// Rows per lane group.
const W: usize = 8;

/// What to compute on the rows.
#[derive(Clone, Copy)]
enum Op {
    Step(Integrator, f64),
    Derivative,
}

/// `x⁺` of every row: `xs` and `us` hold `N` rows of 3 and 2 numbers, the result `N` rows of
/// 3. Checked like [`Integrator::step`]: non-finite inputs or results are errors (the first
/// row's), nothing is returned then.
///
/// # Errors
/// [`Error::InvalidParameter`] for mismatched lengths or a bad `dt`, [`Error::NonFinite`]
/// (`state`, `input`, `next state`), [`Error::Unsupported`] for an exact step the model lacks.
pub fn step_rows(
    plant: &PlanarPlant,
    integrator: Integrator,
    xs: &[f64],
    us: &[f64],
    dt: f64,
) -> Result<Vec<f64>> {
    nonholo::error::check_positive("dt", dt)?;
    integrator.check_model(plant)?;
    check_rows(xs, us)?;
    let (out, flags) = run(plant, Op::Step(integrator, dt), xs, us);
    flags.check(true)?;
    Ok(out)
}

/// `f(x, u)` of every row (shapes as [`step_rows`]); finite inputs give finite results.
///
/// # Errors
/// [`Error::InvalidParameter`] for mismatched lengths, [`Error::NonFinite`] for non-finite
/// rows.
pub fn derivative_rows(plant: &PlanarPlant, xs: &[f64], us: &[f64]) -> Result<Vec<f64>> {
    check_rows(xs, us)?;
    let (out, flags) = run(plant, Op::Derivative, xs, us);
    flags.check(false)?;
    Ok(out)
}

fn check_rows(xs: &[f64], us: &[f64]) -> Result<()> {
    if !xs.len().is_multiple_of(3) || !us.len().is_multiple_of(2) || xs.len() / 3 != us.len() / 2 {
        return Err(Error::InvalidParameter { field: "u", reason: "need one input row per state row" });
    }
    Ok(())
}

/// Which of the rows' numbers were not finite, found while the chunks read and wrote them (a
/// separate pass over the inputs and outputs took a third of a 200,000-row call).
#[derive(Clone, Copy, Default)]
struct NonFinite {
    state: bool,
    input: bool,
    output: bool,
}

impl NonFinite {
    fn or(self, other: Self) -> Self {
        Self {
            state: self.state | other.state,
            input: self.input | other.input,
            output: self.output | other.output,
        }
    }

    /// The call's error, in the order of the scalar checks: the state, the input, then (for a
    /// step, `output`) the next state.
    fn check(self, output: bool) -> Result<()> {
        if self.state {
            return Err(Error::NonFinite { field: "state" });
        }
        if self.input {
            return Err(Error::NonFinite { field: "input" });
        }
        if output && self.output {
            return Err(Error::NonFinite { field: "next state" });
        }
        Ok(())
    }
}

/// Every row through [`Chunk`], in parallel chunks; the result and what was not finite.
fn run(plant: &PlanarPlant, op: Op, xs: &[f64], us: &[f64]) -> (Vec<f64>, NonFinite) {
    let mut out = vec![0.0; xs.len()];
    let isa = Isa::detect();
    let chunk = |xs, us, out| {
        let mut flags = NonFinite::default();
        isa.run(Chunk { plant, op, xs, us, out, flags: &mut flags });
        flags
    };
    if xs.len() <= ROWS_PER_TASK * 3 {
        // one task's rows stay on this thread: no pool round trip
        let flags = chunk(xs, us, &mut out);
        return (out, flags);
    }
    let flags = out
        .par_chunks_mut(ROWS_PER_TASK * 3)
        .zip(xs.par_chunks(ROWS_PER_TASK * 3))
        .zip(us.par_chunks(ROWS_PER_TASK * 2))
        .map(|((out, xs), us)| chunk(xs, us, out))
        .reduce(NonFinite::default, NonFinite::or);
    (out, flags)
}

/// One chunk of rows, and where to note what was not finite.
struct Chunk<'a> {
    plant: &'a PlanarPlant,
    op: Op,
    xs: &'a [f64],
    us: &'a [f64],
    out: &'a mut [f64],
    flags: &'a mut NonFinite,
}

impl RunLanes for Chunk<'_> {
    #[inline(always)]
    fn run<const L: usize>(self) {
        let Chunk { plant, op, xs, us, out, flags } = self;
        let n = xs.len() / 3;
        let groups = n / W * W;
        let finite = |v: &[F64Lanes<W>]| v.iter().fold(true, |ok, c| ok & c.all(f64::is_finite));
        let mut bad = NonFinite::default();
        for i in (0..groups).step_by(W) {
            let lane =
                |s: &[f64], k: usize, c: usize| F64Lanes::<W>(core::array::from_fn(|l| s[(i + l) * k + c]));
            let (x, u) = ([lane(xs, 3, 0), lane(xs, 3, 1), lane(xs, 3, 2)], [lane(us, 2, 0), lane(us, 2, 1)]);
            bad.state |= !finite(&x);
            bad.input |= !finite(&u);
            let sc = x[2].sin_cos();
            let next = match op {
                Op::Step(Integrator::Rk4, dt) => Some(Unicycle::rk4_fused_lanes(x, sc, u, dt)),
                Op::Step(Integrator::Euler, dt) => Some(Unicycle::euler_lanes(x, sc, u, dt)),
                Op::Step(Integrator::Exact, _) => None,
                Op::Derivative => Some(Unicycle::kinematics_lanes(sc, u)),
            };
            match next {
                Some(mut v) => {
                    if matches!(op, Op::Step(..)) {
                        v[2] = wrap_angle_lanes(v[2]);
                    }
                    bad.output |= !finite(&v);
                    for l in 0..W {
                        for c in 0..3 {
                            out[(i + l) * 3 + c] = v[c].0[l];
                        }
                    }
                }
                None => (i..i + W).for_each(|r| bad = bad.or(scalar(plant, op, xs, us, out, r))),
            }
        }
        for r in groups..n {
            bad = bad.or(scalar(plant, op, xs, us, out, r));
        }
        *flags = bad;
    }
}

/// Row `r` by the scalar definition; what of it was not finite.
fn scalar(plant: &PlanarPlant, op: Op, xs: &[f64], us: &[f64], out: &mut [f64], r: usize) -> NonFinite {
    let x = Vector3::new(xs[3 * r], xs[3 * r + 1], xs[3 * r + 2]);
    let u = Vector2::new(us[2 * r], us[2 * r + 1]);
    let v = match op {
        Op::Step(integrator, dt) => integrator.step_unchecked(plant, 0.0, &x, &u, dt),
        Op::Derivative => plant.derivative(0.0, &x, &u),
    };
    out[3 * r..3 * r + 3].copy_from_slice(v.as_slice());
    let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());
    NonFinite { state: !finite(x.as_slice()), input: !finite(u.as_slice()), output: !finite(v.as_slice()) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nonholo::math::SplitMix64;
    use nonholo::models::DiffDrive;

    /// The lanes and threads give the scalar numbers bit for bit, for both plants and every
    /// integrator, tails and headings far outside (−π, π] included.
    #[test]
    fn rows_equal_the_scalar_definitions() {
        let mut g = SplitMix64::new(4);
        let n = 2 * ROWS_PER_TASK + 13;
        let xs: Vec<f64> =
            (0..3 * n).map(|i| if i % 3 == 2 { g.range(-40.0, 40.0) } else { g.range(-5.0, 5.0) }).collect();
        let us: Vec<f64> = (0..2 * n).map(|_| g.range(-3.0, 3.0)).collect();
        for plant in
            [PlanarPlant::Unicycle(Unicycle::default()), PlanarPlant::DiffDrive(DiffDrive::default())]
        {
            for integrator in [Integrator::Rk4, Integrator::Euler, Integrator::Exact] {
                let got = step_rows(&plant, integrator, &xs, &us, 0.01).unwrap();
                for r in 0..n {
                    let x = Vector3::new(xs[3 * r], xs[3 * r + 1], xs[3 * r + 2]);
                    let u = Vector2::new(us[2 * r], us[2 * r + 1]);
                    let want = integrator.step(&plant, 0.0, &x, &u, 0.01).unwrap();
                    for c in 0..3 {
                        assert_eq!(
                            got[3 * r + c].to_bits(),
                            want[c].to_bits(),
                            "{plant:?} {integrator:?} row {r}"
                        );
                    }
                }
            }
            let d = derivative_rows(&plant, &xs, &us).unwrap();
            for r in 0..n {
                let x = Vector3::new(xs[3 * r], xs[3 * r + 1], xs[3 * r + 2]);
                let want = plant.derivative(0.0, &x, &Vector2::new(us[2 * r], us[2 * r + 1]));
                assert!((0..3).all(|c| d[3 * r + c].to_bits() == want[c].to_bits()));
            }
        }
        let plant = PlanarPlant::Unicycle(Unicycle::default());
        assert!(step_rows(&plant, Integrator::Rk4, &xs[..3], &us, 0.01).is_err());
        assert_eq!(
            step_rows(&plant, Integrator::Rk4, &[f64::NAN, 0.0, 0.0], &[0.0, 0.0], 0.01),
            Err(Error::NonFinite { field: "state" })
        );
        assert_eq!(
            step_rows(&plant, Integrator::Rk4, &[0.0; 3], &[1e308, 0.0], 1e10),
            Err(Error::NonFinite { field: "next state" })
        );
        // Found wherever they are (a lane group of a later task, the tail), state before input
        // before the next state, for every integrator and the derivative.
        for row in [5, ROWS_PER_TASK + 8, n - 2] {
            for integrator in [Integrator::Rk4, Integrator::Euler, Integrator::Exact] {
                let (mut bad_x, mut bad_u) = (xs.clone(), us.clone());
                bad_x[3 * row + 2] = f64::INFINITY;
                bad_u[2 * row + 1] = f64::NAN;
                let state = Err(Error::NonFinite { field: "state" });
                let input = Err(Error::NonFinite { field: "input" });
                assert_eq!(step_rows(&plant, integrator, &bad_x, &us, 0.01), state, "{row}");
                assert_eq!(step_rows(&plant, integrator, &bad_x, &bad_u, 0.01), state, "{row}");
                assert_eq!(step_rows(&plant, integrator, &xs, &bad_u, 0.01), input, "{row}");
                assert_eq!(derivative_rows(&plant, &bad_x, &us), state, "{row}");
                assert_eq!(derivative_rows(&plant, &xs, &bad_u), input, "{row}");
                let mut big_u = us.clone();
                big_u[2 * row] = 1e308;
                let next = Err(Error::NonFinite { field: "next state" });
                assert_eq!(step_rows(&plant, integrator, &xs, &big_u, 1e10), next, "{row}");
            }
        }
    }
}
