//! `r2s2r.reconstruct`: replicas from observations, ConvONet training samples, shape metrics.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use r2s2r_env::math::Point3;
use r2s2r_env::mesh::{InsideTest, read_mesh};
use r2s2r_env::reconstruct::{Normalization, OccupancyModel, OccupancySampleParams};
use r2s2r_env::scene::load_scene;
use r2s2r_env::sensing::{replica_picture, write_png};
use r2s2r_env::stage::{
    ReconstructMethod, ReconstructReport, ReplicaJob, RetrievalSource, build_replica,
    training_samples as training_samples_of,
};

use crate::detach::run;
use crate::error::Error;
use crate::sensing::PyObserveParams;
use crate::values::value_class;

/// A Python object with `encode(cloud)` and `decode(points) -> logits`, called with the GIL
/// held only for the call itself. The first Python error is kept and reported after MISE.
struct PyModel {
    model: Py<PyAny>,
    error: Mutex<Option<PyErr>>,
}

impl PyModel {
    fn fail(&self, e: PyErr) {
        let mut slot = self.error.lock().unwrap();
        if slot.is_none() {
            *slot = Some(e);
        }
    }
}

impl OccupancyModel for PyModel {
    fn encode(&mut self, cloud: &[[f32; 3]], _n: &Normalization) {
        let r = Python::attach(|py| -> PyResult<()> {
            let a = numpy::ndarray::Array2::from_shape_vec((cloud.len(), 3), cloud.concat()).expect("n × 3");
            self.model.call_method1(py, "encode", (a.into_pyarray(py),))?;
            Ok(())
        });
        if let Err(e) = r {
            self.fail(e);
        }
    }

    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32> {
        if self.error.lock().unwrap().is_some() {
            return Vec::new();
        }
        let r = Python::attach(|py| -> PyResult<Vec<f32>> {
            let a = numpy::ndarray::Array2::from_shape_vec((points.len(), 3), points.concat()).expect("n × 3");
            let out = self.model.call_method1(py, "decode", (a.into_pyarray(py),))?;
            let arr = out.bind(py).cast::<PyArray1<f32>>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err("decode must return a 1-D float32 numpy array of logits")
            })?;
            Ok(arr.readonly().as_slice()?.to_vec())
        });
        r.unwrap_or_else(|e| {
            self.fail(e);
            Vec::new()
        })
    }
}

value_class!(
    /// What `reconstruct` built: the replica file, the scene, the method, notes, seconds per
    /// stage, and per source object its cloud size, whether it is in the replica and (when
    /// asked) Chamfer-L1, IoU, F-score and normal consistency against the truth.
    PyReconstructReport(ReconstructReport) as "ReconstructReport", new: none
);

value_class!(
    /// Where the retrieval baseline's database comes from: `train_scenes` (a scene folder) or
    /// the object set's train split, `per_category` objects of each category.
    PyRetrievalSource(RetrievalSource) as "RetrievalSource", new: default
);

/// Builds the replica of a scene from its observation (the paper's Algorithm 1) and writes it
/// in the scene format to `out_dir`, atomically, with its meshes.
///
/// Args:
///     scene: the observed scene `.json` (its objects' categories and materials, and the
///         ground truth for method "gt").
///     observation: an `.npz` from `observe` of that scene, or None to observe it here with
///         `observe`.
///     method: "convonet" (needs `model`), "retrieval", "gt" or "hull".
///     out_dir: where the replica `.json` and `meshes/` go.
///     model: an object with `encode(cloud)` ((N, 3) float32, normalized) and
///         `decode(points)` ((M, 3) float32) returning (M,) float32 logits.
///     retrieval: the retrieval database's source.
///     upsampling_steps: MISE refinements of the 32³ lattice (2 gives 128³).
///     threshold: occupancy probability of the surface.
///     cache_dir: where convex decompositions are cached.
///     metrics_points: surface and volume samples of the shape metrics; 0 = no metrics.
///     observe: how a missing observation is made.
///     allow_fallback: accept a replica in which the method built no object (each fell back
///         to its convex hull or was left out); otherwise that is an error.
#[pyfunction]
#[pyo3(signature = (scene, observation, method, out_dir, model=None, retrieval=None,
    upsampling_steps=None, threshold=None, cache_dir=None, metrics_points=0, observe=None,
    allow_fallback=false))]
#[allow(clippy::too_many_arguments)]
pub fn reconstruct(
    py: Python<'_>,
    scene: PathBuf,
    observation: Option<PathBuf>,
    method: &str,
    out_dir: PathBuf,
    model: Option<Py<PyAny>>,
    retrieval: Option<PyRef<'_, PyRetrievalSource>>,
    upsampling_steps: Option<u32>,
    threshold: Option<f64>,
    cache_dir: Option<PathBuf>,
    metrics_points: usize,
    observe: Option<PyRef<'_, PyObserveParams>>,
    allow_fallback: bool,
) -> PyResult<PyReconstructReport> {
    let method: ReconstructMethod = method.parse().map_err(Error::from)?;
    let mut job = ReplicaJob::new(&scene, method, &out_dir);
    job.observation = observation;
    if let Some(o) = observe {
        job.observe = o.0.clone();
    }
    if let Some(r) = retrieval {
        job.retrieval = r.0.clone();
    }
    let mise = &mut job.params.mise;
    mise.upsampling_steps = upsampling_steps.unwrap_or(mise.upsampling_steps);
    mise.threshold = threshold.unwrap_or(mise.threshold);
    job.params.cache_dir = cache_dir;
    job.params.allow_fallback = allow_fallback;
    job.metrics_points = metrics_points;
    let mut py_model = model.map(|m| PyModel { model: m, error: Mutex::new(None) });
    let result = run(py, || {
        let m = py_model.as_mut().map(|m| m as &mut dyn OccupancyModel);
        Ok(build_replica(&job, m)?)
    });
    if let Some(e) = py_model.and_then(|m| m.error.into_inner().unwrap_or_else(|e| e.into_inner())) {
        return Err(e);
    }
    result.map(PyReconstructReport)
}

/// ConvONet training samples from scenes: per visible object, its noisy, partial,
/// outlier-filtered cloud from the sensing pipeline and occupancy-labelled query points, both
/// in the object's normalized frame (Algorithm 2).
///
/// Args:
///     scenes: a directory of scene `.json` files (the train split).
///     observe: the rig and depth noise; scene k uses seed `observe.seed + k`.
///     cloud_points: points per cloud, drawn with replacement (default: the core's).
///     query_points: labelled queries per object (default: the core's), half uniform in the
///         padded cube, half near the surface.
///
/// Returns:
///     dict: `clouds` (S, cloud_points, 3) float32, `points` (S, query_points, 3) float32,
///     `occupancy` (S, query_points) bool, `categories` list of str.
#[pyfunction]
#[pyo3(signature = (scenes, observe, cloud_points=None, query_points=None))]
pub fn training_samples<'py>(
    py: Python<'py>,
    scenes: PathBuf,
    observe: PyRef<'py, PyObserveParams>,
    cloud_points: Option<usize>,
    query_points: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let observe = observe.0.clone();
    let mut params = OccupancySampleParams::default();
    params.cloud_points = cloud_points.unwrap_or(params.cloud_points);
    params.query_points = query_points.unwrap_or(params.query_points);
    let (n_cloud, n_query) = (params.cloud_points, params.query_points);
    let samples = run(py, move || {
        let bar = crate::detach::progress(0, "samples");
        let mut done = |k: usize, n: usize| {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        };
        let out = training_samples_of(&scenes, &observe, &params, &mut done)?;
        bar.finish_and_clear();
        Ok(out)
    })?;
    let s = samples.len();
    let clouds: Vec<f32> = samples.iter().flat_map(|x| x.cloud.iter().flatten().copied()).collect();
    let points: Vec<f32> = samples.iter().flat_map(|x| x.points.iter().flatten().copied()).collect();
    let occ: Vec<bool> = samples.iter().flat_map(|x| x.occupancy.iter().copied()).collect();
    let cats: Vec<String> = samples.iter().map(|x| x.category.to_string()).collect();
    let shape_err = |e: numpy::ndarray::ShapeError| Error::Argument(format!("sample arrays: {e}"));
    let d = PyDict::new(py);
    d.set_item(
        "clouds",
        numpy::ndarray::Array3::from_shape_vec((s, n_cloud, 3), clouds).map_err(shape_err)?.into_pyarray(py),
    )?;
    d.set_item(
        "points",
        numpy::ndarray::Array3::from_shape_vec((s, n_query, 3), points).map_err(shape_err)?.into_pyarray(py),
    )?;
    d.set_item(
        "occupancy",
        numpy::ndarray::Array2::from_shape_vec((s, n_query), occ).map_err(shape_err)?.into_pyarray(py),
    )?;
    d.set_item("categories", PyList::new(py, cats)?)?;
    Ok(d)
}

/// Which of `points` ((N, 3) float64, metres) lie inside the closed mesh file `mesh`.
#[pyfunction]
pub fn mesh_contains<'py>(
    py: Python<'py>,
    mesh: PathBuf,
    points: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    if points.shape()[1] != 3 {
        return Err(Error::Argument(format!("points: shape {:?}, expected (N, 3)", points.shape())).into());
    }
    let pts: Vec<Point3> = points.as_array().rows().into_iter().map(|r| Point3::new(r[0], r[1], r[2])).collect();
    let inside = run(py, move || {
        let m = read_mesh(&mesh)?;
        Ok(InsideTest::new(&m).contains_all(&pts))
    })?;
    Ok(inside.into_pyarray(py))
}

/// Draws a scene above its replica (each as the oblique and top views of `show_scene`) into
/// one PNG, atomically.
#[pyfunction]
pub fn show_replica(
    py: Python<'_>,
    scene: PathBuf,
    replica: PathBuf,
    out: PathBuf,
    width: usize,
    height: usize,
) -> PyResult<()> {
    run(py, move || {
        let image = replica_picture(&load_scene(&scene)?, &load_scene(&replica)?, width, height)?;
        write_png(&out, &image)?;
        Ok(())
    })
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(training_samples, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_contains, m)?)?;
    m.add_function(wrap_pyfunction!(show_replica, m)?)?;
    m.add_class::<PyReconstructReport>()?;
    m.add_class::<PyRetrievalSource>()?;
    Ok(())
}
