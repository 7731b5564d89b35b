//! `r2s2r.grippers`: import a manufacturer's URDF, draw a gripper, check it against the shipped ones.

use std::path::PathBuf;

use pyo3::prelude::*;
use r2s2r_env::gripper::{ManifestOverrides, Packages, gripper_files as find_files, gripper_picture as draw};
use r2s2r_env::sensing::write_png;
use r2s2r_env::stage::{GripperCheck, GripperImport, check_gripper as run_check, import_gripper as run_import};

use crate::detach::run;
use crate::sim::PyGripper;
use crate::values::value_class;

value_class!(
    /// What `import_gripper` wrote: the folder, its URDF and manifest, the derived values and how
    /// each was found, and the notes on what was skipped or chosen.
    PyGripperImport(GripperImport) as "GripperImport", new: none
);

value_class!(
    /// A gripper's can-grasp success, force, opening and label positives beside the shipped
    /// gripper of the nearest size.
    PyGripperCheck(GripperCheck) as "GripperCheck", new: none
);

/// Imports the URDF `urdf` into the gripper folder `out`: finds the hand (at or below `root`),
/// resolves mesh URIs (`packages`: package name → folder), copies the collision meshes and
/// writes the hand's URDF and a manifest derived by forward kinematics. Every other argument
/// overrides one derived manifest field.
#[pyfunction]
#[pyo3(signature = (urdf, out, root=None, packages=None, overwrite=false, name=None, tcp_xyz=None, approach_axis=None,
    closing_axis=None, open_value=None, closed_value=None, max_width=None, force=None, finger_links=None))]
#[allow(clippy::too_many_arguments)]
fn import_gripper(
    py: Python<'_>,
    urdf: PathBuf,
    out: PathBuf,
    root: Option<String>,
    packages: Option<std::collections::BTreeMap<String, PathBuf>>,
    overwrite: bool,
    name: Option<String>,
    tcp_xyz: Option<[f64; 3]>,
    approach_axis: Option<[f64; 3]>,
    closing_axis: Option<[f64; 3]>,
    open_value: Option<f64>,
    closed_value: Option<f64>,
    max_width: Option<f64>,
    force: Option<f64>,
    finger_links: Option<[String; 2]>,
) -> PyResult<PyGripperImport> {
    let packages = Packages { named: packages.unwrap_or_default().into_iter().collect(), root: None };
    let overrides = ManifestOverrides {
        name,
        tcp_xyz,
        approach_axis,
        closing_axis,
        open_value,
        closed_value,
        max_width,
        force_limit: force,
        finger_links,
    };
    run(py, move || Ok(run_import(&urdf, &out, overwrite, root.as_deref(), &packages, &overrides)?))
        .map(PyGripperImport)
}

/// Draws `gripper` open and closed (front and side, TCP and axes) and writes the PNG `out`.
#[pyfunction]
#[pyo3(signature = (gripper, out, size=r2s2r_env::gripper::GRIPPER_PICTURE_SIZE))]
fn gripper_picture(py: Python<'_>, gripper: PyRef<'_, PyGripper>, out: PathBuf, size: usize) -> PyResult<()> {
    let model = gripper.model.clone();
    run(py, move || Ok(write_png(&out, &draw(&model, size, size))?))
}

/// Runs the standard can grasps and a labelling run on `scene` for `gripper` and for the one of
/// `references` nearest to it in opening; `seed` fixes both.
#[pyfunction]
#[pyo3(signature = (gripper, references, scene, seed=0))]
fn check_gripper(
    py: Python<'_>,
    gripper: PyRef<'_, PyGripper>,
    references: Vec<PyRef<'_, PyGripper>>,
    scene: PathBuf,
    seed: u64,
) -> PyResult<PyGripperCheck> {
    let model = gripper.model.clone();
    let refs: Vec<_> = references.iter().map(|r| (*r.model).clone()).collect();
    run(py, move || Ok(run_check(&model, &refs, &scene, seed)?)).map(PyGripperCheck)
}

/// The URDF and manifest of a gripper folder (exactly one `*.urdf`) or of a URDF file (with
/// `manifest.json` beside it).
#[pyfunction]
fn gripper_files(py: Python<'_>, path: PathBuf) -> PyResult<(PathBuf, PathBuf)> {
    run(py, move || Ok(find_files(&path)?))
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(import_gripper, m)?)?;
    m.add_function(wrap_pyfunction!(gripper_picture, m)?)?;
    m.add_function(wrap_pyfunction!(check_gripper, m)?)?;
    m.add_function(wrap_pyfunction!(gripper_files, m)?)?;
    m.add_class::<PyGripperImport>()?;
    m.add_class::<PyGripperCheck>()?;
    Ok(())
}
