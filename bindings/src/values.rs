//! The core's configuration, value and report types as Python classes: newtypes over the
//! `serde` types of `r2s2r-env`, built from the core's defaults with keyword arguments that
//! replace fields, read through attributes, compared with `==`, and pickled as their JSON.

use pyo3::exceptions::{PyAttributeError, PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::error::Error;

/// A Python value as JSON: `None`, bools, ints, floats, strings, lists, tuples, dicts with
/// string keys, and any object with a `to_dict()` (the classes of this module). `field` names
/// the value in errors.
pub fn json_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() || (!obj.is_instance_of::<PyFloat>() && obj.hasattr("__index__")?) {
        let i = obj.call_method0("__index__")?;
        if let Ok(v) = i.extract::<i64>() {
            return Ok(v.into());
        }
        return Ok(i
            .extract::<u64>()
            .map_err(|_| Error::Argument(format!("{field}: value {i} is out of range")))?
            .into());
    }
    if obj.is_instance_of::<PyFloat>() || obj.hasattr("__float__")? && !obj.is_instance_of::<PyString>() {
        let v: f64 = obj.call_method0("__float__")?.extract()?;
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| Error::Argument(format!("{field}: value {v} is not a finite number")).into());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| Error::Argument(format!("{field}: key {k} is not a string")))?;
            let value = json_of(&v, &format!("{field}.{key}"))?;
            m.insert(key, value);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return items.iter().enumerate().map(|(i, v)| json_of(v, &format!("{field}[{i}]"))).collect();
    }
    if obj.hasattr("to_dict")? {
        return json_of(&obj.call_method0("to_dict")?, field);
    }
    if obj.hasattr("tolist")? {
        // numpy arrays
        return json_of(&obj.call_method0("tolist")?, field);
    }
    Err(PyTypeError::new_err(format!("{field}: a {} cannot be a field value", obj.get_type().name()?)))
}

/// JSON as Python values (dicts, lists, floats, ints, strings, `None`).
pub fn py_of(py: Python<'_>, value: &Value) -> PyResult<Py<PyAny>> {
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (value.to_string(),))?.unbind())
}

/// `value` with `update`'s entries written over it, recursively. Every key must already be a
/// field of `value` (so a misspelt keyword is refused, not ignored), except under a field whose
/// value is `None`. A dict with a `kind` replaces a tagged value (a rig, a noise model) whole.
fn merge(value: &mut Value, update: Value, path: &str, class: &str) -> Result<(), Error> {
    match (value, update) {
        (Value::Object(base), Value::Object(new))
            if !new.contains_key("kind") || base.get("kind") == new.get("kind") =>
        {
            for (k, v) in new {
                let here = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match base.get_mut(&k) {
                    Some(slot) => merge(slot, v, &here, class)?,
                    None => {
                        let mut known: Vec<&String> = base.keys().collect();
                        known.sort();
                        let known: Vec<&str> = known.iter().map(|s| s.as_str()).collect();
                        return Err(Error::Argument(format!(
                            "{class}: unknown field {here:?} (fields{}: {})",
                            if path.is_empty() { String::new() } else { format!(" of {path}") },
                            known.join(", ")
                        )));
                    }
                }
            }
            Ok(())
        }
        (slot, new) => {
            *slot = new;
            Ok(())
        }
    }
}

/// `base` with the keyword arguments `fields` replacing some of its fields.
pub fn with_fields<T: Serialize + DeserializeOwned>(
    base: &T,
    class: &str,
    fields: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let start = serde_json::to_value(base).map_err(|e| Error::Argument(format!("{class}: {e}")))?;
    let mut value = start.clone();
    let update = match fields {
        Some(f) => json_of(f.as_any(), class)?,
        None => Value::Object(Map::new()),
    };
    merge(&mut value, update.clone(), "", class)?;
    serde_json::from_value(value).map_err(|e| {
        // serde names the type, not the field: find the field whose value alone is refused.
        let field = leaves(&update, "").into_iter().find(|(path, leaf)| {
            let mut one = start.clone();
            merge(&mut one, nest(path, leaf.clone()), "", class).is_ok() && serde_json::from_value::<T>(one).is_err()
        });
        match field {
            Some((path, leaf)) => Error::Argument(format!("{class}.{path}: value {leaf}: {e}")).into(),
            None => Error::Argument(format!("{class}: {e}")).into(),
        }
    })
}

/// The leaf values of `v` by dotted path (a dict with a `kind` is one leaf).
fn leaves(v: &Value, path: &str) -> Vec<(String, Value)> {
    match v {
        Value::Object(m) if !m.contains_key("kind") => m
            .iter()
            .flat_map(|(k, x)| leaves(x, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }))
            .collect(),
        _ => vec![(path.to_string(), v.clone())],
    }
}

/// `{"a": {"b": leaf}}` of the path `a.b`.
fn nest(path: &str, leaf: Value) -> Value {
    path.rsplit('.').fold(leaf, |inner, key| {
        let mut m = Map::new();
        m.insert(key.to_string(), inner);
        Value::Object(m)
    })
}

/// The JSON text of a core value.
pub fn json_text<T: Serialize>(value: &T) -> String {
    serde_json::to_string(value).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// A core value from its JSON text.
pub fn from_json_text<T: DeserializeOwned>(class: &str, text: &str) -> PyResult<T> {
    Ok(serde_json::from_str(text).map_err(|e| Error::Argument(format!("{class}: {e}")))?)
}

/// Field `name` of a core value as a Python value; `missing` makes the error.
pub fn field_of<T: Serialize>(
    py: Python<'_>,
    value: &T,
    class: &str,
    name: &str,
    missing: fn(String) -> PyErr,
) -> PyResult<Py<PyAny>> {
    match serde_json::to_value(value) {
        Ok(Value::Object(m)) => match m.get(name) {
            Some(v) => py_of(py, v),
            None => Err(missing(format!("{class} has no field {name:?}"))),
        },
        _ => Err(missing(format!("{class} has no field {name:?}"))),
    }
}

/// The error of a missing attribute.
pub fn no_attribute(msg: String) -> PyErr {
    PyAttributeError::new_err(msg)
}

/// The error of a missing key.
pub fn no_key(msg: String) -> PyErr {
    PyKeyError::new_err(msg)
}

/// Declares a Python class over a core `serde` type. `new: default` builds it from
/// `Default::default()` and keyword fields; `new: kind` first picks a named variant with
/// `FromStr` (`CameraRig("hemisphere", count=4)`); `new: none` is for reports, which only the
/// core makes. Every class has attribute and item access to its fields, `to_dict`, `to_json`,
/// `from_json`, `replace(**fields)`, `==`, a JSON `repr`, and pickles as its JSON.
macro_rules! value_class {
    ($(#[$doc:meta])* $name:ident($core:ty) as $pyname:literal, new: default $(, methods: { $($extra:tt)* })?) => {
        $crate::values::value_class!(@class $(#[$doc])* $name($core) as $pyname, {
            $($($extra)*)?
            /// The core's defaults, with `fields` replacing some of them.
            #[new]
            #[pyo3(signature = (**fields))]
            fn new(fields: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<Self> {
                $crate::values::with_fields(&<$core>::default(), $pyname, fields).map($name)
            }
        });
    };
    ($(#[$doc:meta])* $name:ident($core:ty) as $pyname:literal, new: kind $(, methods: { $($extra:tt)* })?) => {
        $crate::values::value_class!(@class $(#[$doc])* $name($core) as $pyname, {
            $($($extra)*)?
            /// The variant named `kind` (default: the core's default) with its reference
            /// parameters, with `fields` replacing some of them.
            #[new]
            #[pyo3(signature = (kind=None, **fields))]
            fn new(kind: Option<&str>, fields: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<Self> {
                let base: $core = match kind {
                    Some(k) => k.parse().map_err($crate::error::Error::from)?,
                    None => <$core>::default(),
                };
                $crate::values::with_fields(&base, $pyname, fields).map($name)
            }
        });
    };
    ($(#[$doc:meta])* $name:ident($core:ty) as $pyname:literal, new: none $(, methods: { $($extra:tt)* })?) => {
        $crate::values::value_class!(@class $(#[$doc])* $name($core) as $pyname, {
            $($($extra)*)?
        });
    };
    (@class $(#[$doc:meta])* $name:ident($core:ty) as $pyname:literal, { $($new:tt)* }) => {
        $(#[$doc])*
        #[pyclass(module = "r2s2r._r2s2r", name = $pyname, eq)]
        #[derive(Clone, PartialEq)]
        pub struct $name(pub $core);

        #[pymethods]
        impl $name {
            $($new)*

            /// The value from the JSON text of `to_json`.
            #[classmethod]
            fn from_json(_cls: &Bound<'_, pyo3::types::PyType>, text: &str) -> PyResult<Self> {
                $crate::values::from_json_text($pyname, text).map($name)
            }

            /// The value as JSON text (the core's serde form).
            fn to_json(&self) -> String {
                $crate::values::json_text(&self.0)
            }

            /// The value as a dict of plain Python values.
            fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
                let v = serde_json::to_value(&self.0).map_err(|e| $crate::error::Error::Argument(e.to_string()))?;
                $crate::values::py_of(py, &v)
            }

            /// A copy with `fields` replaced.
            #[pyo3(signature = (**fields))]
            fn replace(&self, fields: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<Self> {
                $crate::values::with_fields(&self.0, $pyname, fields).map($name)
            }

            fn __getattr__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
                $crate::values::field_of(py, &self.0, $pyname, name, $crate::values::no_attribute)
            }

            fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
                $crate::values::field_of(py, &self.0, $pyname, name, $crate::values::no_key)
            }

            fn __repr__(&self) -> String {
                format!("{}.from_json({:?})", $pyname, $crate::values::json_text(&self.0))
            }

            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
                let text = $crate::values::json_text(&slf.borrow().0);
                Ok((slf.get_type().getattr("from_json")?, (text,)))
            }
        }
    };
}
pub(crate) use value_class;
