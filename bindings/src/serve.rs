//! `r2s2r serve`: the env server's handle in Python.

use std::path::PathBuf;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use r2s2r_env::serve::{
    DEFAULT_ADDRESS, DataAccess, ServeConfig, ServeLimits, ServerHandle, TlsIdentity, read_token, start,
};

use crate::error::Error;

/// A running env server (dm_env_rpc over gRPC) on a thread of its own.
#[pyclass(module = "r2s2r._r2s2r", name = "Server")]
pub struct PyServer {
    handle: Option<ServerHandle>,
    address: String,
}

/// The core's defaults of the server's limits, under the CLI's names.
///
/// Returns:
///     dict: address, max_worlds_per_connection, max_worlds, max_message_bytes, idle_timeout (s).
#[pyfunction]
pub fn serve_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let l = ServeLimits::default();
    let d = PyDict::new(py);
    d.set_item("address", DEFAULT_ADDRESS)?;
    d.set_item("max_worlds_per_connection", l.worlds_per_connection)?;
    d.set_item("max_worlds", l.total_worlds)?;
    d.set_item("max_message_bytes", l.max_message_bytes)?;
    d.set_item("idle_timeout", l.idle_timeout.as_secs_f64())?;
    Ok(d)
}

#[pymethods]
impl PyServer {
    /// Binds `address` (HOST:PORT; port 0 picks a free one) and starts serving.
    ///
    /// Args:
    ///     default_scenes: the folder clients name as scenes="default"; grippers: the folder of
    ///         shipped gripper folders; allow_paths: folders whose files clients may name.
    ///     token_file: a file whose first line is the bearer token every call must carry.
    ///     tls_cert, tls_key: PEM files for TLS.
    ///     insecure: allow binding beyond loopback without a token.
    ///     max_worlds_per_connection, max_worlds, max_message_bytes, idle_timeout (s): limits.
    #[new]
    #[pyo3(signature = (address, *, default_scenes, grippers, allow_paths, token_file, tls_cert, tls_key,
        insecure, max_worlds_per_connection, max_worlds, max_message_bytes, idle_timeout))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        address: String,
        default_scenes: PathBuf,
        grippers: PathBuf,
        allow_paths: Vec<PathBuf>,
        token_file: Option<PathBuf>,
        tls_cert: Option<PathBuf>,
        tls_key: Option<PathBuf>,
        insecure: bool,
        max_worlds_per_connection: usize,
        max_worlds: usize,
        max_message_bytes: usize,
        idle_timeout: f64,
    ) -> PyResult<Self> {
        let serve = |e| Error::Serve(e);
        let tls = match (tls_cert, tls_key) {
            (Some(c), Some(k)) => Some(TlsIdentity::read(&c, &k).map_err(serve)?),
            (None, None) => None,
            _ => return Err(Error::Argument("--tls-cert and --tls-key: give both or neither".into()).into()),
        };
        // The core checks the limits' ranges; this only refuses what is no duration at all.
        let idle_timeout = Duration::try_from_secs_f64(idle_timeout)
            .map_err(|e| Error::Argument(format!("--idle-timeout: value {idle_timeout}: {e}")))?;
        let config = ServeConfig {
            address,
            token: token_file.as_deref().map(read_token).transpose().map_err(serve)?,
            tls,
            insecure,
            limits: ServeLimits {
                worlds_per_connection: max_worlds_per_connection,
                total_worlds: max_worlds,
                max_message_bytes,
                idle_timeout,
            },
            access: DataAccess::new(default_scenes, grippers, &allow_paths).map_err(serve)?,
        };
        let handle = start(config).map_err(serve)?;
        let address = handle.local_addr().to_string();
        Ok(PyServer { handle: Some(handle), address })
    }

    /// The address served, HOST:PORT.
    #[getter]
    fn address(&self) -> &str {
        &self.address
    }

    /// Worlds held now, over all connections.
    #[getter]
    fn worlds(&self) -> usize {
        self.handle.as_ref().map_or(0, ServerHandle::worlds)
    }

    /// Serves until Ctrl-C (KeyboardInterrupt is raised after the server stopped) or until the
    /// server fails (its error is raised).
    fn wait(&mut self, py: Python<'_>) -> PyResult<()> {
        loop {
            py.detach(|| std::thread::sleep(Duration::from_millis(100)));
            if let Err(e) = py.check_signals() {
                self.stop()?;
                return Err(e);
            }
            if self.handle.as_ref().is_none_or(ServerHandle::is_finished) {
                return self.stop();
            }
        }
    }

    /// Stops serving and closes every connection (their worlds are freed).
    fn stop(&mut self) -> PyResult<()> {
        match self.handle.take() {
            Some(h) => h.stop().map_err(|e| Error::Serve(e).into()),
            None => Ok(()),
        }
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __exit__(&mut self, _a: Py<PyAny>, _b: Py<PyAny>, _c: Py<PyAny>) -> PyResult<()> {
        self.stop()
    }
}

/// Adds the class and `serve_defaults` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyServer>()?;
    m.add_function(wrap_pyfunction!(serve_defaults, m)?)
}
