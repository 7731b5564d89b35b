//! Fuzzes the STL reader: any bytes give a mesh or an error, never a panic, a hang or a huge allocation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = r2s2r_env::mesh::parse_stl(std::path::Path::new("fuzz.stl"), data);
});
