//! The one place where core errors become Python exceptions.

use pyo3::exceptions::{PyException, PyFileExistsError, PyFileNotFoundError, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use r2s2r_env::env::EnvError;
use r2s2r_env::grasp::GraspError;
use r2s2r_env::gripper::GripperError;
use r2s2r_env::io::OutputError;
use r2s2r_env::mesh::MeshError;
use r2s2r_env::objects::ObjectError;
use r2s2r_env::reconstruct::ReconstructError;
use r2s2r_env::scene::SceneError;
use r2s2r_env::sensing::SensingError;
use r2s2r_env::serve::ServeError;
use r2s2r_env::sim::SimError;
use r2s2r_env::stage::StageError;

pyo3::create_exception!(
    r2s2r,
    R2S2RError,
    PyException,
    "An r2s2r operation failed; the message names the file, the field and the value."
);

/// Any core error, on its way to Python.
#[derive(Debug)]
pub enum Error {
    /// A scene could not be sampled, read or written.
    Scene(SceneError),
    /// An object could not be built or imported.
    Object(ObjectError),
    /// A mesh could not be read or written.
    Mesh(MeshError),
    /// A camera, render, noise or observation file problem.
    Sensing(SensingError),
    /// A grasp trial could not run (bad config or grasp, unusable scene).
    Sim(SimError),
    /// A gripper URDF or manifest could not be loaded.
    Gripper(GripperError),
    /// Grasp candidates or labels could not be made, read or written.
    Grasp(GraspError),
    /// The Gymnasium env refused a parameter, an action or a call order.
    Env(EnvError),
    /// An object or scene could not be reconstructed.
    Reconstruct(ReconstructError),
    /// The env server could not start, or refused a request.
    Serve(ServeError),
    /// An output would replace what r2s2r did not write, or an input.
    Output(OutputError),
    /// A bad argument from Python.
    Argument(String),
    /// Rust panicked: a bug, reported rather than crashing the interpreter.
    Panic(String),
}

impl From<SceneError> for Error {
    fn from(e: SceneError) -> Self {
        match e {
            SceneError::Output(x) => Error::Output(x),
            other => Error::Scene(other),
        }
    }
}
impl From<ObjectError> for Error {
    fn from(e: ObjectError) -> Self {
        Error::Object(e)
    }
}
impl From<SensingError> for Error {
    fn from(e: SensingError) -> Self {
        Error::Sensing(e)
    }
}
impl From<MeshError> for Error {
    fn from(e: MeshError) -> Self {
        Error::Mesh(e)
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        Error::Sim(e)
    }
}
impl From<GraspError> for Error {
    fn from(e: GraspError) -> Self {
        match e {
            GraspError::Sim(s) => Error::Sim(s),
            GraspError::Sensing(s) => Error::Sensing(s),
            other => Error::Grasp(other),
        }
    }
}
impl From<ReconstructError> for Error {
    fn from(e: ReconstructError) -> Self {
        match e {
            ReconstructError::Sensing(s) => Error::Sensing(s),
            ReconstructError::Mesh(m) => Error::Mesh(m),
            e => Error::Reconstruct(e),
        }
    }
}
impl From<GripperError> for Error {
    fn from(e: GripperError) -> Self {
        Error::Gripper(e)
    }
}

impl From<EnvError> for Error {
    fn from(e: EnvError) -> Self {
        // Errors of the stages below keep their own mapping (FileNotFoundError and so on).
        match e {
            EnvError::Scene(x) => Error::Scene(x),
            EnvError::Sensing(x) => Error::Sensing(x),
            EnvError::Sim(x) => Error::Sim(x),
            EnvError::Gripper(x) => Error::Gripper(x),
            other => Error::Env(other),
        }
    }
}

impl From<StageError> for Error {
    fn from(e: StageError) -> Self {
        match e {
            StageError::Scene(x) => Error::Scene(x),
            StageError::Object(x) => Error::Object(x),
            StageError::Sensing(x) => Error::Sensing(x),
            StageError::Reconstruct(x) => x.into(),
            StageError::Grasp(x) => x.into(),
            StageError::Sim(x) => Error::Sim(x),
            StageError::Gripper(x) => Error::Gripper(x),
            StageError::Output(x) => Error::Output(x),
            e @ StageError::Argument { .. } => Error::Argument(e.to_string()),
        }
    }
}

fn is_not_found(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::NotFound
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Argument(m) => PyValueError::new_err(m),
            Error::Output(ref o @ OutputError::IsInput { .. }) => PyValueError::new_err(o.to_string()),
            Error::Output(OutputError::Io { ref source, .. }) if is_not_found(source) => {
                PyFileNotFoundError::new_err(e_to_string(&e))
            }
            Error::Output(OutputError::Io { .. }) => R2S2RError::new_err(e_to_string(&e)),
            Error::Output(ref o) => PyFileExistsError::new_err(o.to_string()),
            Error::Serve(e) => PyValueError::new_err(e.to_string()),
            Error::Panic(m) => R2S2RError::new_err(format!(
                "internal error: r2s2r panicked, which is a bug; please report it with the call and the input files that caused it: {m}"
            )),
            Error::Scene(SceneError::BadParameter { .. })
            | Error::Object(ObjectError::UnknownCategory(_) | ObjectError::UnknownUpAxis(_))
            | Error::Reconstruct(ReconstructError::BadParameter { .. })
            | Error::Sensing(SensingError::Parameter { .. } | SensingError::Intrinsics { .. }) => {
                PyValueError::new_err(e_to_string(&e))
            }
            Error::Scene(SceneError::Io { ref source, .. })
            | Error::Mesh(MeshError::Io { ref source, .. })
            | Error::Object(ObjectError::Mesh(MeshError::Io { ref source, .. }))
            | Error::Sensing(SensingError::Io { ref source, .. })
            | Error::Gripper(GripperError::Io { ref source, .. })
                if is_not_found(source) =>
            {
                PyFileNotFoundError::new_err(e_to_string(&e))
            }
            Error::Env(EnvError::BadParameter { .. } | EnvError::BadAction { .. }) => {
                PyValueError::new_err(e_to_string(&e))
            }
            Error::Sim(SimError::BadConfig { .. } | SimError::BadGrasp { .. })
            | Error::Grasp(GraspError::BadParameter { .. }) => PyValueError::new_err(e_to_string(&e)),
            Error::Grasp(GraspError::Interrupted { .. }) => PyKeyboardInterrupt::new_err(e_to_string(&e)),
            Error::Grasp(GraspError::Io { ref source, .. }) if is_not_found(source) => {
                PyFileNotFoundError::new_err(e_to_string(&e))
            }
            other => R2S2RError::new_err(e_to_string(&other)),
        }
    }
}

fn e_to_string(e: &Error) -> String {
    match e {
        Error::Scene(x) => x.to_string(),
        Error::Object(x) => x.to_string(),
        Error::Mesh(x) => x.to_string(),
        Error::Sensing(x) => x.to_string(),
        Error::Sim(x) => x.to_string(),
        Error::Gripper(x) => x.to_string(),
        Error::Grasp(x) => x.to_string(),
        Error::Env(x) => x.to_string(),
        Error::Reconstruct(x) => x.to_string(),
        Error::Serve(x) => x.to_string(),
        Error::Output(x) => x.to_string(),
        Error::Argument(x) | Error::Panic(x) => x.clone(),
    }
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("R2S2RError", m.py().get_type::<R2S2RError>())
}
