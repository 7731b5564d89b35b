//! `r2s2r.sensing`: posed depth cameras with noise, instance masks, and scene pictures.

use std::path::PathBuf;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use r2s2r_env::bench::{SensingBenchParams, bench_sensing as run_bench};
use r2s2r_env::math::Point3;
use r2s2r_env::sensing::{
    Camera, CameraRig, GraspMark, NoiseModel, ObjectCloudParams, Observation, ObserveParams, PointCloud, TsdfParams,
    estimate_normals as normals, grasp_picture, remove_radius_outliers, remove_statistical_outliers, scene_picture,
    write_png,
};
use r2s2r_env::stage::{ObserveReport, observe_file};

use crate::detach::run;
use crate::error::Error;
use crate::values::value_class;

value_class!(
    /// Where the cameras of an observation stand: `CameraRig("ring", count=6, radius=0.6,
    /// height=0.5)`, `CameraRig("hemisphere", ...)` or `CameraRig("side")` (GIGA's single view).
    PyCameraRig(CameraRig) as "CameraRig", new: kind, methods: {
        /// The rig `kind` from the command line's settings: `count` cameras at horizontal
        /// distance `radius` and height `height`, m (a hemisphere at the same distance from the
        /// table centre; `side` ignores them).
        #[staticmethod]
        fn from_settings(kind: &str, count: usize, radius: f64, height: f64) -> PyResult<Self> {
            Ok(PyCameraRig(CameraRig::from_settings(kind, count, radius, height).map_err(Error::from)?))
        }
    }
);

value_class!(
    /// Depth noise: `NoiseModel("none")`, `NoiseModel("kinect")` (SimKinect, the paper's) or
    /// `NoiseModel("gamma")` (GIGA), each with its reference parameters as fields.
    PyNoiseModel(NoiseModel) as "NoiseModel", new: kind
);

value_class!(
    /// How a scene is observed: the rig, the intrinsics, the noise, its level and seed.
    PyObserveParams(ObserveParams) as "ObserveParams", new: default
);

value_class!(
    /// What `observe` wrote: the file, the scene, the views, the image size, valid pixels per view.
    PyObserveReport(ObserveReport) as "ObserveReport", new: none
);

/// Observes the scene file `scene` with `params` and writes depth, masks, intrinsics and
/// extrinsics to the `.npz` `out`, atomically. The same seed gives the same bytes.
#[pyfunction]
pub fn observe(
    py: Python<'_>,
    scene: PathBuf,
    out: PathBuf,
    params: PyRef<'_, PyObserveParams>,
) -> PyResult<PyObserveReport> {
    let params = params.0.clone();
    run(py, move || Ok(observe_file(&scene, &out, &params)?)).map(PyObserveReport)
}

/// Reads an observation `.npz` into numpy arrays (moved, not copied, from Rust).
///
/// Args:
///     path: an observation written by `observe`.
///
/// Returns:
///     dict: depth float32 (K, H, W) metres (0 = no measurement); masks uint16 (K, H, W)
///     (0 background, 65535 table, i + 1 object i); intrinsics float64 (K, 3, 3);
///     extrinsics float64 (K, 4, 4), camera to world, OpenCV axes.
#[pyfunction]
pub fn load_observation<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let obs = run(py, move || Ok(Observation::read_npz(&path)?))?;
    let k = obs.views();
    let (w, h) = (obs.cameras[0].intrinsics.width, obs.cameras[0].intrinsics.height);
    let shape_err = |e: numpy::ndarray::ShapeError| Error::Argument(format!("observation arrays: {e}"));
    let depth = numpy::ndarray::Array3::from_shape_vec((k, h, w), obs.depth.concat()).map_err(shape_err)?;
    let masks = numpy::ndarray::Array3::from_shape_vec((k, h, w), obs.masks.concat()).map_err(shape_err)?;
    let intr: Vec<f64> = obs.cameras.iter().flat_map(|c| c.intrinsics.matrix().into_iter().flatten()).collect();
    let extr: Vec<f64> = obs.cameras.iter().flat_map(|c| c.extrinsic_matrix().into_iter().flatten()).collect();
    let d = PyDict::new(py);
    d.set_item("depth", depth.into_pyarray(py))?;
    d.set_item("masks", masks.into_pyarray(py))?;
    let intr: Bound<'py, PyArray3<f64>> =
        numpy::ndarray::Array3::from_shape_vec((k, 3, 3), intr).map_err(shape_err)?.into_pyarray(py);
    let extr: Bound<'py, PyArray3<f64>> =
        numpy::ndarray::Array3::from_shape_vec((k, 4, 4), extr).map_err(shape_err)?.into_pyarray(py);
    d.set_item("intrinsics", intr)?;
    d.set_item("extrinsics", extr)?;
    Ok(d)
}

/// Draws a scene from an oblique camera and from above, side by side, as a PNG (atomic).
///
/// Args:
///     scene: a scene `.json` file.
///     out: the `.png` to write.
///     width, height: size of each of the two views, pixels.
#[pyfunction]
pub fn show_scene(py: Python<'_>, scene: PathBuf, out: PathBuf, width: usize, height: usize) -> PyResult<()> {
    run(py, move || {
        let s = r2s2r_env::scene::load_scene(&scene)?;
        let img = scene_picture(&s, width, height)?;
        write_png(&out, &img)?;
        Ok(())
    })
}

/// Draws a scene (as `show_scene`) with grasps over it as gripper outlines, coloured from red
/// (score 0) to green (score 1), into a PNG, atomically.
///
/// Args:
///     scene: a scene `.json` file.
///     out: the `.png` to write.
///     poses: (G, 4, 4) grasp frames (origin at the TCP, z approach, x closing).
///     widths: (G,) openings, m.
///     scores: (G,) in 0-1.
///     finger_depth: the fingers' length along the approach, m.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn show_grasps(
    py: Python<'_>,
    scene: PathBuf,
    out: PathBuf,
    poses: PyReadonlyArray3<f64>,
    widths: Vec<f64>,
    scores: Vec<f64>,
    finger_depth: f64,
    width: usize,
    height: usize,
) -> PyResult<()> {
    let p = poses.as_array();
    let g = p.shape()[0];
    if p.shape()[1..] != [4, 4] || widths.len() != g || scores.len() != g {
        return Err(Error::Argument(format!(
            "poses, widths, scores: shapes {:?}, ({},), ({},) do not agree (expected (G, 4, 4), (G,), (G,))",
            p.shape(),
            widths.len(),
            scores.len()
        ))
        .into());
    }
    let mut marks = Vec::with_capacity(g);
    for i in 0..g {
        let m: Vec<f64> = p.slice(numpy::ndarray::s![i, .., ..]).iter().copied().collect();
        let grasp = r2s2r_env::sim::Grasp::from_row_major(&m, widths[i])
            .map_err(|e| Error::Argument(format!("poses[{i}]: {e}")))?;
        let t = scores[i].clamp(0.0, 1.0);
        let colour = [(255.0 * (1.0 - t)) as u8, (200.0 * t) as u8, 40];
        marks.push(GraspMark { pose: grasp.pose, width: widths[i], colour });
    }
    run(py, move || {
        let s = r2s2r_env::scene::load_scene(&scene)?;
        let img = grasp_picture(&s, &marks, finger_depth, width, height)?;
        write_png(&out, &img)?;
        Ok(())
    })
}

/// Points (N, 3) with their mask ids (N,).
type LabelledCloud<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<u16>>);

fn shape_err(e: numpy::ndarray::ShapeError) -> Error {
    Error::Argument(format!("array shape: {e}"))
}

/// Depth (K, H, W), optional masks (K, H, W), intrinsics (K, 3, 3) and extrinsics (K, 4, 4),
/// checked against each other, as an observation (the arrays are copied once).
fn observation_of(
    depth: &PyReadonlyArray3<f32>,
    masks: Option<&PyReadonlyArray3<u16>>,
    intrinsics: &PyReadonlyArray3<f64>,
    extrinsics: &PyReadonlyArray3<f64>,
) -> Result<Observation, Error> {
    let (d, i, e) = (depth.as_array(), intrinsics.as_array(), extrinsics.as_array());
    let &[k, h, w] = d.shape() else { unreachable!("a 3-d array") };
    if i.shape() != [k, 3, 3] {
        return Err(Error::Argument(format!("intrinsics: shape {:?}, expected ({k}, 3, 3)", i.shape())));
    }
    if e.shape() != [k, 4, 4] {
        return Err(Error::Argument(format!("extrinsics: shape {:?}, expected ({k}, 4, 4)", e.shape())));
    }
    let mut obs = Observation { cameras: Vec::new(), depth: Vec::new(), masks: Vec::new(), scene: None };
    for v in 0..k {
        let kk: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| i[[v, r, c]]));
        let t: [[f64; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| e[[v, r, c]]));
        obs.cameras.push(Camera::from_matrices(w, h, &kk, &t, v)?);
        obs.depth.push(d.index_axis(numpy::ndarray::Axis(0), v).iter().copied().collect());
    }
    match masks {
        Some(m) => {
            let m = m.as_array();
            if m.shape() != d.shape() {
                return Err(Error::Argument(format!("masks: shape {:?}, expected {:?}", m.shape(), d.shape())));
            }
            obs.masks = (0..k).map(|v| m.index_axis(numpy::ndarray::Axis(0), v).iter().copied().collect()).collect();
        }
        None => obs.masks = vec![Vec::new(); k],
    }
    Ok(obs)
}

fn points_of(points: &PyReadonlyArray2<f64>) -> Result<Vec<Point3>, Error> {
    let p = points.as_array();
    if p.ncols() != 3 {
        return Err(Error::Argument(format!("points: shape {:?}, expected (N, 3)", p.shape())));
    }
    Ok(p.rows().into_iter().map(|r| Point3::new(r[0], r[1], r[2])).collect())
}

fn xyz<'py>(py: Python<'py>, points: impl IntoIterator<Item = [f64; 3]>) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = points.into_iter().flatten().collect();
    let n = flat.len() / 3;
    Array2::from_shape_vec((n, 3), flat).expect("n × 3").into_pyarray(py)
}

fn cloud_dict<'py>(py: Python<'py>, cloud: PointCloud) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("points", xyz(py, cloud.points.iter().map(|p| [p.x, p.y, p.z])))?;
    d.set_item("normals", xyz(py, cloud.normals.iter().map(|n| [n.x, n.y, n.z])))?;
    Ok(d)
}

/// Fuses posed depth views into a TSDF (Open3D/VGN semantics) and extracts its surface.
///
/// Args:
///     depth: float32 (K, H, W) z-depth, m (0 or NaN = no measurement).
///     intrinsics: float64 (K, 3, 3); extrinsics: float64 (K, 4, 4) camera to world, OpenCV axes.
///     origin: minimum corner of the cube, m (3 floats).
///     size: edge of the cube, m; resolution: voxels per edge.
///     truncation_voxels: truncation distance in voxels; depth_trunc: ignore depth beyond, m.
///
/// Returns:
///     dict: tsdf, weight, vgn_grid float32 (R, R, R) in [x][y][z] order; origin float64 (3,);
///     voxel_size float; surface_points, surface_normals float64 (N, 3).
#[pyfunction]
#[pyo3(signature = (depth, intrinsics, extrinsics, origin, size, resolution, truncation_voxels, depth_trunc))]
#[allow(clippy::too_many_arguments)]
pub fn tsdf_fuse<'py>(
    py: Python<'py>,
    depth: PyReadonlyArray3<'py, f32>,
    intrinsics: PyReadonlyArray3<'py, f64>,
    extrinsics: PyReadonlyArray3<'py, f64>,
    origin: [f64; 3],
    size: f64,
    resolution: usize,
    truncation_voxels: f64,
    depth_trunc: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let obs = observation_of(&depth, None, &intrinsics, &extrinsics)?;
    let params = TsdfParams { origin, size, resolution, truncation_voxels, depth_trunc };
    let (tsdf, surface, grid) = run(py, move || {
        let t = obs.tsdf(&params)?;
        let surface = t.surface_points();
        let grid = t.vgn_grid();
        Ok((t, surface, grid))
    })?;
    let r = tsdf.params.resolution;
    let d = PyDict::new(py);
    let voxel = tsdf.voxel_size();
    d.set_item("tsdf", Array3::from_shape_vec((r, r, r), tsdf.tsdf).map_err(shape_err)?.into_pyarray(py))?;
    d.set_item("weight", Array3::from_shape_vec((r, r, r), tsdf.weight).map_err(shape_err)?.into_pyarray(py))?;
    d.set_item("vgn_grid", Array3::from_shape_vec((r, r, r), grid).map_err(shape_err)?.into_pyarray(py))?;
    d.set_item("origin", Array1::from_vec(tsdf.params.origin.to_vec()).into_pyarray(py))?;
    d.set_item("voxel_size", voxel)?;
    let surf = cloud_dict(py, surface)?;
    d.set_item("surface_points", surf.get_item("points")?)?;
    d.set_item("surface_normals", surf.get_item("normals")?)?;
    Ok(d)
}

/// All views back-projected into one world cloud, view by view, row-major.
///
/// Args:
///     depth, intrinsics, extrinsics: as `tsdf_fuse`; masks: uint16 (K, H, W) or None.
///
/// Returns:
///     tuple: points float64 (N, 3), ids uint16 (N,) (the mask id of each point, 0 without masks).
#[pyfunction]
#[pyo3(signature = (depth, intrinsics, extrinsics, masks=None))]
pub fn fused_cloud<'py>(
    py: Python<'py>,
    depth: PyReadonlyArray3<'py, f32>,
    intrinsics: PyReadonlyArray3<'py, f64>,
    extrinsics: PyReadonlyArray3<'py, f64>,
    masks: Option<PyReadonlyArray3<'py, u16>>,
) -> PyResult<LabelledCloud<'py>> {
    let obs = observation_of(&depth, masks.as_ref(), &intrinsics, &extrinsics)?;
    let (pts, ids) = run(py, move || Ok(obs.fused_cloud()?))?;
    Ok((xyz(py, pts.iter().map(|p| [p.x, p.y, p.z])), Array1::from_vec(ids).into_pyarray(py)))
}

/// One fused, filtered world cloud per object: entry i holds the points of mask id i + 1.
///
/// Args:
///     depth, masks, intrinsics, extrinsics: as `fused_cloud` (masks required).
///     objects: number of objects (ids 1..=objects).
///     voxel: down-sampling voxel before filtering, m (0 = none).
///     nb_neighbors, std_ratio: statistical outlier removal (nb_neighbors 0 = none).
///
/// Returns:
///     list[numpy.ndarray]: float64 (N_i, 3) per object; empty for objects no view saw.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn object_clouds<'py>(
    py: Python<'py>,
    depth: PyReadonlyArray3<'py, f32>,
    masks: PyReadonlyArray3<'py, u16>,
    intrinsics: PyReadonlyArray3<'py, f64>,
    extrinsics: PyReadonlyArray3<'py, f64>,
    objects: usize,
    voxel: f64,
    nb_neighbors: usize,
    std_ratio: f64,
) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
    let obs = observation_of(&depth, Some(&masks), &intrinsics, &extrinsics)?;
    let params = ObjectCloudParams { voxel, nb_neighbors, std_ratio };
    if !(voxel.is_finite() && voxel >= 0.0) {
        return Err(Error::Argument(format!("voxel: value {voxel} must be finite and >= 0")).into());
    }
    let clouds = run(py, move || Ok(obs.object_clouds(objects, &params)?))?;
    Ok(clouds.into_iter().map(|c| xyz(py, c.points.iter().map(|p| [p.x, p.y, p.z]))).collect())
}

/// Open3D's `voxel_down_sample`: the mean of the points (and normals) in each occupied voxel.
///
/// Args:
///     points: float64 (N, 3); voxel: edge, m (> 0); normals: float64 (N, 3) or None.
///
/// Returns:
///     dict: points (M, 3) and normals (M, 3) (empty (0, 3) without input normals).
#[pyfunction]
#[pyo3(signature = (points, voxel, normals=None))]
pub fn voxel_down_sample<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    voxel: f64,
    normals: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cloud = PointCloud::from_points(points_of(&points)?);
    if let Some(n) = normals {
        let n = points_of(&n)?;
        if n.len() != cloud.len() {
            return Err(Error::Argument(format!("normals: {} rows, expected {}", n.len(), cloud.len())).into());
        }
        cloud.normals = n.into_iter().map(|p| p.coords).collect();
    }
    let out = run(py, move || Ok(cloud.voxel_down_sample(voxel)?))?;
    cloud_dict(py, out)
}

/// Normals by PCA of each point's `k` nearest neighbours, optionally facing `viewpoint`.
///
/// Args:
///     points: float64 (N, 3); k: neighbours (self included, >= 3); viewpoint: 3 floats or None.
///
/// Returns:
///     numpy.ndarray: float64 (N, 3) unit normals.
#[pyfunction]
#[pyo3(signature = (points, k, viewpoint=None))]
pub fn estimate_normals<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    k: usize,
    viewpoint: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if k < 3 {
        return Err(Error::Argument(format!("k: value {k} must be >= 3")).into());
    }
    let pts = points_of(&points)?;
    let n = run(py, move || Ok(normals(&pts, k, viewpoint.map(Point3::from))))?;
    Ok(xyz(py, n.iter().map(|v| [v.x, v.y, v.z])))
}

/// Open3D's statistical outlier removal; returns the indices kept (int64, ascending).
#[pyfunction]
pub fn statistical_outliers<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    nb_neighbors: usize,
    std_ratio: f64,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let pts = points_of(&points)?;
    let kept = run(py, move || Ok(remove_statistical_outliers(&pts, nb_neighbors, std_ratio)?))?;
    Ok(Array1::from_iter(kept.into_iter().map(|i| i as i64)).into_pyarray(py))
}

/// Open3D's radius outlier removal (more than `nb_points` within `radius`, self included);
/// returns the indices kept (int64, ascending).
#[pyfunction]
#[pyo3(signature = (points, nb_points, radius))]
pub fn radius_outliers<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    nb_points: usize,
    radius: f64,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let pts = points_of(&points)?;
    let kept = run(py, move || Ok(remove_radius_outliers(&pts, nb_points, radius)?))?;
    Ok(Array1::from_iter(kept.into_iter().map(|i| i as i64)).into_pyarray(py))
}

/// The shared sensing peer harness's tasks on its input folder; one JSON line per task.
///
/// Args:
///     input: the folder (scene.json, cameras.json, PLY meshes, depth.npy, pointcloud.npy).
///     reps, warmup: timed and untimed repetitions; threads: rayon threads.
///     tasks: names to run (empty = all); save_depth, save_seg: `.npy` outputs of depth_seg.
#[pyfunction]
#[pyo3(signature = (input, reps=20, warmup=3, threads=1, tasks=Vec::new(), save_depth=None, save_seg=None))]
#[allow(clippy::too_many_arguments)]
pub fn bench_sensing(
    py: Python<'_>,
    input: PathBuf,
    reps: usize,
    warmup: usize,
    threads: usize,
    tasks: Vec<String>,
    save_depth: Option<PathBuf>,
    save_seg: Option<PathBuf>,
) -> PyResult<Vec<String>> {
    let params = SensingBenchParams { input, reps, warmup, threads, tasks, save_depth, save_seg };
    run(py, move || Ok(run_bench(&params)?))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(tsdf_fuse, m)?)?;
    m.add_function(wrap_pyfunction!(fused_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(object_clouds, m)?)?;
    m.add_function(wrap_pyfunction!(voxel_down_sample, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_normals, m)?)?;
    m.add_function(wrap_pyfunction!(statistical_outliers, m)?)?;
    m.add_function(wrap_pyfunction!(radius_outliers, m)?)?;
    m.add_function(wrap_pyfunction!(bench_sensing, m)?)?;
    m.add_function(wrap_pyfunction!(observe, m)?)?;
    m.add_class::<PyCameraRig>()?;
    m.add_class::<PyNoiseModel>()?;
    m.add_class::<PyObserveParams>()?;
    m.add_class::<PyObserveReport>()?;
    m.add_function(wrap_pyfunction!(load_observation, m)?)?;
    m.add_function(wrap_pyfunction!(show_scene, m)?)?;
    m.add_function(wrap_pyfunction!(show_grasps, m)?)?;
    Ok(())
}
