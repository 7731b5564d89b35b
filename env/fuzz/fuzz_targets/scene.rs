//! Fuzzes the scene loader: JSON bytes read as a scene beside the shipped meshes
//! (`scenes/default/meshes`), through validation and mesh loading.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/default/fuzz.json");
    let _ = r2s2r_env::scene::parse_scene(std::path::Path::new(path), data);
});
