//! A closed, manifold isosurface of an occupancy lattice (marching tetrahedra).

use rustc_hash::FxHashMap;

use super::{OccupancyGrid, ReconstructError};
use crate::math::{Point3, Real};
use crate::mesh::TriMesh;

/// Value outside the lattice: far below any threshold, so the surface closes at the border
/// (ConvONet pads its grid the same way before marching cubes).
const OUTSIDE: f32 = -1e6;

/// The six tetrahedra of a cube, all around its main diagonal 0-7 (corner bits x = 1, y = 2,
/// z = 4). Neighbouring cubes split their shared faces along the same diagonal, so the
/// triangulation is conforming and the surface has no cracks.
const TETS: [[usize; 4]; 6] = [[0, 1, 3, 7], [0, 1, 5, 7], [0, 2, 3, 7], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 6, 7]];

/// Triangulates the surface where `grid` crosses its threshold, in the normalized frame.
///
/// Marching tetrahedra rather than marching cubes: a piecewise-linear field on a conforming
/// tetrahedral mesh has no ambiguous cases, so the result is watertight and manifold by
/// construction, with each vertex shared by all triangles on its lattice edge. Triangles wind
/// outward, away from occupied space. Values at the threshold count as occupied.
pub fn extract_isosurface(grid: &OccupancyGrid) -> Result<TriMesh, ReconstructError> {
    let n = grid.n;
    let thr = grid.threshold;
    // Padded lattice coordinates run from -1 to n; index them from 0.
    let m = n + 2;
    // The padded lattice as one array, so the scan over all m³ cubes reads corners by offset.
    let mut padded = vec![OUTSIDE; m * m * m];
    for i in 0..n {
        for j in 0..n {
            let row = ((i + 1) * m + j + 1) * m + 1;
            padded[row..row + n].copy_from_slice(&grid.values[(i * n + j) * n..(i * n + j + 1) * n]);
        }
    }
    let offsets: [usize; 8] = std::array::from_fn(|c| ((c & 1) * m + ((c >> 1) & 1)) * m + ((c >> 2) & 1));
    let mut vertices: Vec<Point3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // Keyed by the edge's two lattice ids in one word; SipHash here cost as much as the marching.
    let mut edge_vertex: FxHashMap<u64, u32> = FxHashMap::default();
    let lattice = |p: u32| -> [Real; 3] {
        let p = p as usize;
        [(p / (m * m)) as Real - 1.0, ((p / m) % m) as Real - 1.0, (p % m) as Real - 1.0]
    };
    for i in 0..m - 1 {
        for j in 0..m - 1 {
            for k in 0..m - 1 {
                let base = (i * m + j) * m + k;
                let vals = offsets.map(|o| padded[base + o]);
                let inside = vals.iter().filter(|&&v| v >= thr).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                for tet in TETS {
                    let corners = tet.map(|c| ((base + offsets[c]) as u32, vals[c]));
                    march_tet(&corners, thr, &lattice, grid, &mut vertices, &mut triangles, &mut edge_vertex);
                }
            }
        }
    }
    if triangles.is_empty() {
        return Err(ReconstructError::EmptySurface { threshold: thr });
    }
    Ok(TriMesh { vertices, triangles })
}

fn march_tet(
    corners: &[(u32, f32); 4],
    thr: f32,
    lattice: &dyn Fn(u32) -> [Real; 3],
    grid: &OccupancyGrid,
    vertices: &mut Vec<Point3>,
    triangles: &mut Vec<[u32; 3]>,
    edge_vertex: &mut FxHashMap<u64, u32>,
) {
    // Fixed arrays, not vectors: a 128³ isosurface marches ~10⁵ tetrahedra.
    let (mut ins, mut outs) = ([0usize; 4], [0usize; 4]);
    let (mut ni, mut no) = (0, 0);
    for (c, &(_, v)) in corners.iter().enumerate() {
        if v >= thr {
            ins[ni] = c;
            ni += 1;
        } else {
            outs[no] = c;
            no += 1;
        }
    }
    if ni == 0 || no == 0 {
        return;
    }
    // The crossing edges, as (inside corner, outside corner), in a cyclic order.
    let (edges, n_edges) = match (ni, no) {
        (1, 3) => ([(ins[0], outs[0]), (ins[0], outs[1]), (ins[0], outs[2]), (0, 0)], 3),
        (3, 1) => ([(ins[0], outs[0]), (ins[1], outs[0]), (ins[2], outs[0]), (0, 0)], 3),
        _ => ([(ins[0], outs[0]), (ins[0], outs[1]), (ins[1], outs[1]), (ins[1], outs[0])], 4),
    };
    let edges = &edges[..n_edges];
    let pos = |c: usize| Point3::from(lattice(corners[c].0));
    // Orientation from the edge midpoints, which never degenerate, then the real crossings.
    let mid = [0, 1, 2].map(|e| nalgebra::center(&pos(edges[e].0), &pos(edges[e].1)));
    let centroid = |cs: &[usize]| cs.iter().map(|&c| pos(c).coords).sum::<nalgebra::Vector3<Real>>() / cs.len() as Real;
    let outward = centroid(&outs[..no]) - centroid(&ins[..ni]);
    let normal = (mid[1] - mid[0]).cross(&(mid[2] - mid[0]));
    let flip = normal.dot(&outward) < 0.0;
    let mut ids = [0u32; 4];
    for (slot, &(a, b)) in ids.iter_mut().zip(edges) {
        let (ia, va) = corners[a];
        let (ib, vb) = corners[b];
        let key = (u64::from(ia.min(ib)) << 32) | u64::from(ia.max(ib));
        *slot = *edge_vertex.entry(key).or_insert_with(|| {
            let t = ((thr - va) / (vb - va)).clamp(0.0, 1.0) as Real;
            let (pa, pb) = (lattice(ia), lattice(ib));
            let g = [0, 1, 2].map(|x| pa[x] + t * (pb[x] - pa[x]));
            vertices.push(grid.position(g));
            vertices.len() as u32 - 1
        });
    }
    let mut emit = |a: u32, b: u32, c: u32| triangles.push(if flip { [a, c, b] } else { [a, b, c] });
    emit(ids[0], ids[1], ids[2]);
    if n_edges == 4 {
        emit(ids[0], ids[2], ids[3]);
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::reconstruct::{MiseParams, mise};

    #[test]
    fn a_sphere_is_closed_and_outward() {
        let params = MiseParams { resolution_0: 16, upsampling_steps: 1, ..Default::default() };
        let grid = mise(&params, |p| {
            p.iter().map(|p| 20.0 * (0.3 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())).collect()
        })
        .unwrap();
        let mesh = extract_isosurface(&grid).unwrap();
        let topo = mesh.topology();
        assert!(topo.is_watertight(), "{topo:?}");
        assert_eq!(topo.components, 1);
        assert_eq!(topo.euler_characteristic, 2);
        let v = mesh.volume();
        // The surface is where 20 (0.3 − r) equals the logit threshold.
        let r = 0.3 - params.logit_threshold() as f64 / 20.0;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!((v - exact).abs() < 0.03 * exact, "{v} vs {exact}");
    }

    #[test]
    fn occupancy_at_the_border_is_closed_off() {
        let params = MiseParams { resolution_0: 8, upsampling_steps: 0, ..Default::default() };
        let grid = mise(&params, |p| vec![1.0; p.len()]).unwrap();
        let mesh = extract_isosurface(&grid).unwrap();
        assert!(mesh.topology().is_watertight());
        let (lo, hi) = mesh.aabb();
        assert!(lo.x <= -0.549 && hi.x >= 0.549);
    }
}
