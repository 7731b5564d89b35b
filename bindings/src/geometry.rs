//! Geometry for the Python side, so that it never loops over points: nearest neighbours,
//! quaternions and rotations, the points between a grasp's fingers, and atomic file writes.

use std::path::PathBuf;

use nalgebra::Matrix3;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use r2s2r_env::math::{Point3, nearest_rotation, quaternion_xyzw, rotation_of_xyzw};
use r2s2r_env::sensing::NeighborGrid;
use r2s2r_env::sim::{FingerGap, Grasp, closing_extents as closing_extents_of};
use rayon::prelude::*;

use crate::detach::run;
use crate::error::Error;

fn points_of(name: &str, a: &PyReadonlyArray2<'_, f64>) -> Result<Vec<Point3>, Error> {
    let a = a.as_array();
    if a.ncols() != 3 {
        return Err(Error::Argument(format!("{name}: shape {:?}, expected (N, 3)", a.shape())));
    }
    Ok(a.rows().into_iter().map(|r| Point3::new(r[0], r[1], r[2])).collect())
}

/// Indices (int64) and distances (float64) of nearest points.
type Nearest<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);

/// For each of `queries` (M, 3), the index (int64) of its nearest point among `points` (N, 3)
/// and the distance to it (float64), exactly. Empty `points` give index -1 and distance inf.
#[pyfunction]
pub fn nearest_points<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    queries: PyReadonlyArray2<'py, f64>,
) -> PyResult<Nearest<'py>> {
    let (p, q) = (points_of("points", &points)?, points_of("queries", &queries)?);
    let (index, dist): (Vec<i64>, Vec<f64>) = run(py, move || {
        if p.is_empty() {
            return Ok((vec![-1; q.len()], vec![f64::INFINITY; q.len()]));
        }
        let grid = NeighborGrid::new(&p);
        Ok(q.par_iter()
            .map_init(Vec::new, |out, x| {
                grid.knn(x, 1, out);
                (out[0].1 as i64, out[0].0.sqrt())
            })
            .unzip())
    })?;
    Ok((Array1::from_vec(index).into_pyarray(py), Array1::from_vec(dist).into_pyarray(py)))
}

/// The 3 × 3 matrices of a (G, 3, 3) array named `name`.
fn matrices_of(name: &str, a: &PyReadonlyArray3<'_, f64>) -> Result<Vec<Matrix3<f64>>, Error> {
    let a = a.as_array();
    if a.shape()[1..] != [3, 3] {
        return Err(Error::Argument(format!("{name}: shape {:?}, expected (G, 3, 3)", a.shape())));
    }
    Ok(a.outer_iter().map(|m| Matrix3::from_fn(|i, j| m[[i, j]])).collect())
}

/// A (G, 3, 3) array of matrices.
fn matrix_array<'py>(py: Python<'py>, ms: &[Matrix3<f64>]) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let flat: Vec<f64> = ms.iter().flat_map(|m| m.transpose().as_slice().to_vec()).collect();
    let out = Array3::from_shape_vec((ms.len(), 3, 3), flat).map_err(|e| Error::Argument(e.to_string()))?;
    Ok(out.into_pyarray(py))
}

/// Unit quaternions xyzw (G, 4) of rotation matrices (G, 3, 3), with w ≥ 0.
#[pyfunction]
pub fn rotations_to_quaternions<'py>(
    py: Python<'py>,
    rotations: PyReadonlyArray3<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let ms = matrices_of("rotations", &rotations)?;
    let q: Vec<f64> = ms.iter().flat_map(quaternion_xyzw).collect();
    let out = Array2::from_shape_vec((ms.len(), 4), q).map_err(|e| Error::Argument(e.to_string()))?;
    Ok(out.into_pyarray(py))
}

/// Rotation matrices (G, 3, 3) of quaternions xyzw (G, 4), each normalized first.
#[pyfunction]
pub fn quaternions_to_rotations<'py>(
    py: Python<'py>,
    quaternions: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let a = quaternions.as_array();
    if a.ncols() != 4 {
        return Err(Error::Argument(format!("quaternions: shape {:?}, expected (G, 4)", a.shape())).into());
    }
    let ms: Vec<Matrix3<f64>> = a.rows().into_iter().map(|q| rotation_of_xyzw([q[0], q[1], q[2], q[3]])).collect();
    matrix_array(py, &ms)
}

/// The nearest rotations (G, 3, 3) of matrices (G, 3, 3): a network's float32 frames made
/// exactly orthonormal, determinant +1.
#[pyfunction]
pub fn nearest_rotations<'py>(
    py: Python<'py>,
    matrices: PyReadonlyArray3<'py, f64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let ms: Vec<Matrix3<f64>> = matrices_of("matrices", &matrices)?.iter().map(nearest_rotation).collect();
    matrix_array(py, &ms)
}

/// For each grasp (`poses` (G, 4, 4) frames, x closing, z approach) the smallest and largest
/// closing-axis coordinate (G, 2) of the `points` (N, 3) in the box between its fingers:
/// |x| ≤ `half_widths` (G,), |y| ≤ `half_thickness`, −`depth` ≤ z ≤ `front`; NaN where the box
/// holds no point.
#[pyfunction]
pub fn closing_extents<'py>(
    py: Python<'py>,
    poses: PyReadonlyArray3<'py, f64>,
    half_widths: Vec<f64>,
    points: PyReadonlyArray2<'py, f64>,
    half_thickness: f64,
    depth: f64,
    front: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = poses.as_array();
    if a.shape()[1..] != [4, 4] || a.shape()[0] != half_widths.len() {
        return Err(Error::Argument(format!(
            "poses, half_widths: shapes {:?} and ({},), expected (G, 4, 4) and (G,)",
            a.shape(),
            half_widths.len()
        ))
        .into());
    }
    let frames = a
        .outer_iter()
        .enumerate()
        .map(|(i, m)| {
            let v: Vec<f64> = m.iter().copied().collect();
            Grasp::from_row_major(&v, 0.0).map(|g| g.pose).map_err(|e| Error::Argument(format!("poses[{i}]: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let gaps: Vec<FingerGap> =
        half_widths.iter().map(|&half_width| FingerGap { half_width, half_thickness, depth, front }).collect();
    let cloud = points_of("points", &points)?;
    let ext = run(py, move || Ok(closing_extents_of(&frames, &gaps, &cloud)))?;
    let flat: Vec<f64> = ext.iter().flat_map(|e| e.unwrap_or([f64::NAN, f64::NAN])).collect();
    let out = Array2::from_shape_vec((ext.len(), 2), flat).map_err(|e| Error::Argument(e.to_string()))?;
    Ok(out.into_pyarray(py))
}

/// Writes `data` to `path` through a temporary sibling file with a unique name and a rename,
/// so that a reader never sees half a file and a failed write leaves the old file in place.
#[pyfunction]
pub fn write_atomic(py: Python<'_>, path: PathBuf, data: Vec<u8>) -> PyResult<()> {
    run(py, move || {
        r2s2r_env::io::write_atomic(&path, &data)
            .map_err(|e| Error::Argument(format!("{}: cannot write: {e}", path.display())))
    })
}

/// Refuses an output `out` that is one of `inputs` or holds one (ValueError): writing it would
/// destroy what the run reads.
#[pyfunction]
pub fn refuse_inputs(out: PathBuf, inputs: Vec<PathBuf>) -> PyResult<()> {
    Ok(r2s2r_env::io::refuse_inputs(&out, &inputs).map_err(Error::Output)?)
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(refuse_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(nearest_points, m)?)?;
    m.add_function(wrap_pyfunction!(rotations_to_quaternions, m)?)?;
    m.add_function(wrap_pyfunction!(quaternions_to_rotations, m)?)?;
    m.add_function(wrap_pyfunction!(nearest_rotations, m)?)?;
    m.add_function(wrap_pyfunction!(closing_extents, m)?)?;
    m.add_function(wrap_pyfunction!(write_atomic, m)?)?;
    Ok(())
}
