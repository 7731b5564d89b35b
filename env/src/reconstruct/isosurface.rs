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
    let value = |i: usize, j: usize, k: usize| -> f32 {
        if i == 0 || j == 0 || k == 0 || i > n || j > n || k > n { OUTSIDE } else { grid.value(i - 1, j - 1, k - 1) }
    };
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
                let mut ids = [0u32; 8];
                let mut vals = [0f32; 8];
                let mut inside = 0;
                for c in 0..8 {
                    let (a, b, d) = (i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
                    ids[c] = ((a * m + b) * m + d) as u32;
                    vals[c] = value(a, b, d);
                    inside += (vals[c] >= thr) as usize;
                }
                if inside == 0 || inside == 8 {
                    continue;
                }
                for tet in TETS {
                    let corners = tet.map(|c| (ids[c], vals[c]));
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
    let (ins, outs): (Vec<usize>, Vec<usize>) = (0..4).partition(|&c| corners[c].1 >= thr);
    if ins.is_empty() || outs.is_empty() {
        return;
    }
    // The crossing edges, as (inside corner, outside corner), in a cyclic order.
    let edges: Vec<(usize, usize)> = match (ins.len(), outs.len()) {
        (1, 3) => outs.iter().map(|&o| (ins[0], o)).collect(),
        (3, 1) => ins.iter().map(|&a| (a, outs[0])).collect(),
        _ => vec![(ins[0], outs[0]), (ins[0], outs[1]), (ins[1], outs[1]), (ins[1], outs[0])],
    };
    let pos = |c: usize| Point3::from(lattice(corners[c].0));
    // Orientation from the edge midpoints, which never degenerate, then the real crossings.
    let mid: Vec<Point3> = edges.iter().map(|&(a, b)| nalgebra::center(&pos(a), &pos(b))).collect();
    let centroid = |cs: &[usize]| cs.iter().map(|&c| pos(c).coords).sum::<nalgebra::Vector3<Real>>() / cs.len() as Real;
    let outward = centroid(&outs) - centroid(&ins);
    let normal = (mid[1] - mid[0]).cross(&(mid[2] - mid[0]));
    let flip = normal.dot(&outward) < 0.0;
    let ids: Vec<u32> = edges
        .iter()
        .map(|&(a, b)| {
            let (ia, va) = corners[a];
            let (ib, vb) = corners[b];
            let key = (u64::from(ia.min(ib)) << 32) | u64::from(ia.max(ib));
            *edge_vertex.entry(key).or_insert_with(|| {
                let t = ((thr - va) / (vb - va)).clamp(0.0, 1.0) as Real;
                let (pa, pb) = (lattice(ia), lattice(ib));
                let g = [0, 1, 2].map(|x| pa[x] + t * (pb[x] - pa[x]));
                vertices.push(grid.position(g));
                vertices.len() as u32 - 1
            })
        })
        .collect();
    let mut emit = |a: u32, b: u32, c: u32| triangles.push(if flip { [a, c, b] } else { [a, b, c] });
    emit(ids[0], ids[1], ids[2]);
    if ids.len() == 4 {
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
