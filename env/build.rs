//! With the `serve` feature: the dm_env_rpc protocol's messages and service, generated from the
//! definitions that the `dm-env-rpc` Python package ships (its compiled descriptors; the
//! package carries no `.proto` files), with `google.rpc.Status` from googleapis-common-protos.
//! Nothing of the protocol is vendored here.

use std::path::PathBuf;
use std::process::Command;

/// Prints the serialized FileDescriptorSet of dm_env_rpc.proto and everything it imports.
const DUMP: &str = r#"
import sys
from google.protobuf import descriptor_pb2
from dm_env_rpc.v1 import dm_env_rpc_pb2
fds = descriptor_pb2.FileDescriptorSet()
def add(fd):
    for dep in fd.dependencies:
        add(dep)
    if all(f.name != fd.name for f in fds.file):
        fd.CopyToProto(fds.file.add())
add(dm_env_rpc_pb2.DESCRIPTOR)
sys.stdout.buffer.write(fds.SerializeToString())
"#;

/// The interpreters to ask, in order: the ones the build names, the project's venv, python3.
fn interpreters() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> =
        ["R2S2R_PROTO_PYTHON", "PYO3_PYTHON"].iter().filter_map(|v| std::env::var_os(v).map(PathBuf::from)).collect();
    if let Some(venv) = std::env::var_os("VIRTUAL_ENV") {
        out.push(PathBuf::from(venv).join("bin/python"));
    }
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    out.push(manifest.join("../.venv/bin/python"));
    out.push("python3".into());
    out
}

fn main() {
    for v in ["R2S2R_PROTO_PYTHON", "PYO3_PYTHON", "VIRTUAL_ENV"] {
        println!("cargo:rerun-if-env-changed={v}");
    }
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_SERVE").is_none() {
        return;
    }
    let mut tried = Vec::new();
    let bytes = interpreters().into_iter().find_map(|py| {
        let out = Command::new(&py).arg("-c").arg(DUMP).output();
        match out {
            Ok(o) if o.status.success() && !o.stdout.is_empty() => Some(o.stdout),
            Ok(o) => {
                let err = String::from_utf8_lossy(&o.stderr);
                tried.push(format!("{}: {}", py.display(), err.lines().last().unwrap_or("failed")));
                None
            }
            Err(e) => {
                tried.push(format!("{}: {e}", py.display()));
                None
            }
        }
    });
    let Some(bytes) = bytes else {
        panic!(
            "the `serve` feature generates the dm_env_rpc protocol from the Python package dm-env-rpc, \
             which no interpreter here has (`pip install dm-env-rpc`, or `make setup`; set R2S2R_PROTO_PYTHON \
             to choose the interpreter). Tried:\n  {}",
            tried.join("\n  ")
        );
    };
    let fds = <prost_types::FileDescriptorSet as prost::Message>::decode(bytes.as_slice())
        .expect("dm_env_rpc's descriptors decode as a FileDescriptorSet");
    tonic_prost_build::configure()
        .build_client(true)
        .build_server(true)
        .compile_fds(fds)
        .expect("the dm_env_rpc protocol compiles to Rust");
}
