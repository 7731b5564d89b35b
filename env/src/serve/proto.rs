//! The dm_env_rpc v1 messages and the `Environment` service, generated at build time from the
//! dm-env-rpc package's definitions (see `build.rs`), in modules that follow their packages.
#![allow(missing_docs, clippy::all, clippy::pedantic)]

/// `google.rpc`: the `Status` of an error response.
pub mod google {
    /// `google.rpc`.
    pub mod rpc {
        include!(concat!(env!("OUT_DIR"), "/google.rpc.rs"));
    }
}

/// `dm_env_rpc`.
pub mod dm_env_rpc {
    /// `dm_env_rpc.v1`: the protocol.
    pub mod v1 {
        include!(concat!(env!("OUT_DIR"), "/dm_env_rpc.v1.rs"));
    }
}

pub use self::dm_env_rpc::v1::*;
