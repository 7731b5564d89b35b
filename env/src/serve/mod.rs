//! The env server: dm_env_rpc over gRPC (`r2s2r serve`). Clients create worlds with the env's
//! settings, join one, reset it with a seed and step it with the grasp action; observations,
//! reward and info travel as named tensors.

pub use self::access::DataAccess;
pub use self::error::ServeError;
pub use self::server::{DEFAULT_ADDRESS, ServeConfig, ServeLimits, ServerHandle, TlsIdentity, read_token, start};
pub use self::world::{ACTION_NAME, ENV_IDS, EnvCache, World};

mod access;
mod error;
pub mod proto;
mod server;
mod tensor;
mod world;
