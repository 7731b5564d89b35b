use super::proto::google::rpc::Status;
use crate::env::EnvError;

/// Why a request was refused or the server could not start; each maps onto a gRPC status code
/// ([`ServeError::code`]) and is sent as the request's error response.
#[derive(thiserror::Error, Debug)]
pub enum ServeError {
    /// A setting, an action or a request field is malformed or out of range.
    #[error("{field}: value {value}: {reason}")]
    Argument {
        /// The setting, action or field.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// A world name that this connection did not create.
    #[error("world {0:?}: no such world on this connection")]
    NoWorld(String),
    /// The request does not fit the connection's state (step before join, join twice, ...).
    #[error("{0}")]
    Order(String),
    /// A limit of the server was reached.
    #[error("{what}: limit {limit} reached ({flag})")]
    Limit {
        /// What is counted.
        what: &'static str,
        /// The limit.
        limit: usize,
        /// The flag that sets it.
        flag: &'static str,
    },
    /// A path outside the folders the server serves.
    #[error("{field}: value {value:?}: outside the folders this server serves (start it with --allow-path)")]
    Denied {
        /// The setting.
        field: &'static str,
        /// The path given.
        value: String,
    },
    /// The request's kind is not served (extensions).
    #[error("{0}: not supported by this server")]
    Unsupported(&'static str),
    /// The env refused the settings, the reset or the step.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The server could not start (address, TLS files, token file).
    #[error("{0}")]
    Start(String),
    /// A bug: a panic while serving a request, reported with the request's kind.
    #[error("internal error while serving {request}: {message}")]
    Internal {
        /// The request's kind.
        request: &'static str,
        /// The panic's message.
        message: String,
    },
}

impl ServeError {
    /// An [`ServeError::Argument`].
    pub fn argument(field: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        ServeError::Argument { field: field.into(), value: value.to_string(), reason: reason.into() }
    }

    /// The gRPC status code (google.rpc.Code) of the error.
    pub fn code(&self) -> tonic::Code {
        use tonic::Code;
        match self {
            ServeError::Argument { .. } => Code::InvalidArgument,
            ServeError::NoWorld(_) => Code::NotFound,
            ServeError::Order(_) => Code::FailedPrecondition,
            ServeError::Limit { .. } => Code::ResourceExhausted,
            ServeError::Denied { .. } => Code::PermissionDenied,
            ServeError::Unsupported(_) => Code::Unimplemented,
            ServeError::Env(EnvError::BadParameter { .. } | EnvError::BadAction { .. }) => Code::InvalidArgument,
            ServeError::Env(EnvError::Order(_)) => Code::FailedPrecondition,
            ServeError::Env(_) => Code::InvalidArgument,
            ServeError::Start(_) => Code::Unavailable,
            ServeError::Internal { .. } => Code::Internal,
        }
    }

    /// The error as the payload of an error response.
    pub fn status(&self) -> Status {
        Status { code: self.code() as i32, message: self.to_string(), details: Vec::new() }
    }
}
