//! `FuzzyEngine`: the formation method's three Mamdani controllers (`nonholo::fuzzy`), batched.

use nonholo::fuzzy::{Defuzz, FormationTable, FuzzySet, TabulatedMamdani, ANY};
use pyo3::prelude::*;

use crate::convert::{detached_for, par_map, rows, rows_out, F64Array, Rows};
use crate::errors::{core_err, ParameterError};

/// The table names, as Python spells them.
const TABLES: [(&str, FormationTable); 3] = [
    ("tracking", FormationTable::Tracking),
    ("obstacle_avoiding", FormationTable::ObstacleAvoiding),
    ("vehicle_avoiding", FormationTable::VehicleAvoiding),
];

/// A Mamdani fuzzy engine of the leader–follower formation method (spec formation §7.2, §8,
/// §9; see docs/fuzzy.md): ``"tracking"`` ``(d, alpha) -> (v_c, omega_c)``,
/// ``"obstacle_avoiding"`` ``(d_TO, theta_TO) -> omega'`` and ``"vehicle_avoiding"``
/// ``(d_TV, v_ap, theta_TV) -> omega'``. AND and implication are min, aggregation max; the
/// centroid is taken on ``points`` uniform points of the output universe extended by
/// ``extend`` on each side (``defuzz="grid"``, the spec's 361 and 0.4) or exactly
/// (``defuzz="exact"``), then clipped to the universe; 0 when no rule fires. On grids of up to
/// 4097 points the grid sums are tabulated once per set (the same centroid to rounding,
/// docs/fuzzy.md "Tabulated grid sums").
#[pyclass(module = "nonholo._native", name = "FuzzyEngine", frozen, skip_from_py_object)]
pub(crate) struct PyFuzzyEngine {
    table: &'static str,
    engine: TabulatedMamdani<f64>,
}

#[pymethods]
impl PyFuzzyEngine {
    #[new]
    #[pyo3(signature = (table = "tracking", defuzz = "grid", points = 361, extend = 0.4))]
    fn new(
        table: &str,
        defuzz: &str,
        #[pyo3(from_py_with = crate::convert::saturating_int)] points: i64,
        extend: f64,
    ) -> PyResult<Self> {
        let Some(&(name, which)) = TABLES.iter().find(|(n, _)| *n == table) else {
            return Err(ParameterError::new_err(format!(
                "`table`: unknown fuzzy table {table:?}, expected one of \"tracking\", \"obstacle_avoiding\", \"vehicle_avoiding\""
            )));
        };
        let defuzz = match defuzz {
            "grid" => Defuzz::Grid {
                points: usize::try_from(points).map_err(|_| {
                    ParameterError::new_err(format!("`points`: must be in 2..=100001, got {points}"))
                })?,
                extend,
            },
            "exact" => Defuzz::Exact { extend },
            other => {
                return Err(ParameterError::new_err(format!(
                    "`defuzz`: unknown defuzzification {other:?}, expected \"grid\" or \"exact\""
                )))
            }
        };
        Ok(Self { table: name, engine: TabulatedMamdani::new(which.engine_with(defuzz).map_err(core_err)?) })
    }

    /// The table's name.
    #[getter]
    fn table(&self) -> &'static str {
        self.table
    }

    /// Number of inputs.
    #[getter]
    fn n_inputs(&self) -> usize {
        self.engine.engine().inputs().len()
    }

    /// Number of outputs.
    #[getter]
    fn n_outputs(&self) -> usize {
        self.engine.engine().outputs().len()
    }

    /// The inputs' universes ``[(lo, hi), ...]``.
    #[getter]
    fn input_universes(&self) -> Vec<(f64, f64)> {
        self.engine.engine().inputs().iter().map(|v| v.universe()).collect()
    }

    /// The outputs' universes ``[(lo, hi), ...]``.
    #[getter]
    fn output_universes(&self) -> Vec<(f64, f64)> {
        self.engine.engine().outputs().iter().map(|v| v.universe()).collect()
    }

    /// The inputs' sets, per input ``[("tri" | "trap", (a, b, c, d)), ...]`` (a triangle's
    /// peak repeated: ``(a, b, b, c)``), in rule-index order.
    #[getter]
    fn input_sets(&self) -> Vec<Vec<(&'static str, Corners)>> {
        self.engine.engine().inputs().iter().map(|v| sets(v.sets())).collect()
    }

    /// The outputs' sets, as :attr:`input_sets`.
    #[getter]
    fn output_sets(&self) -> Vec<Vec<(&'static str, Corners)>> {
        self.engine.engine().outputs().iter().map(|v| sets(v.sets())).collect()
    }

    /// Whether each input is clamped into its universe.
    #[getter]
    fn input_clamped(&self) -> Vec<bool> {
        self.engine.engine().inputs().iter().map(|v| v.clamps()).collect()
    }

    /// The rules ``[(antecedent, consequent), ...]``: per input / output the set index, or
    /// ``None`` where the input takes no part / the output is not set.
    #[getter]
    fn rules(&self) -> Vec<RuleIndices> {
        let pick = |sets: &[u8], n: usize| sets[..n].iter().map(|&s| (s != ANY).then_some(s)).collect();
        let (n_in, n_out) = (self.engine.engine().inputs().len(), self.engine.engine().outputs().len());
        self.engine.engine().rules().iter().map(|r| (pick(&r.when, n_in), pick(&r.then, n_out))).collect()
    }

    /// The crisp outputs for ``x``: ``(n_inputs,)`` gives ``(n_outputs,)``, ``(N, n_inputs)``
    /// gives ``(N, n_outputs)`` (from 64 rows the GIL is released; large batches run in parallel).
    fn infer<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
        match self.engine.engine().inputs().len() {
            2 => infer_rows(py, &self.engine, rows::<2>(x, "x")?),
            _ => infer_rows(py, &self.engine, rows::<3>(x, "x")?),
        }
    }

    fn __repr__(&self) -> String {
        format!("FuzzyEngine({:?}, defuzz={:?})", self.table, self.engine.engine().defuzz())
    }
}

/// `engine` on every row of `r` (in parallel, the GIL released), shaped like the input.
fn infer_rows<'py, const N: usize>(
    py: Python<'py>,
    engine: &TabulatedMamdani<f64>,
    r: Rows<N>,
) -> PyResult<F64Array<'py>> {
    let n_out = engine.engine().outputs().len();
    let ys = detached_for(py, r.rows.len(), || par_map(&r.rows, |x| engine.infer(x.as_slice())))?;
    let mut out = Vec::with_capacity(r.rows.len() * n_out);
    for y in ys {
        out.extend_from_slice(&y.map_err(core_err)?[..n_out]);
    }
    rows_out(py, out, r.rows.len(), &[n_out], r.batched)
}

/// A rule as set indices per input and per output (`None`: not part of the rule).
type RuleIndices = (Vec<Option<u8>>, Vec<Option<u8>>);

/// A set's corners `(a, b, c, d)` (a Python tuple).
type Corners = (f64, f64, f64, f64);

/// Sets as `(kind, corners)`.
fn sets(sets: &[FuzzySet<f64>]) -> Vec<(&'static str, Corners)> {
    sets.iter()
        .map(|s| {
            let [a, b, c, d] = s.corners();
            (if matches!(s, FuzzySet::Triangle { .. }) { "tri" } else { "trap" }, (a, b, c, d))
        })
        .collect()
}

pub(crate) fn register_fuzzy(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFuzzyEngine>()
}
