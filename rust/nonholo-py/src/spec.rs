//! Specs between Python and Rust: Python objects ⇄ [`toml::Value`] (the interchange the
//! system layer's checked loader reads), keyword arguments → a spec, a spec → a dict, and the
//! mapping of spec errors onto the Python exceptions.
//!
//! A Python dict/list/tuple/NumPy array/number/bool/str maps to a TOML table/array/number/
//! boolean/string; `None` values are left out (the field takes its default). Back, TOML arrays
//! become lists. So a class's keyword arguments, its `to_dict()`, a scenario file and a pickle
//! are the same data, read by the same code.

use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::de::DeserializeOwned;
use serde::Serialize;

use nonholo_sim::system::checked::from_value;
use nonholo_sim::system::SpecError;

use crate::convert::type_name;
use crate::errors::{ParameterError, UnsupportedError};

/// Deepest nesting a spec may have (a guard against self-referencing containers).
const MAX_DEPTH: usize = 32;

/// `obj` as a TOML value (`None` for Python `None`).
///
/// # Errors
/// [`ParameterError`] naming `path` for an object with no TOML form.
pub(crate) fn to_value(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Option<toml::Value>> {
    to_value_at(obj, path, 0)
}

fn to_value_at(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Option<toml::Value>> {
    if depth > MAX_DEPTH {
        return Err(ParameterError::new_err(format!("`{path}`: nested too deeply")));
    }
    if obj.is_none() {
        return Ok(None);
    }
    if obj.cast::<PyBool>().is_ok() {
        return Ok(Some(toml::Value::Boolean(obj.extract()?)));
    }
    if obj.cast::<PyInt>().is_ok() {
        return match obj.extract::<i64>() {
            Ok(v) => Ok(Some(toml::Value::Integer(v))),
            Err(_) => Err(ParameterError::new_err(format!("`{path}`: integer out of range"))),
        };
    }
    if obj.cast::<PyFloat>().is_ok() {
        return Ok(Some(toml::Value::Float(obj.extract()?)));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.to_cow()?.into_owned())));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ParameterError::new_err(format!("`{path}`: keys must be strings, got {}", type_name(&k)))
            })?;
            let at = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            if let Some(v) = to_value_at(&v, &at, depth + 1)? {
                t.insert(key, v);
            }
        }
        return Ok(Some(toml::Value::Table(t)));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() == 0 {
            return to_value_at(&obj.call_method0("item")?, path, depth + 1);
        }
        return to_value_at(&obj.call_method0("tolist")?, path, depth + 1);
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            let at = format!("{path}[{i}]");
            match to_value_at(&v?, &at, depth + 1)? {
                Some(v) => out.push(v),
                None => {
                    return Err(ParameterError::new_err(format!("`{at}`: None is not allowed in a list")))
                }
            }
        }
        return Ok(Some(toml::Value::Array(out)));
    }
    // NumPy scalars and other numbers.
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(Some(toml::Value::Float(v)));
    }
    // Spec objects (a model, a law) nested in keyword arguments: their dict.
    if obj.hasattr("to_dict")? {
        return to_value_at(&obj.call_method0("to_dict")?, path, depth + 1);
    }
    Err(ParameterError::new_err(format!("`{path}`: cannot use a {} as a setting", type_name(obj))))
}

/// A TOML value as a Python object (tables as dicts, arrays as lists, or as tuples with
/// `tuples`).
pub(crate) fn to_py<'py>(py: Python<'py>, v: &toml::Value, tuples: bool) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items = a.iter().map(|x| to_py(py, x, tuples)).collect::<PyResult<Vec<_>>>()?;
            if tuples {
                PyTuple::new(py, items)?.into_any()
            } else {
                PyList::new(py, items)?.into_any()
            }
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py(py, x, tuples)?)?;
            }
            d.into_any()
        }
    })
}

/// A spec error as the Python exception: an unknown kind or a kind that does not fit the plant
/// → [`UnsupportedError`], everything else (unknown or wrong field, value out of range) →
/// [`ParameterError`]; the message names `what` and the field.
pub(crate) fn spec_err(e: SpecError, what: &str) -> PyErr {
    let path = e.path();
    let kind = match &e {
        SpecError::Core { source: nonholo::error::Error::Unsupported { .. }, .. } => Some(true),
        SpecError::Core { source: nonholo::error::Error::Singular { .. }, .. } => Some(false),
        _ => None,
    };
    let text = e.to_string();
    // `path: reason` → `` `path`: reason ``, the convention of every Python message.
    let text = match text.strip_prefix(&format!("{path}: ")) {
        Some(rest) if !path.is_empty() => format!("`{path}`: {rest}"),
        _ => text,
    };
    let msg = if what.is_empty() { text } else { format!("{what}: {text}") };
    match kind {
        Some(true) => return UnsupportedError::new_err(msg),
        Some(false) => return crate::errors::SolverError::new_err(msg),
        None => {}
    }
    if path.ends_with(".kind") || path == "kind" {
        if let SpecError::Invalid { .. } = e {
            return UnsupportedError::new_err(msg);
        }
    }
    ParameterError::new_err(msg)
}

/// A dimension of an array-valued setting: a fixed size, or a size named in the message and
/// shared by every field that uses the name (`points (n, 2)` and `times (n,)`).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Dim {
    /// Exactly this size.
    Fixed(usize),
    /// Any size, the same wherever the name appears.
    Named(&'static str),
}

/// An array-valued setting of a class, checked (dtype and shape, as every array argument is)
/// before the spec is read: `(name, shape)`.
pub(crate) type ArrayField = (&'static str, &'static [Dim]);

/// Checks the array-valued settings of `kwargs`: a `ShapeError` naming the field and both
/// shapes, as for any other array argument (the spec reader would only say "invalid length").
///
/// # Errors
/// `ShapeError` for a wrong dtype, rank or size.
pub(crate) fn check_arrays(kwargs: &Bound<'_, PyDict>, fields: &[ArrayField]) -> PyResult<()> {
    let mut bound: Vec<(&str, usize)> = Vec::new();
    for &(name, dims) in fields {
        let Some(value) = kwargs.get_item(name)? else { continue };
        if value.is_none() {
            continue;
        }
        let text = |bound: &[(&str, usize)]| {
            let parts: Vec<String> = dims
                .iter()
                .map(|d| match d {
                    Dim::Fixed(n) => n.to_string(),
                    Dim::Named(k) => {
                        bound.iter().find(|(b, _)| b == k).map_or((*k).to_owned(), |(_, n)| n.to_string())
                    }
                })
                .collect();
            if parts.len() == 1 {
                format!("({},)", parts[0])
            } else {
                format!("({})", parts.join(", "))
            }
        };
        let arr = crate::convert::f64_array(&value, name, text(&bound))?;
        let shape = arr.shape().to_vec();
        let mut ok = shape.len() == dims.len();
        if ok {
            for (d, &n) in dims.iter().zip(&shape) {
                match d {
                    Dim::Fixed(m) => ok &= *m == n,
                    Dim::Named(k) => match bound.iter().find(|(b, _)| b == k) {
                        Some(&(_, m)) => ok &= m == n,
                        None => bound.push((k, n)),
                    },
                }
            }
        }
        if !ok {
            return Err(crate::errors::ShapeError::new_err(format!(
                "`{name}`: expected shape {}, got {}",
                text(&bound),
                crate::convert::fmt_shape(&shape)
            )));
        }
    }
    Ok(())
}

/// A spec `T` from keyword arguments (`tag = (key, value)` adds the tagging key, e.g.
/// `("kind", "feedback_linearization")`), checked like a scenario file: unknown keys and wrong
/// types are errors naming the field.
///
/// # Errors
/// [`ParameterError`] naming `what` and the field.
pub(crate) fn from_kwargs<T: DeserializeOwned + Serialize>(
    kwargs: Option<&Bound<'_, PyDict>>,
    tag: Option<(&str, &str)>,
    what: &str,
) -> PyResult<T> {
    from_checked_kwargs(kwargs, &[], tag, what)
}

/// [`from_kwargs`] with the array-valued settings `arrays` checked first ([`check_arrays`]).
///
/// # Errors
/// As [`check_arrays`] and [`from_kwargs`].
pub(crate) fn from_checked_kwargs<T: DeserializeOwned + Serialize>(
    kwargs: Option<&Bound<'_, PyDict>>,
    arrays: &[ArrayField],
    tag: Option<(&str, &str)>,
    what: &str,
) -> PyResult<T> {
    if let Some(k) = kwargs {
        check_arrays(k, arrays)?;
    }
    let mut table = match kwargs.map(|k| to_value(k.as_any(), "")).transpose()?.flatten() {
        Some(toml::Value::Table(t)) => t,
        _ => toml::map::Map::new(),
    };
    if let Some((key, value)) = tag {
        if table.contains_key(key) {
            return Err(ParameterError::new_err(format!("{what}: `{key}` is set by the class")));
        }
        table.insert(key.to_owned(), toml::Value::String(value.to_owned()));
    }
    from_value(toml::Value::Table(table), "", tag.map_or("", |t| t.0)).map_err(|e| spec_err(e, what))
}

/// [`from_kwargs`] with positional arguments too, named in order by `positional` (as a Python
/// signature `(a, b, c, *, …)` would).
///
/// # Errors
/// `TypeError` for too many positional arguments or one given twice; as [`from_kwargs`].
pub(crate) fn from_value_args<T: DeserializeOwned + Serialize>(
    args: &Bound<'_, PyTuple>,
    kwargs: Option<&Bound<'_, PyDict>>,
    positional: &[&str],
    arrays: &[ArrayField],
    tag: Option<(&str, &str)>,
    what: &str,
) -> PyResult<T> {
    let py = args.py();
    if args.len() > positional.len() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}() takes at most {} positional arguments ({}), got {}",
            positional.len(),
            positional.join(", "),
            args.len()
        )));
    }
    let merged = PyDict::new(py);
    if let Some(k) = kwargs {
        merged.update(k.as_mapping())?;
    }
    for (name, value) in positional.iter().zip(args.iter()) {
        if merged.contains(name)? {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{what}() got multiple values for `{name}`"
            )));
        }
        merged.set_item(name, value)?;
    }
    from_checked_kwargs(Some(&merged), arrays, tag, what)
}

/// A spec `T` from a dict (`to_dict()` output, a scenario table).
///
/// # Errors
/// [`ParameterError`] naming `what` and the field.
pub(crate) fn from_dict<T: DeserializeOwned + Serialize>(
    d: &Bound<'_, PyAny>,
    what: &str,
    tag: &str,
) -> PyResult<T> {
    let value = to_value(d, "")?.unwrap_or(toml::Value::Table(Default::default()));
    from_value(value, "", tag).map_err(|e| spec_err(e, what))
}

/// `spec` as a TOML value.
///
/// # Errors
/// [`ParameterError`] when a value has no TOML form (not expected).
pub(crate) fn value_of<T: Serialize>(spec: &T) -> PyResult<toml::Value> {
    toml::Value::try_from(spec)
        .map_err(|e| ParameterError::new_err(format!("cannot serialise the spec: {e}")))
}

/// `spec` as a Python dict.
///
/// # Errors
/// As [`value_of`].
pub(crate) fn dict_of<'py, T: Serialize>(py: Python<'py>, spec: &T) -> PyResult<Bound<'py, PyAny>> {
    to_py(py, &value_of(spec)?, false)
}

/// Attribute `name` of a spec (arrays as tuples; nested tables as dicts), or `AttributeError`;
/// `optional` names the spec's `Option` fields: unset, they are `None` (a TOML table has no
/// `None`, so they are absent from the spec's table).
///
/// # Errors
/// `AttributeError` naming the class and the attribute.
pub(crate) fn attr_of<'py, T: Serialize>(
    py: Python<'py>,
    spec: &T,
    class: &str,
    name: &str,
    optional: &[&str],
) -> PyResult<Bound<'py, PyAny>> {
    if let toml::Value::Table(t) = value_of(spec)? {
        if let Some(v) = t.get(name) {
            return to_py(py, v, true);
        }
    }
    if optional.contains(&name) {
        return Ok(py.None().into_bound(py));
    }
    Err(pyo3::exceptions::PyAttributeError::new_err(format!("'{class}' object has no attribute '{name}'")))
}

/// `Class(key=value, …)` from a spec's fields (skipping `skip`), Python reprs of the values.
pub(crate) fn repr_of<T: Serialize>(
    py: Python<'_>,
    class: &str,
    lead: &[String],
    spec: &T,
    skip: &[&str],
) -> PyResult<String> {
    let mut parts: Vec<String> = lead.to_vec();
    if let toml::Value::Table(t) = value_of(spec)? {
        for (k, v) in &t {
            if skip.contains(&k.as_str()) {
                continue;
            }
            parts.push(format!("{k}={}", to_py(py, v, true)?.repr()?));
        }
    }
    Ok(format!("{class}({})", parts.join(", ")))
}

/// A Python class that is a thin builder of a spec: its state is the spec (plus derived
/// values), so `to_dict`, `from_dict`, pickling, attribute access and `repr` all come from
/// the spec ([`spec_class!`] wires them).
pub(crate) trait PySpec: Sized {
    /// The spec type.
    type Spec: Serialize + DeserializeOwned;
    /// The class name (messages, `repr`).
    const CLASS: &'static str;
    /// The tagging key and value the class fixes (`("kind", "feedback_linearization")`).
    const TAG: Option<(&'static str, &'static str)>;
    /// The array-valued settings, checked like array arguments ([`check_arrays`]).
    const ARRAYS: &'static [ArrayField] = &[];
    /// The spec's `Option` fields (attributes that read `None` when unset).
    const OPTIONAL: &'static [&'static str] = &[];
    /// The spec.
    fn spec(&self) -> &Self::Spec;
    /// The object of a spec (validated by building it).
    fn from_spec(py: Python<'_>, spec: Self::Spec) -> PyResult<Self>;
    /// Leading `repr` parts (e.g. the model), and the spec fields they replace.
    fn repr_lead(&self, _py: Python<'_>) -> PyResult<(Vec<String>, Vec<&'static str>)> {
        Ok((Vec::new(), Vec::new()))
    }
}

/// `Class.from_dict(d)`: the object of the spec `d` (a `to_dict()`).
pub(crate) fn class_from_dict<T: PySpec>(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<T> {
    let mut value = to_value(d, "")?.unwrap_or(toml::Value::Table(Default::default()));
    if let (Some((key, tag)), toml::Value::Table(t)) = (T::TAG, &mut value) {
        let given = t.get(key).and_then(|v| v.as_str()).map(str::to_owned);
        match given {
            None => {
                t.insert(key.to_owned(), toml::Value::String(tag.to_owned()));
            }
            Some(g) if g != tag => {
                return Err(UnsupportedError::new_err(format!(
                    "{}.from_dict: the dict is a `{g}`, not a `{tag}`",
                    T::CLASS
                )))
            }
            Some(_) => {}
        }
    }
    let spec: T::Spec =
        from_value(value, "", T::TAG.map_or("", |t| t.0)).map_err(|e| spec_err(e, T::CLASS))?;
    T::from_spec(py, spec)
}

/// `(Class.from_dict, (dict,))`: what `__reduce__` returns.
pub(crate) fn reduce<'py, T>(slf: &Bound<'py, T>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))>
where
    T: PySpec + pyo3::PyClass,
{
    let py = slf.py();
    let ctor = slf.as_any().get_type().getattr("from_dict")?;
    Ok((ctor, (dict_of(py, slf.borrow().spec())?,)))
}

/// `Class(lead…, key=value, …)`.
pub(crate) fn spec_repr<T: PySpec>(py: Python<'_>, obj: &T) -> PyResult<String> {
    let (lead, skip) = obj.repr_lead(py)?;
    let mut skip: Vec<&str> = skip;
    if let Some((key, _)) = T::TAG {
        skip.push(key);
    }
    repr_of(py, T::CLASS, &lead, obj.spec(), &skip)
}

/// The standard methods of a [`PySpec`] class, in its one `#[pymethods]` block: `to_dict`,
/// `from_dict`, `__reduce__`, `__getattr__` (the spec's fields, arrays as tuples) and
/// `__repr__`, then the class's own items.
macro_rules! spec_class {
    ($ty:ty, { $($own:tt)* }) => {
        #[pymethods]
        impl $ty {
            $($own)*

            /// The spec as a dict (what ``from_dict`` and scenario files read).
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                $crate::spec::dict_of(py, $crate::spec::PySpec::spec(self))
            }

            /// The object of a spec dict (``to_dict()`` output; a missing tag is filled in).
            #[classmethod]
            fn from_dict(
                _cls: &Bound<'_, pyo3::types::PyType>,
                py: Python<'_>,
                d: &Bound<'_, PyAny>,
            ) -> PyResult<Self> {
                $crate::spec::class_from_dict::<Self>(py, d)
            }

            fn __reduce__<'py>(
                slf: &Bound<'py, Self>,
            ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
                $crate::spec::reduce(slf)
            }

            fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
                $crate::spec::attr_of(py, $crate::spec::PySpec::spec(self), <Self as $crate::spec::PySpec>::CLASS, name, <Self as $crate::spec::PySpec>::OPTIONAL)
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                $crate::spec::spec_repr(py, self)
            }

            fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
                other
                    .cast::<Self>()
                    .is_ok_and(|o| $crate::spec::PySpec::spec(&*o.borrow()) == $crate::spec::PySpec::spec(self))
            }
        }
    };
}
pub(crate) use spec_class;
