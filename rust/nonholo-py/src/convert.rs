//! Conversions between Python objects and the core's fixed-size vectors, in one place.
//!
//! Rules, the same for every entry point:
//! - an array argument is a NumPy array (any strides; it is copied in) or a Python list/tuple
//!   of numbers, converted to float64 only where that is exact ([`f64_array`]): float64 as is,
//!   float16/float32 widened, integers of magnitude below 2^53 (every one exactly a float64).
//!   Larger integers are a [`ParameterError`]; booleans, complex numbers, strings, objects and
//!   `longdouble` a [`ShapeError`] naming the dtype: nothing is rounded or truncated silently;
//! - a single row `(n,)` gives a 1-D result, a batch `(N, n)` a 2-D one; any other shape is a
//!   [`ShapeError`] naming the expected and the received shape;
//! - NaN or infinity in an array or a scalar is a [`ParameterError`] naming the argument;
//! - results are built in Rust-owned buffers and handed to NumPy without another copy.

use std::panic::{catch_unwind, AssertUnwindSafe};

use numpy::ndarray::{Array, IxDyn};
use numpy::{dtype, Element, IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods};
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyList, PyTuple};

use nonholo::math::SVector;

use crate::errors::{ParameterError, ShapeError, SolverError};

/// Formats a shape like Python does: `()`, `(3,)`, `(5, 2)`.
pub(crate) fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Python's `type(obj).__name__`, for messages.
pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".to_string())
}

/// `numpy.asarray`, imported once.
fn np_asarray<'py>(py: Python<'py>) -> PyResult<&'py Bound<'py, PyAny>> {
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    ASARRAY.import(py, "numpy", "asarray")
}

/// Integers convert to float64 exactly only below this magnitude (`2^53`).
const EXACT_INTEGERS: f64 = 9_007_199_254_740_992.0;

/// `obj` as a float64 NumPy array, converted only where the conversion is exact:
///
/// - float64 arrays are used as they are; float16 / float32 arrays are widened (exact);
/// - integer arrays (signed or unsigned, any width) are converted when every value has a
///   magnitude below `2^53` (then each is exactly a float64), else refused;
/// - lists and tuples go through `numpy.asarray` first and follow the same rules (a list of
///   Python floats is float64, of Python ints an integer array);
/// - booleans, complex numbers, strings, objects and `longdouble` are refused.
///
/// # Errors
/// [`ShapeError`] for a refused dtype or an object that is not array-like, [`ParameterError`]
/// for an integer of magnitude `2^53` or more.
pub(crate) fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    expected: impl core::fmt::Display,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let arr: Bound<'py, PyAny> = if obj.cast::<PyUntypedArray>().is_ok() {
        obj.clone()
    } else if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        np_asarray(py)?.call1((obj,)).map_err(|e| {
            ShapeError::new_err(format!(
                "`{name}`: expected a float64 array of shape {expected}, got a {} that NumPy cannot \
                 convert ({})",
                type_name(obj),
                e.value(py)
            ))
        })?
    } else {
        return Err(ShapeError::new_err(format!(
            "`{name}`: expected a float64 array of shape {expected}, got {}",
            type_name(obj)
        )));
    };
    let untyped = arr.cast::<PyUntypedArray>()?;
    let dt = untyped.dtype();
    if dt.is_equiv_to(&dtype::<f64>(py)) {
        return Ok(arr.cast_into::<PyArrayDyn<f64>>()?);
    }
    let (kind, size) = (dt.kind(), dt.itemsize());
    let widened = || -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        Ok(arr.call_method1("astype", ("float64",))?.cast_into::<PyArrayDyn<f64>>()?)
    };
    match kind {
        b'f' if size < 8 => widened(),
        b'i' | b'u' => {
            let out = widened()?;
            let ro = out.try_readonly().map_err(|e| ShapeError::new_err(format!("`{name}`: {e}")))?;
            if let Some(v) = ro.as_array().iter().find(|v| v.abs() >= EXACT_INTEGERS) {
                return Err(ParameterError::new_err(format!(
                    "`{name}`: the integer {v:.0} has no exact float64 value (integer arrays convert \
                     only below 2^53 in magnitude); pass float64"
                )));
            }
            drop(ro);
            Ok(out)
        }
        _ => Err(ShapeError::new_err(format!(
            "`{name}`: expected a float64 array (float16/32 and integer arrays convert), got dtype {} \
             (shape {}); convert with .astype(numpy.float64)",
            dt.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into()),
            fmt_shape(untyped.shape())
        ))),
    }
}

/// Rows of an `(n,)` or `(N, n)` float64 array argument.
#[derive(Debug, Clone)]
pub(crate) struct Rows<const N: usize> {
    /// The rows (one for a 1-D argument).
    pub rows: Vec<SVector<f64, N>>,
    /// True for a 2-D `(N, n)` argument.
    pub batched: bool,
}

impl<const N: usize> Rows<N> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// The received shape (for messages).
    pub fn shape(&self) -> Vec<usize> {
        if self.batched {
            vec![self.rows.len(), N]
        } else {
            vec![N]
        }
    }
}

/// Reads an `(n,)` / `(N, n)` argument, checking dtype, shape, finiteness and the world bound
/// ([`nonholo::error::MAX_MAGNITUDE`]).
///
/// # Errors
/// [`ShapeError`] (dtype, shape) or [`ParameterError`] (NaN/inf, beyond the bound), naming
/// `name`.
pub(crate) fn rows<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Rows<N>> {
    // The expected shape, written out only in an error (not on every call).
    let expected = RowsShape(N);
    let arr = f64_array(obj, name, expected)?;
    let ro = arr.try_readonly().map_err(|e| ShapeError::new_err(format!("`{name}`: {e}")))?;
    let view = ro.as_array();
    let shape = view.shape();
    let batched = match shape {
        [n] if *n == N => false,
        [_, n] if *n == N => true,
        _ => {
            return Err(ShapeError::new_err(format!(
                "`{name}`: expected shape {expected}, got {}",
                fmt_shape(shape)
            )))
        }
    };
    let n_rows = if batched { shape[0] } else { 1 };
    let mut out = Vec::with_capacity(n_rows);
    // C-contiguous input (the usual case) is read as one slice; anything else element-wise.
    let slice = view.as_slice();
    for i in 0..n_rows {
        let v = match slice {
            Some(s) => SVector::<f64, N>::from_column_slice(&s[i * N..(i + 1) * N]),
            None => SVector::<f64, N>::from_fn(|j, _| if batched { view[[i, j]] } else { view[[j]] }),
        };
        if !v.iter().all(|c| c.is_finite()) {
            let at = if batched { format!("`{name}[{i}]`") } else { format!("`{name}`") };
            return Err(ParameterError::new_err(format!("{at} contains NaN or infinity")));
        }
        // States, inputs, errors and points are world quantities: within the world bound every
        // map of them (derivatives, energies, wheel speeds) stays finite.
        if v.iter().any(|c| c.abs() > nonholo::error::MAX_MAGNITUDE) {
            let at = if batched { format!("`{name}[{i}]`") } else { format!("`{name}`") };
            return Err(ParameterError::new_err(format!("{at}: magnitude above 1e9 (the world bound)")));
        }
        out.push(v);
    }
    Ok(Rows { rows: out, batched })
}

/// `(N,) or (M, N)` for [`rows`]'s errors.
#[derive(Clone, Copy)]
struct RowsShape(usize);

impl core::fmt::Display for RowsShape {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "({0},) or (N, {0})", self.0)
    }
}

/// Reads a second argument that must be batched like `like` (same ndim, same `N`).
///
/// # Errors
/// As [`rows`], and [`ShapeError`] when its batch layout differs from `like`'s.
pub(crate) fn rows_like<const N: usize, const M: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    like: &Rows<M>,
    like_name: &str,
) -> PyResult<Rows<N>> {
    let r = rows::<N>(obj, name)?;
    if r.batched != like.batched || r.len() != like.len() {
        let expected = if like.batched { format!("({}, {N})", like.len()) } else { format!("({N},)") };
        return Err(ShapeError::new_err(format!(
            "`{name}`: expected shape {expected} to match `{like_name}` of shape {}, got {}",
            fmt_shape(&like.shape()),
            fmt_shape(&r.shape())
        )));
    }
    Ok(r)
}

/// A scalar world quantity (`radius`, `t`, `horizon`): finite, at most
/// [`nonholo::error::MAX_MAGNITUDE`] in magnitude.
///
/// # Errors
/// [`ParameterError`] naming `name`.
pub(crate) fn within_world(name: &str, v: f64) -> PyResult<f64> {
    finite(name, v)?;
    if v.abs() > nonholo::error::MAX_MAGNITUDE {
        return Err(ParameterError::new_err(format!(
            "`{name}`: magnitude above 1e9 (the world bound), got {v}"
        )));
    }
    Ok(v)
}

/// A finite scalar argument.
///
/// # Errors
/// [`ParameterError`] naming `name` for NaN or infinity.
pub(crate) fn finite(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParameterError::new_err(format!("`{name}` must be finite, got {v}")))
    }
}

/// A finite, strictly positive scalar argument.
///
/// # Errors
/// [`ParameterError`] naming `name`.
pub(crate) fn positive(name: &str, v: f64) -> PyResult<f64> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ParameterError::new_err(format!("`{name}` must be > 0, got {v}")))
    }
}

/// A non-negative integer argument taken as `i64` (so negative values get a typed error, not an
/// `OverflowError`).
///
/// # Errors
/// [`ParameterError`] naming `name` for a negative value or one below `min`.
pub(crate) fn count(name: &str, v: i64, min: i64) -> PyResult<usize> {
    if v < min {
        return Err(ParameterError::new_err(format!("`{name}` must be >= {min}, got {v}")));
    }
    usize::try_from(v).map_err(|_| ParameterError::new_err(format!("`{name}` is too large: {v}")))
}

/// A 2-vector parameter given as a pair of finite numbers (e.g. a centre).
///
/// # Errors
/// [`ShapeError`] for anything but two numbers, [`ParameterError`] for NaN/inf.
pub(crate) fn pair(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 2]> {
    let arr = f64_array(obj, name, "(2,)")?;
    let v: Vec<f64> = arr.to_owned_array().iter().copied().collect();
    if arr.ndim() != 1 || v.len() != 2 {
        return Err(ShapeError::new_err(format!(
            "`{name}`: expected shape (2,), got {}",
            fmt_shape(arr.shape())
        )));
    }
    if !v.iter().all(|c| c.is_finite()) {
        return Err(ParameterError::new_err(format!("`{name}` contains NaN or infinity")));
    }
    Ok([v[0], v[1]])
}

/// A Rust-owned buffer handed to NumPy as an array of `shape` (no copy).
///
/// # Errors
/// [`SolverError`] if the buffer does not match the shape (a bug, reported rather than panicking).
pub(crate) fn array<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let a = Array::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| SolverError::new_err(format!("internal error: output buffer: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// A float64 NumPy array of any shape (what the batch calls return).
pub(crate) type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// Output rows of width `n`, shaped `(n,)` or `(N, n)` like the input.
///
/// # Errors
/// As [`array`].
pub(crate) fn rows_out<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    n_rows: usize,
    width: &[usize],
    batched: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut shape = Vec::with_capacity(width.len() + 1);
    if batched {
        shape.push(n_rows);
    }
    shape.extend_from_slice(width);
    array(py, data, &shape)
}

/// Runs `f` with the GIL released (`py.detach`); a panic inside becomes a [`SolverError`]
/// instead of unwinding into Python. `f` must not touch Python objects.
///
/// # Errors
/// [`SolverError`] ("internal error") when `f` panicked.
pub(crate) fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    py.detach(move || catch_unwind(AssertUnwindSafe(f))).map_err(panic_error)
}

/// The [`SolverError`] ("internal error: …") of a caught panic.
fn panic_error(p: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    SolverError::new_err(format!("internal error: {msg}"))
}

/// [`detached`] for `work` items: below [`DETACH_MIN`] the GIL stays held (releasing and
/// re-taking it costs more than a few rows of work), with panics caught all the same.
///
/// # Errors
/// As [`detached`].
pub(crate) fn detached_for<T, F>(py: Python<'_>, work: usize, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    if work >= DETACH_MIN {
        return detached(py, f);
    }
    catch_unwind(AssertUnwindSafe(f)).map_err(panic_error)
}

/// Fewest items for which [`detached_for`] releases the GIL.
const DETACH_MIN: usize = 64;

/// Smallest batch split across threads: below it, thread start-up costs more than it saves.
const PARALLEL_MIN: usize = 2048;

/// `items.iter().map(f).collect()`, split across the available cores in contiguous chunks for
/// large inputs. The output order, and every value, is the serial one. Call it inside
/// [`detached`] (a panic in a worker is re-raised there and becomes a `SolverError`).
pub(crate) fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    // `available_parallelism` reads the cgroup quota files on Linux (tens of microseconds), so
    // it is asked once, and only for batches large enough to split.
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    if items.len() < PARALLEL_MIN {
        return items.iter().map(f).collect();
    }
    let threads = *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads < 2 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|s| {
        let mut parts = items.chunks(chunk);
        let first = parts.next().unwrap_or(&[]);
        let workers: Vec<_> = parts.map(|c| s.spawn(move || c.iter().map(f).collect::<Vec<R>>())).collect();
        let mut out: Vec<R> = Vec::with_capacity(items.len());
        out.extend(first.iter().map(f));
        for w in workers {
            out.extend(w.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        }
        out
    })
}

/// An integer argument as `i64`, a Python int beyond `i64` saturated to `i64::MIN` / `MAX`
/// (use with `#[pyo3(from_py_with = saturating_int)]`): the caller's range check then refuses it
/// with a `ParameterError` naming the argument, where pyo3's own conversion raised a builtin
/// `OverflowError` (issue 13).
///
/// # Errors
/// pyo3's `TypeError` for a non-integer.
pub(crate) fn saturating_int(obj: &Bound<'_, PyAny>) -> PyResult<i64> {
    match obj.extract::<i64>() {
        Ok(v) => Ok(v),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            Ok(if obj.gt(0)? { i64::MAX } else { i64::MIN })
        }
        Err(e) => Err(e),
    }
}

/// [`saturating_int`] of an optional argument (`None` stays `None`).
///
/// # Errors
/// As [`saturating_int`].
pub(crate) fn saturating_int_opt(obj: &Bound<'_, PyAny>) -> PyResult<Option<i64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        saturating_int(obj).map(Some)
    }
}

/// A row index: a negative or huge one is a `ParameterError` naming `row`.
///
/// # Errors
/// `ParameterError` below 0; pyo3's `TypeError` for a non-integer.
pub(crate) fn row_index(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let v = saturating_int(obj)?;
    usize::try_from(v).map_err(|_| ParameterError::new_err(format!("`row`: must be >= 0, got {obj}")))
}

/// An optional seed in `0 ..= 2⁶⁴ − 1`; anything else is a `ParameterError` naming `seed`.
///
/// # Errors
/// `ParameterError` out of range; pyo3's `TypeError` for a non-integer.
pub(crate) fn seed_opt(obj: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    if obj.is_none() {
        return Ok(None);
    }
    match obj.extract::<u64>() {
        Ok(v) => Ok(Some(v)),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            Err(ParameterError::new_err(format!("`seed`: must be in 0..=2**64-1, got {obj}")))
        }
        Err(e) => Err(e),
    }
}
