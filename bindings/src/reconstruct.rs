//! `r2s2r.reconstruct`: replicas from observations, ConvONet training samples, shape metrics.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use r2s2r_env::math::Point3;
use r2s2r_env::mesh::{InsideTest, ShapeMetrics, ShapeMetricsParams, read_mesh};
use r2s2r_env::objects::{ObjectModel, ObjectSet, ObjectSetParams, Split};
use r2s2r_env::reconstruct::{
    MiseParams, Normalization, OccupancyModel, OccupancySampleParams, ReconstructParams, RetrievalDatabase,
    ShapeMethod, occupancy_samples, reconstruct_scene,
};
use r2s2r_env::scene::{load_scene, load_scene_dir, save_scene};
use r2s2r_env::sensing::{Observation, ObserveParams, RgbImage, observe_scene, scene_picture, write_png};

use crate::detach::run;
use crate::error::Error;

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

/// Databases built in this process, by their source: building one builds every object's mesh.
static DATABASES: Mutex<Vec<(DatabaseKey, Arc<RetrievalDatabase>)>> = Mutex::new(Vec::new());

/// A database's source: train scenes, or the object set's train split, and objects per category.
type DatabaseKey = (Option<PathBuf>, usize);

fn cached_database(train_scenes: Option<PathBuf>, per_category: usize) -> Result<Arc<RetrievalDatabase>, Error> {
    let key = (train_scenes, per_category);
    if let Some((_, db)) = DATABASES.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return Ok(db.clone());
    }
    let db = Arc::new(database(key.0.clone(), key.1)?);
    DATABASES.lock().unwrap().push((key, db.clone()));
    Ok(db)
}

fn database(train_scenes: Option<PathBuf>, per_category: usize) -> Result<RetrievalDatabase, Error> {
    let models: Vec<ObjectModel> = match train_scenes {
        Some(dir) => {
            let scenes = load_scene_dir(&dir)?;
            let mut seen = std::collections::BTreeMap::new();
            for s in &scenes {
                for o in &s.objects {
                    seen.entry(o.model.id.clone()).or_insert_with(|| (*o.model).clone());
                }
            }
            seen.into_values().collect()
        }
        None => {
            let set = ObjectSet::generate(&ObjectSetParams::default());
            let mut count = std::collections::HashMap::new();
            let recipes: Vec<_> = set
                .split(Split::Train)
                .filter(|r| {
                    let c = count.entry(r.category()).or_insert(0usize);
                    *c += 1;
                    *c <= per_category
                })
                .collect();
            recipes.iter().map(|r| r.build()).collect::<Result<_, _>>()?
        }
    };
    Ok(RetrievalDatabase::new(models.iter()))
}

fn observe_params(noise: &str, level: f64, seed: u64) -> Result<ObserveParams, Error> {
    Ok(ObserveParams { noise: crate::sensing::noise_model(noise)?, level, seed, ..ObserveParams::default() })
}

/// Builds the replica of a scene from its observation (the paper's Algorithm 1) and writes it
/// in the scene format to `out_dir`, atomically, with its meshes.
///
/// Args:
///     scene: the observed scene `.json` (its objects' categories and materials, and the
///         ground truth for method "gt").
///     observation: an `.npz` from `observe` of that scene, or None to observe it here with
///         `noise`, `level` and `seed` on the default rig.
///     method: "convonet" (needs `model`), "retrieval", "gt" or "hull".
///     out_dir: where the replica `.json` and `meshes/` go.
///     model: an object with `encode(cloud)` ((N, 3) float32, normalized) and
///         `decode(points)` ((M, 3) float32) returning (M,) float32 logits.
///     train_scenes: scenes whose objects form the retrieval database (default: the object
///         set's train split, `per_category` meshes of each category).
///     upsampling_steps: MISE refinements of the 32³ lattice (2 gives 128³).
///     threshold: occupancy probability of the surface (default 0.2).
///     cache_dir: where convex decompositions are cached.
///     metrics_points: surface and volume samples of the shape metrics; 0 = no metrics.
///
/// Returns:
///     str: JSON with the replica path, its notes, `seconds` spent in reconstruction (clouds,
///     model, MISE, isosurface, decomposition; not observing, saving or scoring), and per
///     object its category, cloud size
///     and (if asked) chamfer_l1, iou, fscore_1pct and normal_consistency against the truth.
#[pyfunction]
#[pyo3(signature = (scene, observation, method, out_dir, model=None, train_scenes=None, per_category=8,
    upsampling_steps=2, threshold=0.2, cache_dir=None, metrics_points=100000, noise="kinect", level=1.0, seed=0))]
#[allow(clippy::too_many_arguments)]
pub fn reconstruct(
    py: Python<'_>,
    scene: PathBuf,
    observation: Option<PathBuf>,
    method: &str,
    out_dir: PathBuf,
    model: Option<Py<PyAny>>,
    train_scenes: Option<PathBuf>,
    per_category: usize,
    upsampling_steps: u32,
    threshold: f64,
    cache_dir: Option<PathBuf>,
    metrics_points: usize,
    noise: &str,
    level: f64,
    seed: u64,
) -> PyResult<String> {
    let method = method.to_string();
    if !["convonet", "retrieval", "gt", "hull"].contains(&method.as_str()) {
        return Err(Error::Argument(format!(
            "method: unknown value {method:?} (expected convonet, retrieval, gt or hull)"
        ))
        .into());
    }
    if method == "convonet" && model.is_none() {
        return Err(Error::Argument("model: method convonet needs an occupancy model".into()).into());
    }
    let observe = observe_params(noise, level, seed)?;
    let mut py_model = model.map(|m| PyModel { model: m, error: Mutex::new(None) });
    let result = run(py, || {
        let s = load_scene(&scene)?;
        let obs = match &observation {
            Some(p) => Observation::read_npz(p)?,
            None => observe_scene(&s, &observe)?,
        };
        let params = ReconstructParams {
            mise: MiseParams { upsampling_steps, threshold, ..MiseParams::default() },
            cache_dir: cache_dir.clone(),
            ..ReconstructParams::default()
        };
        let db;
        let mut m = match method.as_str() {
            "gt" => ShapeMethod::GroundTruth,
            "hull" => ShapeMethod::Hull,
            "retrieval" => {
                db = cached_database(train_scenes.clone(), per_category)?;
                ShapeMethod::Retrieval(&db)
            }
            _ => ShapeMethod::Learned { name: "convonet".into(), model: py_model.as_mut().expect("checked") },
        };
        let t0 = std::time::Instant::now();
        let (replica, report) = reconstruct_scene(&s, &obs, &mut m, &params)?;
        let seconds = t0.elapsed().as_secs_f64();
        let path = save_scene(&replica, &out_dir)?;
        let mp = ShapeMetricsParams {
            surface_points: metrics_points,
            volume_points: metrics_points,
            ..ShapeMetricsParams::default()
        };
        let objects: Vec<serde_json::Value> = s
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let mut v = serde_json::json!({
                    "object": o.model.id,
                    "category": o.category().to_string(),
                    "cloud_points": report.cloud_points[i],
                    "in_replica": report.replica_index[i].is_some(),
                });
                if metrics_points > 0 {
                    let truth = o.model.mesh.transformed(&o.pose);
                    let metrics = match report.replica_index[i] {
                        Some(j) => {
                            let r = &replica.objects[j];
                            ShapeMetrics::compare(&r.model.mesh.transformed(&r.pose), &truth, &mp)
                        }
                        None => ShapeMetrics { chamfer_l1: f64::NAN, iou: 0.0, fscore: 0.0, normal_consistency: 0.0 },
                    };
                    v["chamfer_l1"] = metrics.chamfer_l1.into();
                    v["iou"] = metrics.iou.into();
                    v["fscore_1pct"] = metrics.fscore.into();
                    v["normal_consistency"] = metrics.normal_consistency.into();
                }
                v
            })
            .collect();
        Ok(serde_json::json!({
            "replica": path.display().to_string(),
            "scene": s.id,
            "method": replica_method(&replica),
            "notes": report.notes,
            "evaluated": report.evaluated,
            "seconds": seconds,
            "stage_seconds": {
                "clouds": report.seconds.clouds,
                "shape": report.seconds.shape,
                "decompose": report.seconds.decompose,
            },
            "objects": objects,
        })
        .to_string())
    });
    if let Some(e) = py_model.and_then(|m| m.error.into_inner().unwrap()) {
        return Err(e);
    }
    result
}

fn replica_method(s: &r2s2r_env::scene::Scene) -> String {
    match &s.source {
        r2s2r_env::scene::SceneSource::Replica { method, .. } => method.clone(),
        _ => String::new(),
    }
}

/// ConvONet training samples from scenes: per visible object, its noisy, partial,
/// outlier-filtered cloud from the sensing pipeline and occupancy-labelled query points, both
/// in the object's normalized frame (Algorithm 2).
///
/// Args:
///     scenes: a directory of scene `.json` files (the train split).
///     noise, level, seed: the depth noise of the default rig (scene k uses seed + k).
///     cloud_points: points per cloud, drawn with replacement.
///     query_points: labelled queries per object, half uniform in [-0.55, 0.55]³ (padding
///         0.1), half near the surface.
///
/// Returns:
///     dict: `clouds` (S, cloud_points, 3) float32, `points` (S, query_points, 3) float32,
///     `occupancy` (S, query_points) bool, `categories` list of str.
#[pyfunction]
#[pyo3(signature = (scenes, noise="kinect", level=1.0, seed=0, cloud_points=3000, query_points=4096))]
pub fn training_samples<'py>(
    py: Python<'py>,
    scenes: PathBuf,
    noise: &str,
    level: f64,
    seed: u64,
    cloud_points: usize,
    query_points: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let base = observe_params(noise, level, seed)?;
    let params = OccupancySampleParams { cloud_points, query_points, ..OccupancySampleParams::default() };
    let (clouds, points, occ, cats) = run(py, move || {
        let scenes = load_scene_dir(&scenes)?;
        let bar = crate::detach::progress(scenes.len(), "samples");
        let mut out = (Vec::<f32>::new(), Vec::<f32>::new(), Vec::<bool>::new(), Vec::<String>::new());
        for (k, s) in scenes.iter().enumerate() {
            let seed_k = seed.wrapping_add(k as u64);
            let obs = observe_scene(s, &ObserveParams { seed: seed_k, ..base.clone() })?;
            for sample in occupancy_samples(s, &obs, &params, seed_k)? {
                out.0.extend(sample.cloud.iter().flatten());
                out.1.extend(sample.points.iter().flatten());
                out.2.extend(sample.occupancy);
                out.3.push(sample.category.to_string());
            }
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok(out)
    })?;
    let s = cats.len();
    let shape_err = |e: numpy::ndarray::ShapeError| Error::Argument(format!("sample arrays: {e}"));
    let d = PyDict::new(py);
    d.set_item(
        "clouds",
        numpy::ndarray::Array3::from_shape_vec((s, cloud_points, 3), clouds).map_err(shape_err)?.into_pyarray(py),
    )?;
    d.set_item(
        "points",
        numpy::ndarray::Array3::from_shape_vec((s, query_points, 3), points).map_err(shape_err)?.into_pyarray(py),
    )?;
    d.set_item(
        "occupancy",
        numpy::ndarray::Array2::from_shape_vec((s, query_points), occ).map_err(shape_err)?.into_pyarray(py),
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
#[pyo3(signature = (scene, replica, out, width=360, height=270))]
pub fn show_replica(
    py: Python<'_>,
    scene: PathBuf,
    replica: PathBuf,
    out: PathBuf,
    width: usize,
    height: usize,
) -> PyResult<()> {
    if width < 16 || height < 16 || width > 4096 || height > 4096 {
        return Err(Error::Argument(format!("width, height: values {width}, {height} must be within 16-4096")).into());
    }
    run(py, move || {
        let a = scene_picture(&load_scene(&scene)?, width, height)?;
        let b = scene_picture(&load_scene(&replica)?, width, height)?;
        let mut data = a.data;
        data.extend_from_slice(&b.data);
        write_png(&out, &RgbImage { width: a.width, height: a.height + b.height, data })?;
        Ok(())
    })
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(training_samples, m)?)?;
    m.add_function(wrap_pyfunction!(mesh_contains, m)?)?;
    m.add_function(wrap_pyfunction!(show_replica, m)?)?;
    Ok(())
}
