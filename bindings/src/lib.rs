//! Python bindings of r2s2r: a thin layer that converts arguments, releases the GIL, calls
//! `r2s2r-env`, and maps errors. All logic lives in the core crate.

use pyo3::prelude::*;

/// The extension's Rust allocations go through mimalloc, which keeps freed pages for reuse: with
/// the system allocator every image-sized buffer was a fresh mapping, and on virtual machines
/// its page faults took about a quarter of a depth render. Python's own memory is untouched.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod detach;
mod env;
mod error;
mod geometry;
mod gripper;
mod label;
mod objects;
mod reconstruct;
mod scenes;
mod sensing;
mod serve;
mod sim;
mod values;

/// The core's constants that Python needs, defined once there.
fn constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    use r2s2r_env::{grasp, sensing, stage};
    m.add("BACKGROUND_ID", sensing::BACKGROUND_ID)?;
    m.add("TABLE_ID", sensing::TABLE_ID)?;
    m.add("MAX_DEPTH", sensing::MAX_DEPTH)?;
    let labels = grasp::LabelParams::default();
    m.add("LABEL_THRESHOLD", labels.threshold)?;
    m.add("LABEL_TRIALS", labels.trials)?;
    m.add("REASON_NAMES", grasp::REASON_NAMES.to_vec())?;
    m.add("RECONSTRUCT_METHODS", stage::ReconstructMethod::NAMES.to_vec())?;
    m.add("NOISE_MODELS", sensing::NoiseModel::NAMES.to_vec())?;
    m.add("CAMERA_RIGS", sensing::CameraRig::NAMES.to_vec())?;
    let scenes = r2s2r_env::scene::SceneParams::default();
    m.add("MIN_OBJECTS", scenes.min_objects)?;
    let clouds = sensing::ObjectCloudParams::default();
    m.add("OUTLIER_NEIGHBORS", clouds.nb_neighbors)?;
    m.add("OUTLIER_STD_RATIO", clouds.std_ratio)?;
    m.add("NORMALS_K", sensing::NORMALS_K)?;
    m.add("PICTURE_SIZE", sensing::PICTURE_SIZE)?;
    m.add("REPLICA_PICTURE_SIZE", sensing::REPLICA_PICTURE_SIZE)?;
    m.add("PICTURE_FINGER_DEPTH", sensing::PICTURE_FINGER_DEPTH)?;
    m.add("CLOUD_COLLISION_POINTS", r2s2r_env::sim::CLOUD_COLLISION_POINTS)?;
    m.add("MAX_OBJECTS", scenes.max_objects)?;
    m.add("GRIPPER_PICTURE_SIZE", r2s2r_env::gripper::GRIPPER_PICTURE_SIZE)?;
    m.add("MAX_SCENE_COUNT", stage::MAX_SCENE_COUNT)?;
    m.add("MAX_CAMERAS", sensing::MAX_CAMERAS)?;
    m.add("MAX_NAME_LEN", r2s2r_env::io::MAX_NAME_LEN)?;
    m.add("ALLOW_PATHS_VAR", r2s2r_env::io::ALLOW_PATHS_VAR)?;
    Ok(())
}

/// The native module `r2s2r._r2s2r`; the `r2s2r` package re-exports it by stage.
#[pymodule]
fn _r2s2r(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    constants(m)?;
    geometry::register(m)?;
    gripper::register(m)?;
    error::register(m)?;
    label::register(m)?;
    env::register(m)?;
    objects::register(m)?;
    scenes::register(m)?;
    reconstruct::register(m)?;
    sensing::register(m)?;
    sim::register(m)?;
    serve::register(m)?;
    Ok(())
}
