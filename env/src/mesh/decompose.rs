//! Approximate convex decomposition (parry's VHACD) of arbitrary closed meshes, with a disk cache.

use std::path::{Path, PathBuf};

use rapier3d::parry::transformation::vhacd::{VHACD, VHACDParameters};
use sha2::{Digest, Sha256};

use super::{MeshError, TriMesh, read_parts_ply, simplify, write_parts_ply};
use crate::math::{Point3, Real, to_glam_point};

/// The knobs of [`convex_decompose`]; `Display` prints all of them, for logs and cache keys.
#[derive(Clone, Debug, PartialEq)]
pub struct DecompositionParams {
    /// Voxels along the longest side of the bounding box (default 64, range 16-256; cost grows
    /// ~ cubically). 48 (about V-HACD's own 100 000 voxels) ran twice as fast on reconstructed
    /// bowls and mugs, but cut a plain box into pieces that left 4 % of it uncovered.
    pub resolution: u32,
    /// Upper bound on the number of convex pieces (default 32, range 1-1024).
    pub max_hulls: u32,
    /// Largest accepted concavity: hull volume minus solid volume over the mesh's volume
    /// (dimensionless; default 0.01, range 0.001-0.1; lower gives more, tighter pieces).
    pub concavity: Real,
    /// Triangles the mesh is simplified to before voxelization (default 10 000; 0 keeps every
    /// triangle). Voxelization tests each triangle against its voxels, so a 10⁵-10⁶ triangle
    /// isosurface or scan costs seconds; at a few triangles per surface voxel the pieces change
    /// by less than a voxel.
    pub max_faces: usize,
}

impl Default for DecompositionParams {
    fn default() -> Self {
        DecompositionParams { resolution: 64, max_hulls: 32, concavity: 0.01, max_faces: 10_000 }
    }
}

impl std::fmt::Display for DecompositionParams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "vhacd resolution {} max_hulls {} concavity {} max_faces {}",
            self.resolution, self.max_hulls, self.concavity, self.max_faces
        )
    }
}

/// Splits the solid bounded by `mesh` into convex pieces, each a closed outward mesh.
///
/// A mesh above `max_faces` triangles is first [`simplify`]-ed to that many.
/// Hulls are built from the mesh's own vertices that fall in each voxel cluster (VHACD's exact
/// hulls), so they do not grow by a voxel. Flat pieces are dropped; if nothing is left, or
/// VHACD fails at the resolution and the three next to it, the one convex hull of the whole
/// mesh is returned. Output is deterministic for a given input.
pub fn convex_decompose(mesh: &TriMesh, params: &DecompositionParams) -> Vec<TriMesh> {
    let simplified;
    let mesh = if params.max_faces > 0 && mesh.triangles.len() > params.max_faces {
        simplified = simplify(mesh, params.max_faces);
        &simplified
    } else {
        mesh
    };
    let points: Vec<_> = mesh.vertices.iter().map(to_glam_point).collect();
    // parry's VHACD panics on some voxel sets (its quickhull's "unfinished work" error); a grid
    // one voxel finer or coarser gives other sets, so nearby resolutions are tried in turn.
    let r = params.resolution;
    let hulls = [r, r + 1, r.saturating_sub(1).max(2), r + 2]
        .into_iter()
        .find_map(|resolution| quietly(|| vhacd_hulls(mesh, &points, params, resolution)))
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| {
            rapier3d::parry::transformation::try_convex_hull(&points)
                .ok()
                .and_then(|(v, t)| outward_hull(v, t).filter(is_convex))
                .into_iter()
                .collect()
        });
    // Re-index each hull in order of first use, exactly as reading the cache file back does.
    let mut all = TriMesh::default();
    for h in &hulls {
        all.append(h);
    }
    all.components()
}

/// VHACD's pieces of `mesh` at `resolution`, as closed convex meshes; flat ones dropped.
fn vhacd_hulls(
    mesh: &TriMesh,
    points: &[rapier3d::math::Vector],
    params: &DecompositionParams,
    resolution: u32,
) -> Vec<TriMesh> {
    let vhacd_params = VHACDParameters {
        resolution,
        max_convex_hulls: params.max_hulls,
        concavity: params.concavity as f32,
        ..VHACDParameters::default()
    };
    let vhacd = VHACD::decompose(&vhacd_params, points, &mesh.triangles, true);
    // parry's f32 quickhull sometimes folds a face inward on the nearly coplanar points of an
    // exact hull; the voxel hull of the same piece (one voxel looser) is the fallback.
    let exact: Vec<Option<TriMesh>> = vhacd
        .compute_exact_convex_hulls(points, &mesh.triangles)
        .into_iter()
        .map(|(v, t)| outward_hull(v, t).filter(is_convex))
        .collect();
    // The voxel hulls are only a fallback: build them just when some exact hull failed.
    let mut voxel =
        exact.iter().any(Option::is_none).then(|| vhacd.compute_convex_hulls(vhacd_params.convex_hull_downsampling));
    exact
        .into_iter()
        .enumerate()
        .filter_map(|(i, h)| {
            h.or_else(|| {
                let (v, t) = std::mem::take(voxel.as_mut()?.get_mut(i)?);
                outward_hull(v, t).filter(is_convex)
            })
        })
        .collect()
}

thread_local! {
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f`, turning a panic into `None` without printing it: the caller has a fallback, so
/// the message would read as a crash. Other threads' panics print as before.
fn quietly<R>(f: impl FnOnce() -> R) -> Option<R> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(|q| q.get()) {
                previous(info)
            }
        }))
    });
    let was = QUIET.with(|q| q.replace(true));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).ok();
    QUIET.with(|q| q.set(was));
    out
}

fn outward_hull(vertices: Vec<rapier3d::math::Vector>, triangles: Vec<[u32; 3]>) -> Option<TriMesh> {
    let vertices = vertices.iter().map(|p| Point3::new(p.x as Real, p.y as Real, p.z as Real)).collect();
    let mut hull = TriMesh::new(vertices, triangles).ok()?;
    let volume = hull.volume();
    if volume < 0.0 {
        hull.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    (volume.abs() > 0.0 && hull.triangles.len() >= 4).then_some(hull)
}

/// Whether every vertex lies behind every face plane, within 1e-6 of the hull's size.
fn is_convex(hull: &TriMesh) -> bool {
    let (lo, hi) = hull.aabb();
    let tol = 1e-6 * (hi - lo).norm();
    hull.topology().is_watertight()
        && (0..hull.triangles.len()).all(|i| {
            let [a, b, c] = hull.triangle(i);
            let n = (b - a).cross(&(c - a));
            let len = n.norm();
            len == 0.0 || hull.vertices.iter().all(|p| n.dot(&(p - a)) <= tol * len)
        })
}

/// The cache file for `mesh` decomposed with `params` in `cache_dir`.
fn cache_path(mesh: &TriMesh, params: &DecompositionParams, cache_dir: &Path) -> PathBuf {
    let key = Sha256::digest(format!("r2s2r convex decomposition v1\n{}\n{params}", mesh.content_hash()));
    let hex: String = key.iter().take(16).map(|b| format!("{b:02x}")).collect();
    cache_dir.join(format!("hulls-{hex}.ply"))
}

/// [`convex_decompose`] through a cache in `cache_dir`, keyed by the mesh's content hash and the
/// parameters; returns the hulls and whether they came from the cache.
///
/// The hulls of one call are stored as one PLY whose connected components are the hulls. Their
/// vertices are VHACD's `f32` values, so the file round-trips them exactly. An unreadable cache
/// file is recomputed and overwritten.
pub fn convex_decompose_cached(
    mesh: &TriMesh,
    params: &DecompositionParams,
    cache_dir: &Path,
) -> Result<(Vec<TriMesh>, bool), MeshError> {
    let path = cache_path(mesh, params, cache_dir);
    if path.exists()
        && let Ok(stored) = read_parts_ply(&path)
    {
        return Ok((stored, true));
    }
    let hulls = convex_decompose(mesh, params);
    write_parts_ply(&path, &hulls)?;
    Ok((hulls, false))
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Vector3;

    #[test]
    fn a_box_gives_closed_hulls_inside_its_bounds() {
        let cube = TriMesh::cuboid(Vector3::new(0.05, 0.03, 0.02));
        let hulls = convex_decompose(&cube, &DecompositionParams::default());
        assert!(!hulls.is_empty());
        let total: Real = hulls.iter().map(TriMesh::volume).sum();
        assert!(total >= cube.volume() * 0.99, "{total} vs {}", cube.volume());
        for h in &hulls {
            assert!(is_convex(h), "{:?}", h.topology());
            let (lo, hi) = h.aabb();
            assert!(lo.x >= -0.05 - 1e-6 && hi.x <= 0.05 + 1e-6 && lo.z >= -0.02 - 1e-6 && hi.z <= 0.02 + 1e-6);
        }
    }

    #[test]
    fn display_names_every_knob() {
        let p = DecompositionParams { resolution: 32, max_hulls: 8, concavity: 0.025, max_faces: 500 };
        assert_eq!(p.to_string(), "vhacd resolution 32 max_hulls 8 concavity 0.025 max_faces 500");
    }
}
