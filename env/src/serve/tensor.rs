//! dm_env_rpc tensors: reading settings and actions out of them (with the protocol's
//! broadcasting and variable dimension), writing observations into them, and their specs.

use super::ServeError;
use super::proto::tensor::{
    BoolArray, DoubleArray, FloatArray, Int32Array, Int64Array, Payload, StringArray, Uint32Array, Uint64Array,
};
use super::proto::tensor_spec::{Value, value};
use super::proto::{DataType, Tensor, TensorSpec};

/// The dm_env_rpc name of a payload's type, for errors.
fn type_name(t: &Tensor) -> &'static str {
    match &t.payload {
        None => "empty",
        Some(Payload::Floats(_)) => "float",
        Some(Payload::Doubles(_)) => "double",
        Some(Payload::Int8s(_)) => "int8",
        Some(Payload::Int32s(_)) => "int32",
        Some(Payload::Int64s(_)) => "int64",
        Some(Payload::Uint8s(_)) => "uint8",
        Some(Payload::Uint32s(_)) => "uint32",
        Some(Payload::Uint64s(_)) => "uint64",
        Some(Payload::Bools(_)) => "bool",
        Some(Payload::Strings(_)) => "string",
        Some(Payload::Protos(_)) => "proto",
    }
}

/// The number of elements in the payload.
fn payload_len(t: &Tensor) -> usize {
    match &t.payload {
        None => 0,
        Some(Payload::Floats(a)) => a.array.len(),
        Some(Payload::Doubles(a)) => a.array.len(),
        Some(Payload::Int8s(a)) => a.array.len(),
        Some(Payload::Int32s(a)) => a.array.len(),
        Some(Payload::Int64s(a)) => a.array.len(),
        Some(Payload::Uint8s(a)) => a.array.len(),
        Some(Payload::Uint32s(a)) => a.array.len(),
        Some(Payload::Uint64s(a)) => a.array.len(),
        Some(Payload::Bools(a)) => a.array.len(),
        Some(Payload::Strings(a)) => a.array.len(),
        Some(Payload::Protos(a)) => a.array.len(),
    }
}

/// Checks `t`'s declared shape against `expected` (the protocol's rules: at most one `-1`
/// dimension, filled from the payload; a one-element payload broadcasts to the shape);
/// returns whether the payload is such a broadcast scalar.
fn check_shape(t: &Tensor, name: &str, expected: &[usize]) -> Result<bool, ServeError> {
    let n = payload_len(t);
    let want: usize = expected.iter().product();
    let bad = |reason: String| ServeError::argument(name, format!("shape {:?} with {n} elements", t.shape), reason);
    if t.shape.is_empty() {
        // No shape: a scalar, or a flat payload of the right count.
        return if n == 1 || n == want {
            Ok(n == 1 && want != 1)
        } else {
            Err(bad(format!("expected {want} elements")))
        };
    }
    if t.shape.iter().filter(|&&d| d < 0).count() > 1 {
        return Err(bad("at most one dimension may be variable (-1)".into()));
    }
    if t.shape.len() != expected.len() {
        return Err(bad(format!("expected shape {expected:?}")));
    }
    for (&d, &e) in t.shape.iter().zip(expected) {
        if d >= 0 && d as usize != e {
            return Err(bad(format!("expected shape {expected:?}")));
        }
    }
    match n {
        1 if want != 1 => Ok(true),
        n if n == want => Ok(false),
        _ => Err(bad(format!("expected {want} elements for shape {expected:?}"))),
    }
}

/// The `len` doubles of a double tensor of shape `[len]` (or a broadcast scalar).
pub fn read_doubles(t: &Tensor, name: &str, len: usize) -> Result<Vec<f64>, ServeError> {
    let Some(Payload::Doubles(a)) = &t.payload else {
        return Err(ServeError::argument(name, type_name(t), "expected a double tensor"));
    };
    let broadcast = check_shape(t, name, &[len])?;
    Ok(if broadcast { vec![a.array[0]; len] } else { a.array.clone() })
}

/// A setting as JSON: a one-element tensor as a scalar, else a flat array (strings, bools and
/// numbers; an unsigned or signed integer stays an integer).
pub fn to_json(t: &Tensor, name: &str) -> Result<serde_json::Value, ServeError> {
    use serde_json::Value as J;
    let list: Vec<J> = match &t.payload {
        None => return Err(ServeError::argument(name, "empty", "a setting needs a value")),
        Some(Payload::Floats(a)) => a.array.iter().map(|&v| J::from(v as f64)).collect(),
        Some(Payload::Doubles(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Int8s(a)) => a.array.iter().map(|&v| J::from(v as i8)).collect(),
        Some(Payload::Int32s(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Int64s(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Uint8s(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Uint32s(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Uint64s(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Bools(a)) => a.array.iter().map(|&v| J::from(v)).collect(),
        Some(Payload::Strings(a)) => a.array.iter().map(|v| J::from(v.as_str())).collect(),
        Some(Payload::Protos(_)) => return Err(ServeError::argument(name, "proto", "settings are not protos")),
    };
    // JSON has no NaN or infinity: serde_json made them null.
    if list.iter().any(J::is_null) {
        return Err(ServeError::argument(name, "non-finite", "settings must be finite"));
    }
    // A one-element tensor without a shape is a scalar; anything else is a list.
    Ok(if list.len() == 1 && t.shape.is_empty() { list.into_iter().next().unwrap_or(J::Null) } else { J::Array(list) })
}

/// A float tensor of `shape`.
pub fn floats(shape: &[usize], array: Vec<f32>) -> Tensor {
    Tensor { shape: dims(shape), payload: Some(Payload::Floats(FloatArray { array })) }
}

/// A double scalar.
pub fn double(v: f64) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Doubles(DoubleArray { array: vec![v] })) }
}

/// A uint32 tensor of `shape`.
pub fn uint32s(shape: &[usize], array: Vec<u32>) -> Tensor {
    Tensor { shape: dims(shape), payload: Some(Payload::Uint32s(Uint32Array { array })) }
}

/// A uint8 tensor of `shape`.
pub fn uint8s(shape: &[usize], array: Vec<u8>) -> Tensor {
    Tensor { shape: dims(shape), payload: Some(Payload::Uint8s(super::proto::tensor::Uint8Array { array })) }
}

/// An int32 tensor of `shape`.
pub fn int32s(shape: &[usize], array: Vec<i32>) -> Tensor {
    Tensor { shape: dims(shape), payload: Some(Payload::Int32s(Int32Array { array })) }
}

/// An int64 scalar.
pub fn int64(v: i64) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Int64s(Int64Array { array: vec![v] })) }
}

/// A uint64 scalar.
pub fn uint64(v: u64) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Uint64s(Uint64Array { array: vec![v] })) }
}

/// A bool scalar.
pub fn boolean(v: bool) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Bools(BoolArray { array: vec![v] })) }
}

/// A string scalar.
pub fn string(v: &str) -> Tensor {
    Tensor { shape: vec![], payload: Some(Payload::Strings(StringArray { array: vec![v.to_string()] })) }
}

fn dims(shape: &[usize]) -> Vec<i32> {
    shape.iter().map(|&d| d as i32).collect()
}

/// Bounds of a spec: one value for every element, or one per element.
#[derive(Clone, Debug)]
pub enum Bound {
    /// Doubles.
    Doubles(Vec<f64>),
    /// Floats.
    Floats(Vec<f32>),
    /// Unsigned 32-bit.
    Uint32s(Vec<u32>),
    /// Signed 32-bit.
    Int32s(Vec<i32>),
    /// Bytes.
    Uint8s(Vec<u8>),
}

impl Bound {
    fn value(self) -> Value {
        let payload = match self {
            Bound::Doubles(array) => value::Payload::Doubles(DoubleArray { array }),
            Bound::Floats(array) => value::Payload::Floats(FloatArray { array }),
            Bound::Uint32s(array) => value::Payload::Uint32s(Uint32Array { array }),
            Bound::Int32s(array) => value::Payload::Int32s(Int32Array { array }),
            Bound::Uint8s(array) => value::Payload::Uint8s(super::proto::tensor::Uint8Array { array }),
        };
        Value { payload: Some(payload) }
    }
}

/// A tensor spec.
pub fn spec(name: &str, dtype: DataType, shape: &[usize], bounds: Option<(Bound, Bound)>) -> TensorSpec {
    let (min, max) = match bounds {
        Some((lo, hi)) => (Some(lo.value()), Some(hi.value())),
        None => (None, None),
    };
    TensorSpec { name: name.into(), shape: dims(shape), dtype: dtype as i32, min, max }
}

#[cfg(test)]
mod test {
    use super::*;

    fn doubles(shape: Vec<i32>, array: Vec<f64>) -> Tensor {
        Tensor { shape, payload: Some(Payload::Doubles(DoubleArray { array })) }
    }

    #[test]
    fn actions_follow_the_protocols_shape_rules() {
        assert_eq!(read_doubles(&doubles(vec![3], vec![1.0, 2.0, 3.0]), "a", 3).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(read_doubles(&doubles(vec![-1], vec![1.0, 2.0, 3.0]), "a", 3).unwrap(), [1.0, 2.0, 3.0]);
        assert_eq!(read_doubles(&doubles(vec![3], vec![0.5]), "a", 3).unwrap(), [0.5; 3], "broadcast");
        assert_eq!(read_doubles(&doubles(vec![], vec![1.0, 2.0, 3.0]), "a", 3).unwrap(), [1.0, 2.0, 3.0]);
        let e = read_doubles(&doubles(vec![3, 1], vec![0.0; 3]), "grasp", 3).unwrap_err();
        assert!(e.to_string().contains("grasp: value shape [3, 1]"), "{e}");
        assert!(read_doubles(&doubles(vec![4], vec![0.0; 4]), "a", 3).is_err());
        assert!(read_doubles(&doubles(vec![3], vec![0.0; 2]), "a", 3).is_err());
        assert!(read_doubles(&floats(&[3], vec![0.0; 3]), "a", 3).unwrap_err().to_string().contains("float"));
    }

    #[test]
    fn settings_become_json() {
        assert_eq!(to_json(&string("tsdf"), "obs_mode").unwrap(), serde_json::json!("tsdf"));
        assert_eq!(to_json(&uint64(7), "seed").unwrap(), serde_json::json!(7));
        let size = Tensor { shape: vec![2], payload: Some(Payload::Int64s(Int64Array { array: vec![64, 48] })) };
        assert_eq!(to_json(&size, "image_size").unwrap(), serde_json::json!([64, 48]));
        assert!(to_json(&double(f64::NAN), "noise_level").is_err());
    }
}
