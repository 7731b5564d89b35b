//! Turning a scanned or exported mesh into a closed, manifold, outward surface.

use std::collections::{HashMap, HashSet};

use super::{MeshError, TriMesh};
use crate::math::{Point3, Real, Vector3};
use crate::union_find::find_root;

/// Tolerances of [`repair_mesh`]; lengths are fractions of the mesh's bounding-box diagonal so
/// that the same parameters work in millimetres and in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct RepairParams {
    /// Vertices closer than this are the same vertex (fraction of the diagonal; default 1e-6, range 0-1e-3).
    pub weld_tolerance: Real,
    /// Edges shorter than this are collapsed and triangles thinner than this are dropped: needle
    /// and cap slivers (fraction of the diagonal; default 1e-4, range 0-1e-2).
    pub sliver_tolerance: Real,
    /// Components with less area, or fewer vertices, than this fraction of the largest one's are
    /// dropped as scan debris (default 0.01, range 0-1).
    pub min_component_fraction: Real,
    /// Holes with more boundary edges than this are not filled (default 200, range 3-).
    pub max_hole_edges: usize,
    /// Holes of more than three edges with a longer perimeter than this are not filled
    /// (fraction of the diagonal; default 0.15, range 0-). A three-edge hole is always filled.
    pub max_hole_perimeter: Real,
}

impl Default for RepairParams {
    fn default() -> Self {
        RepairParams {
            weld_tolerance: 1e-6,
            sliver_tolerance: 1e-4,
            min_component_fraction: 0.01,
            max_hole_edges: 200,
            max_hole_perimeter: 0.15,
        }
    }
}

/// What [`repair_mesh`] changed, for the import log.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    /// Vertices merged into a coincident one.
    pub merged_vertices: usize,
    /// Vertices merged by collapsing sliver-short edges.
    pub collapsed_vertices: usize,
    /// Triangles dropped as degenerate (repeated vertex) or thinner than the sliver tolerance.
    pub dropped_degenerate: usize,
    /// Triangles dropped because another triangle has the same three vertices.
    pub dropped_duplicates: usize,
    /// Small disconnected pieces dropped.
    pub dropped_components: usize,
    /// Triangles in those pieces.
    pub dropped_component_triangles: usize,
    /// Holes closed.
    pub filled_holes: usize,
    /// Triangles added to close them.
    pub added_triangles: usize,
    /// Input triangles whose winding was reversed.
    pub flipped_triangles: usize,
}

impl std::fmt::Display for RepairReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "merged {} vertices, collapsed {} vertices, dropped {} degenerate and {} duplicate triangles, \
             dropped {} small pieces ({} triangles), filled {} holes ({} triangles), flipped {} triangles",
            self.merged_vertices,
            self.collapsed_vertices,
            self.dropped_degenerate,
            self.dropped_duplicates,
            self.dropped_components,
            self.dropped_component_triangles,
            self.filled_holes,
            self.added_triangles,
            self.flipped_triangles
        )
    }
}

/// Merges vertices closer than `tolerance` (absolute, m; 0 merges bit-identical positions only).
///
/// Each vertex joins the lowest-indexed earlier vertex within reach, found through a hash grid
/// of cell size `tolerance`, so the cost is linear. Returns the welded mesh and how many
/// vertices were merged away.
pub fn weld_vertices(mesh: &TriMesh, tolerance: Real) -> (TriMesh, usize) {
    // Triangle soups repeat each corner ~6 times bit for bit: merging those first, with one hash
    // lookup each, leaves far fewer points for the 27-cell search.
    let (exact, merged) = weld_exact(mesh);
    if tolerance <= 0.0 {
        return (exact, merged);
    }
    let (near, more) = weld_near(&exact, tolerance);
    (near, merged + more)
}

/// The mesh over the representative vertices `reps`, with vertex `i` replaced by `map[i]`.
fn remapped(mesh: &TriMesh, reps: Vec<Point3>, map: &[u32]) -> (TriMesh, usize) {
    let merged = mesh.vertices.len() - reps.len();
    let triangles = mesh.triangles.iter().map(|t| t.map(|v| map[v as usize])).collect();
    (TriMesh { vertices: reps, triangles }, merged)
}

fn weld_exact(mesh: &TriMesh) -> (TriMesh, usize) {
    let mut reps: Vec<Point3> = Vec::new();
    let mut seen: HashMap<[u64; 3], u32> = HashMap::with_capacity(mesh.vertices.len());
    let map: Vec<u32> = mesh
        .vertices
        .iter()
        .map(|p| {
            // Adding 0.0 turns -0.0 into 0.0, so both signs of zero weld.
            let key = [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits());
            *seen.entry(key).or_insert_with(|| {
                reps.push(*p);
                reps.len() as u32 - 1
            })
        })
        .collect();
    remapped(mesh, reps, &map)
}

/// [`weld_vertices`] for a positive tolerance, through a hash grid.
fn weld_near(mesh: &TriMesh, tolerance: Real) -> (TriMesh, usize) {
    let mut reps: Vec<Point3> = Vec::new();
    let mut map: Vec<u32> = Vec::with_capacity(mesh.vertices.len());
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(mesh.vertices.len());
    let tol2 = tolerance * tolerance;
    for p in &mesh.vertices {
        let c = [p.x, p.y, p.z].map(|v| (v / tolerance).floor() as i64);
        let mut best: Option<u32> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else { continue };
                    for &r in list {
                        if (reps[r as usize] - p).norm_squared() <= tol2 && best.is_none_or(|b| r < b) {
                            best = Some(r);
                        }
                    }
                }
            }
        }
        let id = best.unwrap_or_else(|| {
            reps.push(*p);
            let id = reps.len() as u32 - 1;
            grid.entry(c).or_default().push(id);
            id
        });
        map.push(id);
    }

    remapped(mesh, reps, &map)
}

/// Repairs a mesh into one that bounds a solid, or says why it cannot.
///
/// In order: weld coincident vertices; collapse sliver-short edges; drop degenerate, sliver-thin
/// and duplicate triangles; drop small disconnected pieces; make the winding consistent across
/// shared edges; fill holes up to the size limits (a fan around the loop's centroid); turn each
/// piece outward (positive signed volume); drop unused vertices. The result is checked with
/// [`MeshTopology::is_watertight`](super::MeshTopology::is_watertight); a mesh with large holes,
/// non-manifold edges or a non-orientable surface gives [`MeshError::NotRepairable`].
///
/// # Example
/// ```
/// # use r2s2r_env::prelude::*;
/// # use r2s2r_env::mesh::{repair_mesh, RepairParams};
/// let mut cube = TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05));
/// cube.triangles[3].swap(1, 2); // one triangle wound the wrong way
/// let (fixed, report) = repair_mesh(&cube, &RepairParams::default()).unwrap();
/// assert!(fixed.topology().is_watertight());
/// assert_eq!(report.flipped_triangles, 1);
/// ```
pub fn repair_mesh(mesh: &TriMesh, params: &RepairParams) -> Result<(TriMesh, RepairReport), MeshError> {
    let checked = TriMesh::new(mesh.vertices.clone(), mesh.triangles.clone())?;
    if checked.triangles.is_empty() {
        return Err(MeshError::Invalid { what: "mesh".into(), reason: "has no triangles".into() });
    }
    let (lo, hi) = checked.aabb();
    let diag = (hi - lo).norm();
    let mut report = RepairReport::default();

    let (mut m, merged) = weld_vertices(&checked, params.weld_tolerance * diag);
    report.merged_vertices = merged;
    let sliver = params.sliver_tolerance * diag;
    report.collapsed_vertices = collapse_short_edges(&mut m, sliver);
    report.dropped_degenerate = drop_slivers(&mut m, sliver);
    report.dropped_duplicates = drop_duplicates(&mut m);
    (report.dropped_components, report.dropped_component_triangles) =
        drop_small_components(&mut m, params.min_component_fraction);

    let mut flipped = orient_consistently(&mut m);
    let original = m.triangles.len();
    let unfilled = fill_holes(&mut m, params.max_hole_edges, params.max_hole_perimeter * diag, &mut report);
    flipped.resize(m.triangles.len(), false);
    orient_outward(&mut m, &mut flipped);
    report.flipped_triangles = flipped[..original].iter().filter(|&&f| f).count();
    let m = without_unused_vertices(&m);

    let topo = m.topology();
    if topo.is_watertight() {
        return Ok((m, report));
    }
    let mut reasons = Vec::new();
    if let Some((edges, perimeter)) = unfilled.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)) {
        reasons.push(format!(
            "{} hole(s) too large to fill (largest: {edges} edges, perimeter {perimeter:.4}; limits {} edges, \
             perimeter {:.4})",
            unfilled.len(),
            params.max_hole_edges,
            params.max_hole_perimeter * diag
        ));
    }
    if topo.non_manifold_edges > 0 {
        reasons.push(format!("{} edges shared by more than two triangles", topo.non_manifold_edges));
    }
    if topo.misoriented_edges > 0 {
        reasons.push(format!("{} edges wound inconsistently (non-orientable surface)", topo.misoriented_edges));
    }
    if topo.boundary_edges > 0 && unfilled.is_empty() {
        reasons.push(format!("{} open edges not on a closed hole loop", topo.boundary_edges));
    }
    if reasons.is_empty() {
        reasons.push(format!("encloses no positive volume ({:.3e})", m.volume()));
    }
    Err(MeshError::NotRepairable {
        what: "mesh".into(),
        reason: reasons.join("; "),
        boundary_edges: topo.boundary_edges,
        non_manifold_edges: topo.non_manifold_edges,
    })
}

/// Merges the ends of every edge shorter than `length` into the lower-indexed vertex; returns
/// how many vertices were merged away. Both neighbours of a needle's short edge then repeat a
/// vertex and are dropped together, so no hole opens.
fn collapse_short_edges(m: &mut TriMesh, length: Real) -> usize {
    let mut parent: Vec<u32> = (0..m.vertices.len() as u32).collect();
    let mut merged = 0;
    let l2 = length * length;
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b && (m.vertices[a as usize] - m.vertices[b as usize]).norm_squared() < l2 {
                let (ra, rb) = (find_root(&mut parent, a), find_root(&mut parent, b));
                if ra != rb {
                    parent[ra.max(rb) as usize] = ra.min(rb);
                    merged += 1;
                }
            }
        }
    }
    if merged > 0 {
        for t in &mut m.triangles {
            *t = t.map(|v| find_root(&mut parent, v));
        }
    }
    merged
}

/// Drops triangles with a repeated vertex or a height below `height` over their longest edge.
fn drop_slivers(m: &mut TriMesh, height: Real) -> usize {
    let before = m.triangles.len();
    let verts = &m.vertices;
    m.triangles.retain(|t| {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return false;
        }
        let [a, b, c] = t.map(|v| verts[v as usize]);
        let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
        (b - a).cross(&(c - a)).norm() > height * longest
    });
    before - m.triangles.len()
}

/// Keeps the first of every set of triangles over the same three vertices, whatever their winding.
fn drop_duplicates(m: &mut TriMesh) -> usize {
    let before = m.triangles.len();
    let mut seen: HashSet<[u32; 3]> = HashSet::with_capacity(before);
    m.triangles.retain(|t| {
        let mut key = *t;
        key.sort_unstable();
        seen.insert(key)
    });
    before - m.triangles.len()
}

/// Drops components whose area or vertex count is below `fraction` of the largest's; returns
/// (components, triangles) dropped.
fn drop_small_components(m: &mut TriMesh, fraction: Real) -> (usize, usize) {
    let (labels, count) = m.component_labels();
    if count < 2 {
        return (0, 0);
    }
    let mut area = vec![0.0; count];
    let mut verts: Vec<HashSet<u32>> = vec![HashSet::new(); count];
    for (i, &l) in labels.iter().enumerate() {
        let [a, b, c] = m.triangle(i);
        area[l as usize] += (b - a).cross(&(c - a)).norm() / 2.0;
        verts[l as usize].extend(m.triangles[i]);
    }
    let max_area = area.iter().copied().fold(0.0, Real::max);
    let max_verts = verts.iter().map(HashSet::len).max().unwrap_or(0) as Real;
    let keep: Vec<bool> =
        (0..count).map(|c| area[c] >= fraction * max_area && verts[c].len() as Real >= fraction * max_verts).collect();
    let before = m.triangles.len();
    let mut i = 0;
    m.triangles.retain(|_| {
        i += 1;
        keep[labels[i - 1] as usize]
    });
    (keep.iter().filter(|&&k| !k).count(), before - m.triangles.len())
}

/// For every half-edge `3 × triangle + k` (from corner k to corner k + 1), the half-edge of the
/// other triangle on the same undirected edge when exactly two triangles share it, else `u32::MAX`.
/// Also returns how many triangles use each half-edge's undirected edge.
fn edge_twins(tris: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut halves: Vec<(u64, u32)> = Vec::with_capacity(tris.len() * 3);
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            halves.push((((a.min(b) as u64) << 32) | a.max(b) as u64, (3 * i + k) as u32));
        }
    }
    halves.sort_unstable();
    let mut twin = vec![u32::MAX; halves.len()];
    let mut uses = vec![0u32; halves.len()];
    let mut start = 0;
    while start < halves.len() {
        let end = start + halves[start..].iter().take_while(|h| h.0 == halves[start].0).count();
        for h in &halves[start..end] {
            uses[h.1 as usize] = (end - start) as u32;
        }
        if end - start == 2 {
            twin[halves[start].1 as usize] = halves[start + 1].1;
            twin[halves[start + 1].1 as usize] = halves[start].1;
        }
        start = end;
    }
    (twin, uses)
}

/// Flips triangles so that neighbours across manifold edges traverse the edge in opposite
/// directions (breadth-first from the lowest-indexed triangle of each piece); returns which were flipped.
fn orient_consistently(m: &mut TriMesh) -> Vec<bool> {
    let n = m.triangles.len();
    let (twin, _) = edge_twins(&m.triangles);
    let mut flip = vec![false; n];
    let mut seen = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..n {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        queue.push_back(seed);
        while let Some(t) = queue.pop_front() {
            for k in 0..3 {
                let h = twin[3 * t + k];
                if h == u32::MAX {
                    continue;
                }
                let u = h as usize / 3;
                if seen[u] {
                    continue;
                }
                // Same stored direction on the shared edge means exactly one of the two must flip.
                let same = m.triangles[t][k] == m.triangles[u][h as usize % 3];
                flip[u] = flip[t] ^ same;
                seen[u] = true;
                queue.push_back(u);
            }
        }
    }
    for (t, &f) in m.triangles.iter_mut().zip(&flip) {
        if f {
            t.swap(1, 2);
        }
    }
    flip
}

/// Closes boundary loops within the limits; returns (edges, perimeter) of each loop left open.
fn fill_holes(m: &mut TriMesh, max_edges: usize, max_perimeter: Real, report: &mut RepairReport) -> Vec<(usize, Real)> {
    let (_, uses) = edge_twins(&m.triangles);
    // The missing twin of each open half-edge a→b is b→a; the twins chain around each hole.
    let mut open: Vec<(u32, u32)> = (0..uses.len())
        .filter(|&h| uses[h] == 1)
        .map(|h| {
            let t = m.triangles[h / 3];
            (t[(h % 3 + 1) % 3], t[h % 3])
        })
        .collect();
    open.sort_unstable();
    let mut used = vec![false; open.len()];
    let mut unfilled = Vec::new();
    for first in 0..open.len() {
        if used[first] {
            continue;
        }
        let mut ring = Vec::new();
        let mut cur = first;
        let closed = loop {
            used[cur] = true;
            ring.push(open[cur].0);
            let next = open[cur].1;
            if next == open[first].0 {
                break true;
            }
            let from = open.partition_point(|e| e.0 < next);
            match (from..open.len()).take_while(|&j| open[j].0 == next).find(|&j| !used[j]) {
                Some(j) => cur = j,
                None => break false,
            }
        };
        let p = |v: u32| m.vertices[v as usize];
        let perimeter: Real = (0..ring.len()).map(|i| (p(ring[(i + 1) % ring.len()]) - p(ring[i])).norm()).sum();
        // A hole of three edges has exactly one filling, the missing triangle, whatever its size.
        if !closed || ring.len() > max_edges || (perimeter > max_perimeter && ring.len() > 3) {
            unfilled.push((ring.len(), perimeter));
            continue;
        }
        report.filled_holes += 1;
        if ring.len() == 3 {
            m.triangles.push([ring[0], ring[1], ring[2]]);
            report.added_triangles += 1;
            continue;
        }
        let centre = ring.iter().fold(Vector3::zeros(), |acc, &v| acc + p(v).coords) / ring.len() as Real;
        let c = m.vertices.len() as u32;
        m.vertices.push(Point3::from(centre));
        for i in 0..ring.len() {
            m.triangles.push([ring[i], ring[(i + 1) % ring.len()], c]);
        }
        report.added_triangles += ring.len();
    }
    unfilled
}

/// Reverses every piece whose signed volume is negative, so that normals point out of the solid.
fn orient_outward(m: &mut TriMesh, flipped: &mut [bool]) {
    let (labels, count) = m.component_labels();
    let mut volume = vec![0.0; count];
    for (i, &l) in labels.iter().enumerate() {
        let [a, b, c] = m.triangle(i);
        volume[l as usize] += a.coords.dot(&b.coords.cross(&c.coords));
    }
    for (i, &l) in labels.iter().enumerate() {
        if volume[l as usize] < 0.0 {
            m.triangles[i].swap(1, 2);
            flipped[i] = !flipped[i];
        }
    }
}

fn without_unused_vertices(m: &TriMesh) -> TriMesh {
    let mut remap = vec![u32::MAX; m.vertices.len()];
    let mut used: Vec<bool> = vec![false; m.vertices.len()];
    for &v in m.triangles.iter().flatten() {
        used[v as usize] = true;
    }
    let mut vertices = Vec::new();
    for (i, p) in m.vertices.iter().enumerate() {
        if used[i] {
            remap[i] = vertices.len() as u32;
            vertices.push(*p);
        }
    }
    let triangles = m.triangles.iter().map(|t| t.map(|v| remap[v as usize])).collect();
    TriMesh { vertices, triangles }
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Isometry3;

    fn cube() -> TriMesh {
        TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05))
    }

    #[test]
    fn weld_joins_near_vertices_only() {
        let m = TriMesh {
            vertices: vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1e-7, 0.0, 0.0), Point3::new(1e-3, 0.0, 0.0)],
            triangles: vec![[0, 1, 2]],
        };
        let (w, merged) = weld_vertices(&m, 1e-6);
        assert_eq!(merged, 1);
        assert_eq!(w.triangles, vec![[0, 0, 1]]);
        assert_eq!(weld_vertices(&m, 0.0).1, 0);
    }

    #[test]
    fn inside_out_cube_with_duplicates_and_a_missing_triangle_is_fixed() {
        let mut m = cube();
        m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        m.triangles.push(m.triangles[4]);
        m.triangles.push([0, 0, 5]);
        m.triangles.remove(7);
        let (fixed, report) = repair_mesh(&m, &RepairParams { max_hole_perimeter: 2.0, ..Default::default() }).unwrap();
        assert!(fixed.topology().is_watertight(), "{:?}", fixed.topology());
        assert!((fixed.volume() - cube().volume()).abs() < 1e-12);
        assert_eq!(report.dropped_duplicates, 1);
        assert_eq!(report.dropped_degenerate, 1);
        assert_eq!((report.filled_holes, report.added_triangles), (1, 1));
        assert_eq!(report.flipped_triangles, 11);
    }

    #[test]
    fn debris_is_dropped_and_output_is_deterministic() {
        let mut m = cube();
        m.append(&TriMesh::cuboid(Vector3::new(1e-3, 1e-3, 1e-3)).transformed(&Isometry3::translation(0.2, 0.0, 0.0)));
        let (a, report) = repair_mesh(&m, &RepairParams::default()).unwrap();
        let (b, _) = repair_mesh(&m, &RepairParams::default()).unwrap();
        assert_eq!((report.dropped_components, report.dropped_component_triangles), (1, 12));
        assert_eq!(a.content_hash(), b.content_hash());
        assert_eq!(a.triangles.len(), 12);
    }

    #[test]
    fn a_big_hole_is_refused_with_counts() {
        let mut m = cube();
        m.triangles.truncate(10);
        match repair_mesh(&m, &RepairParams::default()) {
            Err(MeshError::NotRepairable { boundary_edges: 4, non_manifold_edges: 0, reason, .. }) => {
                assert!(reason.contains("4 edges"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
    }
}
