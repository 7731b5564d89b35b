//! `r2s2r.sensing`: posed depth cameras with noise, instance masks, and scene pictures.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use r2s2r_env::sensing::{
    CameraRig, GammaParams, KinectParams, NoiseModel, Observation, ObserveParams, observe_scene, scene_picture,
    write_png,
};

use crate::detach::run;
use crate::error::Error;

pub(crate) fn noise_model(noise: &str) -> Result<NoiseModel, Error> {
    match noise {
        "none" => Ok(NoiseModel::None),
        "kinect" => Ok(NoiseModel::Kinect(KinectParams::default())),
        "gamma" => Ok(NoiseModel::Gamma(GammaParams::default())),
        other => Err(Error::Argument(format!("noise: unknown value {other:?} (expected none, kinect or gamma)"))),
    }
}

fn rig(rig: &str, cameras: usize, radius: f64, height: f64) -> Result<CameraRig, Error> {
    match rig {
        "ring" => Ok(CameraRig::Ring { count: cameras, radius, height }),
        "hemisphere" => Ok(CameraRig::Hemisphere {
            count: cameras,
            radius: radius.hypot(height),
            min_elevation: 30f64.to_radians(),
            max_elevation: 75f64.to_radians(),
        }),
        "side" => Ok(CameraRig::SideView),
        other => Err(Error::Argument(format!("rig: unknown value {other:?} (expected ring, hemisphere or side)"))),
    }
}

/// Observes a scene with posed depth cameras and writes depth, masks, intrinsics and
/// extrinsics to an `.npz`, atomically. The same seed gives the same bytes.
///
/// Args:
///     scene: a scene `.json` file.
///     out: the `.npz` to write.
///     cameras: number of cameras on the rig (ignored by the side view).
///     noise: "none", "kinect" (SimKinect) or "gamma" (GIGA).
///     level: noise strength, 0 = none, 1 = the reference model.
///     seed: noise seed.
///     rig: "ring", "hemisphere" or "side".
///     radius, height: rig radius and camera height, m.
///
/// Returns:
///     str: JSON with the views, image size and per-view valid pixel counts.
#[pyfunction]
#[pyo3(signature = (scene, out, cameras=6, noise="none", level=1.0, seed=0, rig="ring", radius=0.6, height=0.5))]
#[allow(clippy::too_many_arguments)]
pub fn observe(
    py: Python<'_>,
    scene: PathBuf,
    out: PathBuf,
    cameras: usize,
    noise: &str,
    level: f64,
    seed: u64,
    rig: &str,
    radius: f64,
    height: f64,
) -> PyResult<String> {
    let params = ObserveParams {
        rig: self::rig(rig, cameras, radius, height)?,
        noise: noise_model(noise)?,
        level,
        seed,
        ..ObserveParams::default()
    };
    run(py, move || {
        let s = r2s2r_env::scene::load_scene(&scene)?;
        let obs = observe_scene(&s, &params)?;
        obs.write_npz(&out)?;
        let valid: Vec<usize> = obs.depth.iter().map(|d| d.iter().filter(|z| **z > 0.0).count()).collect();
        let c = &obs.cameras[0].intrinsics;
        Ok(serde_json::json!({
            "out": out.display().to_string(),
            "scene": s.id,
            "views": obs.views(),
            "width": c.width,
            "height": c.height,
            "valid_pixels": valid,
        })
        .to_string())
    })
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
#[pyo3(signature = (scene, out, width=480, height=360))]
pub fn show_scene(py: Python<'_>, scene: PathBuf, out: PathBuf, width: usize, height: usize) -> PyResult<()> {
    if width < 16 || height < 16 || width > 4096 || height > 4096 {
        return Err(Error::Argument(format!("width, height: values {width}, {height} must be within 16-4096")).into());
    }
    run(py, move || {
        let s = r2s2r_env::scene::load_scene(&scene)?;
        let img = scene_picture(&s, width, height)?;
        write_png(&out, &img)?;
        Ok(())
    })
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(observe, m)?)?;
    m.add_function(wrap_pyfunction!(load_observation, m)?)?;
    m.add_function(wrap_pyfunction!(show_scene, m)?)?;
    Ok(())
}
