//! Explicit MPC from Python: `ExplicitMpc` (the explicit law of spec `mpc-apf.md` §10:
//! build, point location §11.1, JSON / compact binary storage §10.5).
//!
//! Thin: every number comes from `nonholo_mpc::explicit` and the no_std evaluator
//! `nonholo::explicit::ExplicitLaw`; this module converts and maps errors.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict};

use nonholo::explicit::format::ExplicitLawBuf;
use nonholo::explicit::{DecodeError, Fallback, PiecewiseAffineLaw};
use nonholo_mpc::explicit::{
    build, BuildError, BuildOutput, BuildSettings, BuildSpec, BuildStats, ExplicitMpcLaw, ExplicitProblem,
    LawIoError, Progress,
};

use crate::convert::{array, detached, finite, rows, rows_out, type_name};
use crate::errors::{ParameterError, SolverError, UnsupportedError};
use crate::linear_mpc::{limits_as_table, PyLinearMpc, MAX_HORIZON};
use crate::models::fr;
use crate::spec::{from_checked_kwargs, ArrayField, Dim};

/// The array-valued settings of `ExplicitMpc.build`.
const BUILD_ARRAYS: &[ArrayField] = &[
    ("q", &[Dim::Fixed(3)]),
    ("r", &[Dim::Fixed(2)]),
    ("p", &[Dim::Fixed(3)]),
    ("u_min", &[Dim::Fixed(2)]),
    ("u_max", &[Dim::Fixed(2)]),
    ("box_lo", &[Dim::Fixed(3)]),
    ("box_hi", &[Dim::Fixed(3)]),
];

/// Region code of `evaluate` for a point outside the parameter box.
const OUTSIDE_BOX: i64 = -1;
/// Region code of `evaluate` for a point in the box but in no region.
const NOT_COVERED: i64 = -2;

fn io_err(e: LawIoError) -> PyErr {
    match e {
        LawIoError::Io(e) => PyErr::from(e),
        e => ParameterError::new_err(e.to_string()),
    }
}

fn decode_err(e: DecodeError) -> PyErr {
    ParameterError::new_err(e.to_string())
}

fn build_err(e: BuildError) -> PyErr {
    match e {
        BuildError::InvalidParameter { .. } | BuildError::Condensed(_) => {
            ParameterError::new_err(e.to_string())
        }
        BuildError::Oracle { .. } | BuildError::TooManyRegions(_) => SolverError::new_err(e.to_string()),
    }
}

/// Marker payload of the unwind that cancels a build from its progress callback.
struct Cancelled;

/// Runs the build on a worker thread with the GIL released; the calling thread waits, checks
/// for signals (Ctrl-C) every 50 ms and forwards progress to `progress` (or prints it). A
/// Python exception (from the callback or `KeyboardInterrupt`) cancels the build at its next
/// stored region and is raised; nothing is left running.
fn build_with_progress(
    py: Python<'_>,
    problem: &ExplicitProblem,
    settings: &BuildSettings,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<BuildOutput> {
    let progress = progress.filter(|p| !p.is_none());
    if let Some(p) = progress {
        if !(p.is_callable() || p.cast::<PyBool>().is_ok()) {
            return Err(UnsupportedError::new_err(format!(
                "`progress` must be a callable, True/False or None, got {}",
                type_name(p)
            )));
        }
    }
    let print = progress.is_some_and(|p| p.cast::<PyBool>().is_ok_and(|b| b.is_true()));
    let callback = progress.filter(|p| p.is_callable());
    let abort = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<Progress>();
    std::thread::scope(|s| {
        let abort = &abort;
        let worker = s.spawn(move || {
            catch_unwind(AssertUnwindSafe(|| {
                build(problem, settings, |p| {
                    if abort.load(Ordering::Relaxed) {
                        std::panic::resume_unwind(Box::new(Cancelled));
                    }
                    let _ = tx.send(p);
                })
            }))
        });
        let mut rx = Some(rx);
        let mut pending: Option<PyErr> = None;
        let mut last_print = Instant::now();
        let mut latest: Option<Progress> = None;
        while let Some(r) = rx.take() {
            let (msg, r) = py.detach(move || (r.recv_timeout(Duration::from_millis(50)), r));
            let disconnected = matches!(msg, Err(mpsc::RecvTimeoutError::Disconnected));
            if !disconnected {
                rx = Some(r);
            }
            if pending.is_some() {
                continue;
            }
            let step: PyResult<()> = (|| {
                py.check_signals()?;
                if let Ok(p) = msg {
                    latest = Some(p);
                    if let Some(cb) = callback {
                        let d = PyDict::new(py);
                        d.set_item("regions", p.regions)?;
                        d.set_item("queued", p.queued)?;
                        d.set_item("visited", p.visited)?;
                        cb.call1((d,))?;
                    } else if print && last_print.elapsed() >= Duration::from_millis(500) {
                        last_print = Instant::now();
                        print_progress(py, &p, false)?;
                    }
                }
                Ok(())
            })();
            if let Err(e) = step {
                abort.store(true, Ordering::Relaxed);
                pending = Some(e);
            }
        }
        let joined = worker.join();
        if let Some(e) = pending {
            return Err(e);
        }
        let out = match joined {
            Ok(Ok(r)) => r.map_err(build_err)?,
            Ok(Err(p)) | Err(p) => {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".to_string());
                return Err(SolverError::new_err(format!("internal error in the explicit-MPC build: {msg}")));
            }
        };
        if print {
            let p = latest.unwrap_or(Progress { regions: out.law.regions.len(), queued: 0, visited: 0 });
            print_progress(py, &Progress { regions: out.law.regions.len(), ..p }, true)?;
        }
        Ok(out)
    })
}

/// One progress line on `sys.stderr`.
fn print_progress(py: Python<'_>, p: &Progress, done: bool) -> PyResult<()> {
    let stderr = py.import("sys")?.getattr("stderr")?;
    let line = if done {
        format!("explicit MPC build: done, {} regions\n", p.regions)
    } else {
        format!("explicit MPC build: {} regions, {} queued, {} visited\n", p.regions, p.queued, p.visited)
    };
    stderr.call_method1("write", (line,))?;
    Ok(())
}

/// An explicit MPC law (spec ``mpc-apf.md`` §10–§11): the piecewise-affine
/// ``u*(e) = F_i e + g_i`` on critical regions ``{e : H_i e ≤ k_i}`` covering the parameter
/// box, built off line (``ExplicitMpc.build``) for the condensed QP of one operating point
/// ``(v_r, omega_r)``. ``evaluate`` locates the region (ordered table scan, §11.1) in the compact
/// binary form that the no_std core evaluates. A law loaded from a ``.bin`` file holds only
/// the evaluation data (no active sets, Chebyshev balls or problem weights).
#[pyclass(module = "nonholo._native", name = "ExplicitMpc", frozen)]
pub struct PyExplicitMpc {
    /// The full law (built, or loaded from JSON).
    law: Option<ExplicitMpcLaw>,
    /// The binary form every evaluation uses.
    buf: ExplicitLawBuf<3, 2>,
    stats: Option<BuildStats>,
}

impl PyExplicitMpc {
    fn from_law(law: ExplicitMpcLaw, stats: Option<BuildStats>) -> PyResult<Self> {
        let bytes = law.to_binary().map_err(io_err)?;
        let buf = ExplicitLawBuf::from_vec(bytes).map_err(decode_err)?;
        Ok(Self { law: Some(law), buf, stats })
    }

    fn from_binary(bytes: Vec<u8>) -> PyResult<Self> {
        Ok(Self { law: None, buf: ExplicitLawBuf::from_vec(bytes).map_err(decode_err)?, stats: None })
    }

    fn full(&self, what: &str) -> PyResult<&ExplicitMpcLaw> {
        self.law.as_ref().ok_or_else(|| {
            UnsupportedError::new_err(format!(
                "{what} needs the full law; this one was loaded from the compact binary form, which holds \
                 only the evaluation data (load the .json file instead)"
            ))
        })
    }

    /// `(H_i, k_i)` of every region, from the binary view.
    fn halfspaces(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        let v = self.buf.view();
        (0..v.n_regions())
            .map(|i| {
                let rows = v.region_rows(i).unwrap_or(0..0);
                let mut h = Vec::with_capacity(3 * rows.len());
                let mut k = Vec::with_capacity(rows.len());
                for j in rows {
                    if let Some((a, b)) = v.row(j) {
                        h.extend_from_slice(&a);
                        k.push(b);
                    }
                }
                (h, k)
            })
            .collect()
    }
}

#[pymethods]
impl PyExplicitMpc {
    /// Builds the explicit law (spec §10.2) of the problem given by keywords — the same names
    /// as the Rust ``BuildSpec``: ``v_r`` (0.45), ``omega_r`` (-0.3), ``period`` (0.02),
    /// ``horizon`` (10), ``q``, ``r``, ``p``, ``u_min``, ``u_max`` (the spec's), ``limits``
    /// (``{"v_min", "v_max", "omega_max"}`` or a 3-sequence; when given, the box is their §9.1
    /// mapping at ``(v_r, omega_r)``), ``box_lo``, ``box_hi``, ``discretization``, and the
    /// builder's ``eps_step``, ``r_min``, ``tol_in``, ``tol_red``, ``facet_min_radius``,
    /// ``perturbation``, ``repair_step``, ``coverage_samples``, ``max_coverage_rounds``,
    /// ``max_regions``, ``seed``. ``progress`` is ``None``, ``True`` (print a line every 0.5 s
    /// on stderr) or a callable receiving ``{"regions", "queued", "visited"}``; an exception it
    /// raises, or Ctrl-C, cancels the build. The GIL is released while building.
    #[staticmethod]
    #[pyo3(signature = (*, progress = None, **settings))]
    fn build(
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let kw = PyDict::new(py);
        if let Some(s) = settings {
            kw.update(s.as_mapping())?;
        }
        limits_as_table(&kw)?;
        if kw.contains("limits")? && (kw.contains("u_min")? || kw.contains("u_max")?) {
            return Err(ParameterError::new_err(
                "ExplicitMpc.build: give `limits` (mapped to the input box at the operating point) or `u_min` / `u_max`, not both",
            ));
        }
        let spec: BuildSpec = from_checked_kwargs(Some(&kw), BUILD_ARRAYS, None, "ExplicitMpc.build")?;
        if spec.problem.weights.horizon > MAX_HORIZON {
            return Err(ParameterError::new_err(format!(
                "ExplicitMpc.build: horizon: at most {MAX_HORIZON}, got {}",
                spec.problem.weights.horizon
            )));
        }
        let problem = spec.resolved_problem();
        let settings = spec.settings;
        // Validate up front, so bad input fails before a thread is started.
        let context = |e: BuildError| {
            let e = build_err(e);
            PyErr::from_type(e.get_type(py), format!("ExplicitMpc.build: {}", e.value(py)))
        };
        problem.validate().map_err(context)?;
        problem.condensed().map_err(context)?;
        settings.validate().map_err(context)?;
        let out = build_with_progress(py, &problem, &settings, progress)?;
        Self::from_law(out.law, Some(out.stats))
    }

    /// A law from a file written by :meth:`save`: ``.json`` (the full law, with its problem
    /// and regions) or ``.bin`` (the compact binary the evaluator reads); another extension
    /// is told apart by the binary's magic bytes. The law is validated (hash included).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let bytes = detached(py, || std::fs::read(&path))?.map_err(PyErr::from)?;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let binary = match ext.as_deref() {
            Some("bin") => true,
            Some("json") => false,
            _ => bytes.starts_with(&nonholo::explicit::format::MAGIC),
        };
        if binary {
            return Self::from_binary(bytes);
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| ParameterError::new_err(format!("{}: not UTF-8 JSON", path.display())))?;
        let law = detached(py, || ExplicitMpcLaw::from_json(&text))?.map_err(io_err)?;
        Self::from_law(law, None)
    }

    /// A law from the compact binary form (``to_bytes()``), validated.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Self::from_binary(data.to_vec())
    }

    /// A law from its JSON text, validated (hash included).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Self::from_law(ExplicitMpcLaw::from_json(text).map_err(io_err)?, None)
    }

    /// Saves the law: ``.json`` (the full law, §10.5) or ``.bin`` (the compact binary form the
    /// no_std core reads). Returns the path.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<PathBuf> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let data: Vec<u8> = match ext.as_deref() {
            Some("bin") => self.buf.view().as_bytes().to_vec(),
            Some("json") => self.full("saving JSON")?.to_json().map_err(io_err)?.into_bytes(),
            _ => {
                return Err(ParameterError::new_err(format!(
                    "`path`: extension must be .json or .bin, got {:?}",
                    path.display().to_string()
                )))
            }
        };
        detached(py, || std::fs::write(&path, data))?.map_err(PyErr::from)?;
        Ok(path)
    }

    /// The compact binary form (``nonholo::explicit::format``; loadable by ``from_bytes`` and by
    /// the no_std ``ExplicitLaw::from_bytes``).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, self.buf.view().as_bytes())
    }

    /// The full law as JSON text (§10.5).
    fn to_json(&self) -> PyResult<String> {
        self.full("to_json")?.to_json().map_err(io_err)
    }

    /// Evaluates the law at ``e`` ``(3,)`` or ``(N, 3)``: returns ``(u, region)`` with
    /// ``u = u*_0`` ``(2,)``/``(N, 2)`` and the region index (int / int64 ``(N,)``). Outside
    /// the box ``region = -1``, in no region ``-2``; there ``u`` is 0 (the feed-forward) or,
    /// with ``fallback`` (a ``LinearMpc`` for the same problem), its QP answer ``u*_0``. Never
    /// NaN; ``e`` is never clipped into the box.
    #[pyo3(signature = (e, fallback = None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        e: &Bound<'py, PyAny>,
        fallback: Option<&Bound<'py, PyLinearMpc>>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyAny>)> {
        let xs = rows::<3>(e, "e")?;
        let view = self.buf.view();
        let evaluate_all = || {
            let mut u = Vec::with_capacity(2 * xs.len());
            let mut region = Vec::with_capacity(xs.len());
            for x in &xs.rows {
                match view.evaluate(&[x[0], x[1], x[2]]) {
                    Ok(ev) => {
                        u.extend_from_slice(&ev.u);
                        region.push(ev.region as i64);
                    }
                    Err(f) => {
                        u.extend_from_slice(&[0.0, 0.0]);
                        region.push(match f {
                            Fallback::NotCovered => NOT_COVERED,
                            _ => OUTSIDE_BOX,
                        });
                    }
                }
            }
            (u, region)
        };
        let (mut u, region) = if xs.len() >= 256 { detached(py, evaluate_all)? } else { evaluate_all() };
        if let Some(fb) = fallback {
            if region.iter().any(|&r| r < 0) {
                let mut mpc = fb.try_borrow_mut()?;
                self.check_fallback(&mpc)?;
                for (i, _) in region.iter().enumerate().filter(|(_, &r)| r < 0) {
                    let sol = mpc.primary.solve(&xs.rows[i]);
                    if sol.is_usable() {
                        u[2 * i..2 * i + 2].copy_from_slice(&sol.first());
                    }
                }
            }
        }
        let u = rows_out(py, u, xs.len(), &[2], xs.batched)?;
        let r = if xs.batched {
            let n = region.len();
            array(py, region, &[n])?.into_any()
        } else {
            region.first().copied().unwrap_or(OUTSIDE_BOX).into_pyobject(py)?.into_any()
        };
        Ok((u, r))
    }

    /// Number of regions.
    #[getter]
    fn n_regions(&self) -> usize {
        self.buf.view().n_regions()
    }

    /// SHA-256 of the problem data (hex), as stored by the builder.
    #[getter]
    fn problem_hash(&self) -> String {
        self.buf.view().problem_hash().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// ``(v_r, omega_r)`` of the operating point.
    #[getter]
    fn operating_point(&self) -> (f64, f64) {
        use nonholo::explicit::OperatingPoint;
        self.buf.view().operating_point()
    }

    /// Sampling period ``T`` [s].
    #[getter]
    fn period(&self) -> f64 {
        self.buf.view().period()
    }

    /// Horizon ``N``.
    #[getter]
    fn horizon(&self) -> u32 {
        self.buf.view().horizon()
    }

    /// ``"euler"`` or ``"zoh"``.
    #[getter]
    fn discretization(&self) -> &'static str {
        if self.buf.view().is_zoh() {
            "zoh"
        } else {
            "euler"
        }
    }

    /// Lower corner of the parameter box ``(3,)``.
    #[getter]
    fn box_lo<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.buf.view().parameter_box().0.to_vec(), &[3])
    }

    /// Upper corner of the parameter box ``(3,)``.
    #[getter]
    fn box_hi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.buf.view().parameter_box().1.to_vec(), &[3])
    }

    /// The full law is held (built or loaded from JSON), not only the evaluation data.
    #[getter]
    fn has_full_law(&self) -> bool {
        self.law.is_some()
    }

    /// The regions as arrays: ``H`` (list of ``(m_i, 3)`` unit rows), ``k`` (list of
    /// ``(m_i,)``), ``F`` ``(n_r, 2, 3)``, ``g`` ``(n_r, 2)``, ``neighbors`` (list of lists);
    /// with the full law also ``cheb_center`` ``(n_r, 3)``, ``cheb_radius`` ``(n_r,)``,
    /// ``active`` (list of sorted row lists, §9.2 numbering), ``K_full`` ``(n_r, 2N, 3)`` and
    /// ``k_full`` ``(n_r, 2N)`` (the whole optimal sequence ``U* = K e + k``), else ``None``.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = self.buf.view();
        let nr = v.n_regions();
        let out = PyDict::new(py);
        let mut hs = Vec::with_capacity(nr);
        let mut ks = Vec::with_capacity(nr);
        for (h, k) in self.halfspaces() {
            let m = k.len();
            hs.push(array(py, h, &[m, 3])?);
            ks.push(array(py, k, &[m])?);
        }
        let (mut f, mut g): (Vec<f64>, Vec<f64>) = (Vec::with_capacity(6 * nr), Vec::with_capacity(2 * nr));
        for i in 0..nr {
            let (fi, gi) = v.region_law(i).unwrap_or(([[0.0; 3]; 2], [0.0; 2]));
            f.extend(fi.iter().flatten());
            g.extend_from_slice(&gi);
        }
        let nbrs: Vec<Vec<usize>> =
            (0..nr).map(|i| (0..v.n_neighbours(i)).map(|k| v.neighbour(i, k)).collect()).collect();
        out.set_item("H", hs)?;
        out.set_item("k", ks)?;
        out.set_item("F", array(py, f, &[nr, 2, 3])?)?;
        out.set_item("g", array(py, g, &[nr, 2])?)?;
        out.set_item("neighbors", nbrs)?;
        match &self.law {
            Some(law) => {
                let c: Vec<f64> = law.regions.iter().flat_map(|r| r.cheb_center).collect();
                let rad: Vec<f64> = law.regions.iter().map(|r| r.cheb_radius).collect();
                let active: Vec<Vec<usize>> = law.regions.iter().map(|r| r.active.clone()).collect();
                let n = 2 * law.meta.horizon;
                let kf: Vec<f64> =
                    law.regions.iter().flat_map(|r| r.gain_full.iter().flatten().copied()).collect();
                let kk: Vec<f64> = law.regions.iter().flat_map(|r| r.offset_full.iter().copied()).collect();
                out.set_item("cheb_center", array(py, c, &[nr, 3])?)?;
                out.set_item("cheb_radius", array(py, rad, &[nr])?)?;
                out.set_item("active", active)?;
                out.set_item("K_full", array(py, kf, &[nr, n, 3])?)?;
                out.set_item("k_full", array(py, kk, &[nr, n])?)?;
            }
            None => {
                for key in ["cheb_center", "cheb_radius", "active", "K_full", "k_full"] {
                    out.set_item(key, py.None())?;
                }
            }
        }
        Ok(out)
    }

    /// The problem of the full law — the keywords of :meth:`build` (``v_r``, ``omega_r``,
    /// ``period``, ``horizon``, ``q``, ``r``, ``p``, ``u_min``, ``u_max``, ``box_lo``,
    /// ``box_hi``, ``discretization``) and the discrete model ``A`` ``(3, 3)``, ``B`` ``(3, 2)``
    /// — or ``None`` for a law loaded from binary.
    #[getter]
    fn problem<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(law) = &self.law else { return Ok(None) };
        let m = &law.meta;
        let problem = m.problem().map_err(io_err)?;
        let d = crate::spec::dict_of(py, &problem)?;
        d.set_item("A", array(py, m.a.iter().flatten().copied().collect(), &[3, 3])?)?;
        d.set_item("B", array(py, m.b.iter().flatten().copied().collect(), &[3, 2])?)?;
        Ok(Some(d))
    }

    /// Statistics of the build that made this law (``None`` for a loaded one): ``visited``,
    /// ``oracle_calls``, ``lps``, ``degenerate``, ``regions_before_repair``, ``repair_rounds``,
    /// ``repair_points``, ``uncovered_after_repair``, ``elapsed_s``.
    #[getter]
    fn build_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = &self.stats else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("visited", s.visited)?;
        d.set_item("oracle_calls", s.oracle_calls)?;
        d.set_item("lps", s.lps)?;
        d.set_item("degenerate", s.degenerate)?;
        d.set_item("regions_before_repair", s.regions_before_repair)?;
        d.set_item("repair_rounds", s.repair_rounds)?;
        d.set_item("repair_points", s.repair_points)?;
        d.set_item("uncovered_after_repair", s.uncovered_after_repair)?;
        d.set_item("elapsed_s", s.elapsed_s)?;
        Ok(Some(d))
    }

    /// Plots the 2-D slice ``e[fixed_axis] = fixed_value`` of the partition to ``path`` (PNG)
    /// with ``nonholo.plotting.plot_partition_slice`` (needs matplotlib); other keywords are
    /// passed on. Returns the path.
    #[pyo3(signature = (path, fixed_axis = 2, fixed_value = 0.0, **kwargs))]
    fn plot_slice<'py>(
        &self,
        py: Python<'py>,
        path: &Bound<'py, PyAny>,
        fixed_axis: i64,
        fixed_value: f64,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !(0..3).contains(&fixed_axis) {
            return Err(ParameterError::new_err(format!("`fixed_axis` must be 0, 1 or 2, got {fixed_axis}")));
        }
        let fixed_value = finite("fixed_value", fixed_value)?;
        let regions = self.regions(py)?;
        let (lo, hi) = self.buf.view().parameter_box();
        let plot = py.import("nonholo.plotting")?.getattr("plot_partition_slice")?;
        plot.call(
            (
                regions.get_item("H")?,
                regions.get_item("k")?,
                lo.to_vec(),
                hi.to_vec(),
                fixed_axis,
                fixed_value,
                path,
            ),
            kwargs,
        )
    }

    fn __repr__(&self) -> String {
        let v = self.buf.view();
        let (v_r, omega_r) = nonholo::explicit::OperatingPoint::operating_point(&v);
        format!(
            "ExplicitMpc(n_regions={}, v_r={}, omega_r={}, period={}, horizon={}, full_law={})",
            v.n_regions(),
            fr(v_r),
            fr(omega_r),
            fr(v.period()),
            v.horizon(),
            if self.law.is_some() { "True" } else { "False" }
        )
    }
}

impl PyExplicitMpc {
    /// The fallback controller must solve this law's QP: same horizon and period, and (with the
    /// full law) the same weights and bounds.
    fn check_fallback(&self, mpc: &PyLinearMpc) -> PyResult<()> {
        let v = self.buf.view();
        let s = mpc.settings();
        let mut same = s.weights.horizon == v.horizon() as usize && s.period == v.period();
        if let Some(law) = &self.law {
            let m = &law.meta;
            let w = &s.weights;
            same &= w.q == m.q && w.r == m.r && w.p == m.p && w.u_min == m.u_lb && w.u_max == m.u_ub;
        }
        if same {
            Ok(())
        } else {
            Err(ParameterError::new_err(
                "`fallback`: this LinearMpc solves another problem than the law (horizon, period, weights or bounds differ)",
            ))
        }
    }
}

pub(crate) fn register_explicit_mpc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyExplicitMpc>()?;
    Ok(())
}
