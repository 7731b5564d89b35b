//! Regression: parry 0.31's VHACD panics inside its quickhull ("exiting an unfinished work")
//! on the voxels of this reconstructed bowl (ConvONet, simplified to 10 000 faces) at
//! resolution 64. `convex_decompose` retries nearby resolutions instead of panicking across
//! the FFI boundary, and still returns the bowl's pieces, not one hull that fills it.

use r2s2r_env::mesh::{DecompositionParams, convex_decompose, read_mesh};

#[test]
fn a_vhacd_panic_falls_back_to_a_nearby_resolution() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bowl_vhacd_panic.ply");
    let bowl = read_mesh(&path).unwrap();
    let params = DecompositionParams { max_faces: 0, ..Default::default() };
    assert_eq!(params.resolution, 64);
    let hulls = convex_decompose(&bowl, &params);
    assert!(hulls.len() > 4, "{} pieces", hulls.len());
    let volume: f64 = hulls.iter().map(|h| h.volume()).sum();
    // The bowl's single hull would hold several times its material.
    assert!(volume < 3.0 * bowl.volume(), "{volume} vs {}", bowl.volume());
}
