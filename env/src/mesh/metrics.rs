use super::TriMesh;
use crate::math::{Point3, Real, Vector3};
use crate::union_find::find_root;

/// Combinatorial facts about a mesh's surface, used to decide whether it bounds a solid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshTopology {
    /// Undirected edges used by exactly one triangle (holes).
    pub boundary_edges: usize,
    /// Undirected edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Directed edges used twice in the same direction: neighbours wound inconsistently.
    pub misoriented_edges: usize,
    /// Triangles with a repeated vertex index.
    pub degenerate_triangles: usize,
    /// Connected components by shared edges.
    pub components: usize,
    /// V − E + F over the referenced vertices; 2 per sphere-like closed component.
    pub euler_characteristic: i64,
    /// Whether the signed volume is positive (outward winding).
    pub outward: bool,
}

impl MeshTopology {
    /// Computes the report for `mesh`.
    pub fn of(mesh: &TriMesh) -> Self {
        // Sorted edge lists and an index union-find: hashing every edge cost more than the
        // rest of a reconstruction's mesh work together.
        let mut directed: Vec<(u32, u32)> = Vec::with_capacity(mesh.triangles.len() * 3);
        let mut degenerate = 0;
        for t in &mesh.triangles {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                degenerate += 1;
                continue;
            }
            directed.extend((0..3).map(|k| (t[k], t[(k + 1) % 3])));
        }
        directed.sort_unstable();
        let misoriented = runs(&directed).filter(|&(_, n)| n > 1).count();
        let mut undirected: Vec<(u32, u32)> = directed.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect();
        undirected.sort_unstable();
        let (mut edges, mut boundary, mut non_manifold) = (0usize, 0, 0);
        let n = undirected.iter().map(|&(_, b)| b as usize + 1).max().unwrap_or(0);
        let mut parent: Vec<u32> = (0..n as u32).collect();
        let mut used = vec![false; n];
        for (&(a, b), count) in runs(&undirected) {
            edges += 1;
            boundary += usize::from(count == 1);
            non_manifold += usize::from(count > 2);
            used[a as usize] = true;
            used[b as usize] = true;
            let (ra, rb) = (find_root(&mut parent, a), find_root(&mut parent, b));
            if ra != rb {
                parent[rb as usize] = ra;
            }
        }
        let vertices = used.iter().filter(|&&u| u).count();
        let components = (0..n as u32).filter(|&v| used[v as usize] && find_root(&mut parent, v) == v).count();
        let faces = (mesh.triangles.len() - degenerate) as i64;
        MeshTopology {
            boundary_edges: boundary,
            non_manifold_edges: non_manifold,
            misoriented_edges: misoriented,
            degenerate_triangles: degenerate,
            components,
            euler_characteristic: vertices as i64 - edges as i64 + faces,
            outward: mesh.volume() > 0.0,
        }
    }

    /// Closed, manifold, consistently and outwardly oriented: the mesh bounds a solid.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.misoriented_edges == 0
            && self.degenerate_triangles == 0
            && self.outward
    }
}

/// Each distinct item of the sorted `items` with how many times it occurs.
fn runs<T: PartialEq>(items: &[T]) -> impl Iterator<Item = (&T, usize)> {
    items.chunk_by(|a, b| a == b).map(|run| (&run[0], run.len()))
}

/// How a reconstruction is scored against the ground truth (ConvONet's `eval.py` protocol).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeMetricsParams {
    /// Surface points sampled on each mesh (default 100 000, ≥ 1).
    pub surface_points: usize,
    /// Uniform points in the padded unit cube for the IoU (default 100 000, ≥ 1).
    pub volume_points: usize,
    /// Distance below which a point counts for the F-score, normalized units (default 0.01, 1 %).
    pub fscore_threshold: Real,
    /// Padding of the IoU cube, `[-(1+p)/2, (1+p)/2]³` (default 0.1).
    pub padding: Real,
    /// Seed of all samples (default 0).
    pub seed: u64,
}

impl Default for ShapeMetricsParams {
    fn default() -> Self {
        ShapeMetricsParams {
            surface_points: 100_000,
            volume_points: 100_000,
            fscore_threshold: 0.01,
            padding: 0.1,
            seed: 0,
        }
    }
}

/// The four reconstruction scores of ConvONet, computed in the ground truth's normalized frame
/// (centre of its bounds at the origin, largest extent 1), so distances are fractions of the
/// object's size. ConvONet's tables print Chamfer-L1 ×10; these are not scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeMetrics {
    /// ½(accuracy + completeness), mean nearest-neighbour distances both ways.
    pub chamfer_l1: Real,
    /// Volumetric intersection over union on uniform points.
    pub iou: Real,
    /// Harmonic mean of precision and recall at the threshold.
    pub fscore: Real,
    /// Mean |n_pred · n_gt| of nearest neighbours, both ways.
    pub normal_consistency: Real,
}

impl ShapeMetrics {
    /// Scores `predicted` against `truth`, both closed meshes in the same frame.
    pub fn compare(predicted: &TriMesh, truth: &TriMesh, params: &ShapeMetricsParams) -> ShapeMetrics {
        use rand::{Rng, SeedableRng};
        use rayon::prelude::*;

        let (lo, hi) = truth.aabb();
        let center = nalgebra::center(&lo, &hi);
        let scale = (hi - lo).max().max(1e-12);
        let norm = |m: &TriMesh| TriMesh {
            vertices: m.vertices.iter().map(|p| Point3::from((p - center) / scale)).collect(),
            triangles: m.triangles.clone(),
        };
        let (pred, gt) = (norm(predicted), norm(truth));
        let (pp, pn) = super::sample_surface(&pred, params.surface_points, params.seed);
        let (gp, gn) = super::sample_surface(&gt, params.surface_points, params.seed.wrapping_add(1));
        if pp.is_empty() || gp.is_empty() {
            return ShapeMetrics { chamfer_l1: Real::INFINITY, iou: 0.0, fscore: 0.0, normal_consistency: 0.0 };
        }
        // For each query point: distance to the nearest reference point and |cos| of their normals.
        let nearest = |q: &[Point3], qn: &[Vector3], r: &[Point3], rn: &[Vector3]| -> Vec<(Real, Real)> {
            let grid = crate::sensing::NeighborGrid::new(r);
            q.par_iter()
                .zip(qn)
                .map_init(Vec::new, |out, (p, n)| {
                    grid.knn(p, 1, out);
                    let (d2, i) = out[0];
                    (d2.sqrt(), n.dot(&rn[i as usize]).abs())
                })
                .collect()
        };
        let to_gt = nearest(&pp, &pn, &gp, &gn);
        let to_pred = nearest(&gp, &gn, &pp, &pn);
        let mean = |v: &[(Real, Real)], f: fn(&(Real, Real)) -> Real| v.iter().map(f).sum::<Real>() / v.len() as Real;
        let accuracy = mean(&to_gt, |x| x.0);
        let completeness = mean(&to_pred, |x| x.0);
        let nc = 0.5 * (mean(&to_gt, |x| x.1) + mean(&to_pred, |x| x.1));
        let t = params.fscore_threshold;
        let precision = to_gt.iter().filter(|x| x.0 < t).count() as Real / to_gt.len() as Real;
        let recall = to_pred.iter().filter(|x| x.0 < t).count() as Real / to_pred.len() as Real;
        let fscore = if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 };

        let half = 0.5 * (1.0 + params.padding);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(params.seed.wrapping_add(2));
        let uniform: Vec<Point3> = (0..params.volume_points)
            .map(|_| {
                Point3::new(rng.random_range(-half..half), rng.random_range(-half..half), rng.random_range(-half..half))
            })
            .collect();
        let in_pred = super::InsideTest::new(&pred).contains_all(&uniform);
        let in_gt = super::InsideTest::new(&gt).contains_all(&uniform);
        let inter = in_pred.iter().zip(&in_gt).filter(|(a, b)| **a && **b).count();
        let union = in_pred.iter().zip(&in_gt).filter(|(a, b)| **a || **b).count();
        let iou = if union > 0 { inter as Real / union as Real } else { 0.0 };
        ShapeMetrics { chamfer_l1: 0.5 * (accuracy + completeness), iou, fscore, normal_consistency: nc }
    }
}

#[cfg(test)]
mod shape_test {
    use super::*;

    #[test]
    fn a_mesh_matches_itself_and_not_a_shifted_copy() {
        let cube = TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05));
        let params = ShapeMetricsParams::default();
        let same = ShapeMetrics::compare(&cube, &cube, &params);
        // Two independent 100k samplings of the same surface: the floor is their spacing.
        assert!(same.iou > 0.999 && same.fscore > 0.85 && same.normal_consistency > 0.98, "{same:?}");
        assert!(same.chamfer_l1 < 0.006, "{same:?}");
        let shifted = cube.transformed(&crate::math::Isometry3::translation(0.05, 0.0, 0.0));
        let off = ShapeMetrics::compare(&shifted, &cube, &params);
        // Half the cube overlaps; the IoU cube [-0.55, 0.55]³ clips the shifted copy at x = 0.55:
        // IoU = 0.5 / (1 + 0.05).
        assert!((off.iou - 0.5 / 1.05).abs() < 0.02, "{off:?}");
        assert!(off.chamfer_l1 > 0.1 && off.fscore < 0.7, "{off:?}");
    }
}

#[cfg(test)]
mod topology_test {
    use super::*;
    use crate::math::Isometry3;

    #[test]
    fn holes_flips_and_pieces_are_counted() {
        let mut two = TriMesh::cuboid(Vector3::new(1.0, 1.0, 1.0));
        two.append(&two.transformed(&Isometry3::translation(5.0, 0.0, 0.0)));
        let t = two.topology();
        assert!(t.is_watertight(), "{t:?}");
        assert_eq!((t.components, t.euler_characteristic), (2, 4));

        let mut holed = two.clone();
        holed.triangles.pop();
        let t = holed.topology();
        assert_eq!((t.boundary_edges, t.components, t.euler_characteristic), (3, 2, 3));

        let mut flipped = two.clone();
        flipped.triangles[0].swap(1, 2);
        let t = flipped.topology();
        // The flipped face runs all three of its edges the same way as its neighbours.
        assert_eq!((t.misoriented_edges, t.boundary_edges, t.non_manifold_edges), (3, 0, 0));
        assert!(!t.is_watertight());

        let mut fin = two;
        let [a, b, _] = fin.triangles[0];
        fin.vertices.push(Point3::new(0.0, 0.0, 9.0));
        let apex = fin.vertices.len() as u32 - 1;
        fin.triangles.extend([[a, b, apex], [a, a, b]]);
        let t = fin.topology();
        assert_eq!((t.non_manifold_edges, t.degenerate_triangles), (1, 1));
    }
}
