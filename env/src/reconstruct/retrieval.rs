//! The retrieval baseline (Han et al., ICRA 2021): the train-set mesh of the same category that
//! best fits the cloud, in one of 24 axis-aligned rotations, after a 4-parameter fit.

use rapier3d::parry::query::PointQuery;
use rapier3d::parry::shape::TriMesh as ParryMesh;

use crate::math::{Point3, Real, UnitQuaternion, Vector3, to_glam_point};
use crate::mesh::TriMesh;
use crate::objects::{Category, ObjectModel};

/// Knobs of [`RetrievalDatabase::fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct RetrievalParams {
    /// (mesh, rotation) pairs kept from the coarse bounding-box match for the fine fit (default 12, ≥ 1).
    pub candidates: usize,
    /// Cloud points used in the fine fit (default 300, ≥ 10).
    pub fit_points: usize,
    /// Nelder-Mead iterations of the fine fit (default 80).
    pub iterations: usize,
    /// Weight of the upright term `1 − up·z` in the coarse error (default 0.2, as the reference).
    pub upright_weight: Real,
}

impl Default for RetrievalParams {
    fn default() -> Self {
        RetrievalParams { candidates: 12, fit_points: 300, iterations: 80, upright_weight: 0.2 }
    }
}

struct Entry {
    category: Category,
    id: String,
    mesh: TriMesh,
    query: ParryMesh,
}

/// Train-set meshes by category, indexed for point-to-mesh distances.
pub struct RetrievalDatabase {
    entries: Vec<Entry>,
    /// The knobs of the fit.
    pub params: RetrievalParams,
}

/// The 24 rotations that map the coordinate axes onto themselves.
fn axis_rotations() -> Vec<nalgebra::Matrix3<Real>> {
    let mut out = Vec::with_capacity(24);
    for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        for signs in 0..8 {
            let mut m = nalgebra::Matrix3::zeros();
            for (row, &col) in perm.iter().enumerate() {
                m[(row, col)] = if signs >> row & 1 == 1 { -1.0 } else { 1.0 };
            }
            if m.determinant() > 0.0 {
                out.push(m);
            }
        }
    }
    out
}

/// A placement of a candidate: `p_W = Rz(yaw)·s·(R·p − anchor) + (base + (du, dv, 0))`.
struct Placement {
    rotation: nalgebra::Matrix3<Real>,
    anchor: Vector3,
    base: Vector3,
}

impl Placement {
    fn to_world(&self, x: &[Real; 4]) -> Isometry3Scaled {
        let [s, yaw, du, dv] = *x;
        Isometry3Scaled {
            rz: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            s,
            t: self.base + Vector3::new(du, dv, 0.0),
        }
    }
}

struct Isometry3Scaled {
    rz: UnitQuaternion,
    s: Real,
    t: Vector3,
}

impl RetrievalDatabase {
    /// A database of `models` (their canonical meshes), usually the train split's objects.
    pub fn new<'a>(models: impl IntoIterator<Item = &'a ObjectModel>) -> Self {
        let entries = models
            .into_iter()
            .filter_map(|m| {
                let v = m.mesh.vertices.iter().map(to_glam_point).collect();
                let query = ParryMesh::new(v, m.mesh.triangles.clone()).ok()?;
                Some(Entry { category: m.category, id: m.id.clone(), mesh: m.mesh.clone(), query })
            })
            .collect();
        RetrievalDatabase { entries, params: RetrievalParams::default() }
    }

    /// Number of meshes of `category`.
    pub fn count(&self, category: Category) -> usize {
        self.entries.iter().filter(|e| e.category == category).count()
    }

    /// The best fit of a `category` mesh to the world cloud `points`: the placed world mesh, the
    /// id of the retrieved mesh and its RMS point-to-mesh distance, m. `None` if the database
    /// holds no mesh of that category or the cloud is empty.
    pub fn fit(&self, category: Category, points: &[Point3]) -> Option<(TriMesh, String, Real)> {
        if points.is_empty() {
            return None;
        }
        let (clo, chi) = bounds(points);
        let cdim = chi - clo;
        let base = Vector3::new(0.5 * (clo.x + chi.x), 0.5 * (clo.y + chi.y), clo.z);
        // Coarse: bounding-box dimensions, scale from the height, plus the upright term.
        let mut coarse: Vec<(Real, usize, nalgebra::Matrix3<Real>, Vector3, Real)> = Vec::new();
        for (ei, e) in self.entries.iter().enumerate().filter(|(_, e)| e.category == category) {
            for r in axis_rotations() {
                let rotated: Vec<Vector3> = e.mesh.vertices.iter().map(|p| r * p.coords).collect();
                let (lo, hi) = rotated
                    .iter()
                    .fold((Vector3::repeat(Real::INFINITY), Vector3::repeat(Real::NEG_INFINITY)), |(lo, hi), v| {
                        (lo.inf(v), hi.sup(v))
                    });
                let mdim = hi - lo;
                if mdim.z.is_nan() || mdim.z <= 0.0 {
                    continue;
                }
                let s = cdim.z.max(1e-4) / mdim.z;
                let diam = cdim.norm().max(1e-6);
                let dims: Real = (0..3).map(|a| (s * mdim[a] - cdim[a]).abs() / diam).sum();
                let up = (r * Vector3::z()).z;
                let err = dims + self.params.upright_weight * (1.0 - up);
                let anchor = Vector3::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), lo.z);
                coarse.push((err, ei, r, anchor, s));
            }
        }
        if coarse.is_empty() {
            return None;
        }
        coarse.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        coarse.truncate(self.params.candidates.max(1));
        let step = (points.len() / self.params.fit_points.max(10)).max(1);
        let sample: Vec<Point3> = points.iter().step_by(step).copied().collect();
        let mut best: Option<(Real, usize, Placement, [Real; 4])> = None;
        for (_, ei, r, anchor, s0) in coarse {
            let e = &self.entries[ei];
            let place = Placement { rotation: r, anchor, base };
            let cost = |x: &[Real; 4]| -> Real {
                if x[0].is_nan() || x[0] <= 0.0 {
                    return Real::INFINITY;
                }
                let w = place.to_world(x);
                let sum: Real = sample
                    .iter()
                    .map(|p| {
                        // Cloud point into the candidate's canonical frame.
                        let q = r.transpose() * (w.rz.inverse() * (p.coords - w.t) / w.s + place.anchor);
                        let proj = e.query.project_local_point(to_glam_point(&Point3::from(q)), false);
                        let d = (proj.point - to_glam_point(&Point3::from(q))).length() as Real * w.s;
                        d * d
                    })
                    .sum();
                (sum / sample.len() as Real).sqrt()
            };
            let (x, rms) =
                nelder_mead(&cost, [s0, 0.0, 0.0, 0.0], [0.05 * s0, 0.4, 0.01, 0.01], self.params.iterations);
            if best.as_ref().is_none_or(|b| rms < b.0) {
                best = Some((rms, ei, place, x));
            }
        }
        let (rms, ei, place, x) = best?;
        let e = &self.entries[ei];
        let w = place.to_world(&x);
        let vertices = e
            .mesh
            .vertices
            .iter()
            .map(|p| Point3::from(w.rz * ((place.rotation * p.coords - place.anchor) * w.s) + w.t))
            .collect();
        Some((TriMesh { vertices, triangles: e.mesh.triangles.clone() }, e.id.clone(), rms))
    }
}

fn bounds(points: &[Point3]) -> (Point3, Point3) {
    points.iter().fold((points[0], points[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
}

/// Minimizes `f` from `x0` with initial simplex steps `step` (deterministic, fixed iterations).
fn nelder_mead(f: &dyn Fn(&[Real; 4]) -> Real, x0: [Real; 4], step: [Real; 4], iterations: usize) -> ([Real; 4], Real) {
    let mut simplex: Vec<([Real; 4], Real)> = vec![(x0, f(&x0))];
    for i in 0..4 {
        let mut x = x0;
        x[i] += step[i];
        simplex.push((x, f(&x)));
    }
    let combine =
        |a: &[Real; 4], b: &[Real; 4], t: Real| -> [Real; 4] { std::array::from_fn(|i| a[i] + t * (b[i] - a[i])) };
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid: [Real; 4] = std::array::from_fn(|i| simplex[..4].iter().map(|s| s.0[i]).sum::<Real>() / 4.0);
        let worst = simplex[4];
        let reflected = combine(&centroid, &worst.0, -1.0);
        let fr = f(&reflected);
        if fr < simplex[0].1 {
            let expanded = combine(&centroid, &worst.0, -2.0);
            let fe = f(&expanded);
            simplex[4] = if fe < fr { (expanded, fe) } else { (reflected, fr) };
        } else if fr < simplex[3].1 {
            simplex[4] = (reflected, fr);
        } else {
            let contracted = combine(&centroid, &worst.0, 0.5);
            let fc = f(&contracted);
            if fc < worst.1 {
                simplex[4] = (contracted, fc);
            } else {
                let best = simplex[0].0;
                for s in simplex.iter_mut().skip(1) {
                    s.0 = combine(&best, &s.0, 0.5);
                    s.1 = f(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    simplex[0]
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn twenty_four_proper_rotations() {
        let r = axis_rotations();
        assert_eq!(r.len(), 24);
        for (i, a) in r.iter().enumerate() {
            assert!((a.determinant() - 1.0).abs() < 1e-12);
            assert!(r[..i].iter().all(|b| (a - b).norm() > 0.5));
        }
    }

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let f = |x: &[Real; 4]| (x[0] - 1.0).powi(2) + (x[1] + 2.0).powi(2) + x[2].powi(2) + (x[3] - 0.5).powi(2);
        let (x, v) = nelder_mead(&f, [0.0; 4], [0.5; 4], 400);
        assert!(v < 1e-6, "{x:?} {v}");
    }
}
