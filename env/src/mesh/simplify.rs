//! Quadric edge-collapse simplification (Garland and Heckbert, 1997) that keeps a closed
//! surface closed and its topology unchanged.
//!
//! A 128³ isosurface has 10⁵-10⁶ triangles, far more than the 64-voxel convex decomposition
//! or a contact solver can use; scanned meshes are often as dense. Collapsing the cheapest
//! edge first, with each vertex's error measured against the planes of the faces it has
//! absorbed, removes the redundant triangles of flat and gently curved regions first and
//! keeps the thin walls of bowls and mugs: an edge collapse never joins the two faces of a wall.

use super::TriMesh;
use crate::math::{Point3, Real, Vector3};

/// The sum of squared distances to a set of planes, as the symmetric 4×4 form `[n, d]ᵀ[n, d]`.
#[derive(Clone, Copy, Debug, Default)]
struct Quadric([Real; 10]);

impl Quadric {
    /// The plane through `p` with unit normal `n`, weighted by `w` (the face's area).
    fn plane(n: Vector3, p: &Point3, w: Real) -> Quadric {
        let d = -n.dot(&p.coords);
        let (a, b, c) = (n.x, n.y, n.z);
        Quadric([a * a, a * b, a * c, a * d, b * b, b * c, b * d, c * c, c * d, d * d].map(|x| x * w))
    }

    fn add(&mut self, o: &Quadric) {
        self.0.iter_mut().zip(o.0).for_each(|(a, b)| *a += b);
    }

    /// Weighted squared distance of `p` to the planes.
    fn error(&self, p: &Point3) -> Real {
        let q = &self.0;
        let (x, y, z) = (p.x, p.y, p.z);
        q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9]
    }

    /// The point of least error, if the planes pin one down well.
    fn minimizer(&self) -> Option<Point3> {
        let q = &self.0;
        let a = nalgebra::Matrix3::new(q[0], q[1], q[2], q[1], q[4], q[5], q[2], q[5], q[7]);
        // A near-singular system (planes almost parallel: a flat or cylindrical patch) has a
        // line or plane of minimizers; its "solution" would fly off, so the caller falls back.
        let scale = q[0] + q[4] + q[7];
        let det = a.determinant();
        if scale <= 0.0 || det.abs() < 1e-9 * scale * scale * scale {
            return None;
        }
        // Cramer's rule on the symmetric system A x = -b.
        let b = -Vector3::new(q[3], q[6], q[8]);
        let col = |k: usize| {
            let mut m = a;
            m.set_column(k, &b);
            m.determinant() / det
        };
        Some(Point3::new(col(0), col(1), col(2)))
    }
}

/// One candidate collapse of a pass: edge `(u, v)` into `u`, at its cost when the pass began.
#[derive(Clone, Copy, Debug)]
struct Collapse {
    cost: f32,
    u: u32,
    v: u32,
}

/// The mesh being simplified: positions, absorbed quadrics, and faces around each vertex.
struct Decimator {
    pos: Vec<Point3>,
    quadric: Vec<Quadric>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    /// Faces that use each vertex; may hold dead faces, which are skipped.
    around: Vec<Vec<u32>>,
    alive: Vec<bool>,
    /// Vertices on an open boundary stay put, so holes keep their rims.
    boundary: Vec<bool>,
    live_faces: usize,
    /// Reused neighbour lists of the two ends of the edge being checked.
    scratch: (Vec<u32>, Vec<u32>),
}

impl Decimator {
    fn new(mesh: &TriMesh) -> Decimator {
        let n = mesh.vertices.len();
        let mut quadric = vec![Quadric::default(); n];
        let mut around = vec![Vec::new(); n];
        for (f, t) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = mesh.triangle(f);
            let cross = (b - a).cross(&(c - a));
            let len = cross.norm();
            if len > 0.0 {
                let q = Quadric::plane(cross / len, &a, 0.5 * len);
                t.iter().for_each(|&v| quadric[v as usize].add(&q));
            }
            t.iter().for_each(|&v| around[v as usize].push(f as u32));
        }
        let mut edges: Vec<(u32, u32)> = mesh
            .triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
            .collect();
        edges.sort_unstable();
        let mut boundary = vec![false; n];
        for run in edges.chunk_by(|a, b| a == b) {
            if run.len() != 2 {
                // Open (one face) or non-manifold (three or more): both ends are frozen.
                boundary[run[0].0 as usize] = true;
                boundary[run[0].1 as usize] = true;
            }
        }
        Decimator {
            pos: mesh.vertices.clone(),
            quadric,
            faces: mesh.triangles.clone(),
            face_alive: vec![true; mesh.triangles.len()],
            around,
            alive: vec![true; n],
            boundary,
            live_faces: mesh.triangles.len(),
            scratch: Default::default(),
        }
    }

    /// The current cost of collapsing edge `(u, v)`, or NaN when an end is frozen.
    fn cost(&self, u: u32, v: u32) -> f32 {
        if self.boundary[u as usize] || self.boundary[v as usize] {
            return f32::NAN;
        }
        self.target(u, v).0 as f32
    }

    /// The least-error position for the vertex that replaces edge `(u, v)`, and its error.
    fn target(&self, u: u32, v: u32) -> (Real, Point3) {
        let (ui, vi) = (u as usize, v as usize);
        let mut q = self.quadric[ui];
        q.add(&self.quadric[vi]);
        let (a, b) = (self.pos[ui], self.pos[vi]);
        let mid = nalgebra::center(&a, &b);
        // The optimum is kept only near the edge: far away it comes from ill-conditioning.
        let reach = 2.0 * (b - a).norm();
        let mut best = [a, b, mid].map(|p| (q.error(&p), p)).into_iter().min_by(|x, y| x.0.total_cmp(&y.0)).unwrap();
        if let Some(p) = q.minimizer().filter(|p| (p - mid).norm() <= reach) {
            let e = q.error(&p);
            if e < best.0 {
                best = (e, p);
            }
        }
        (best.0.max(0.0), best.1)
    }

    fn live_around(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.around[v as usize].iter().copied().filter(|&f| self.face_alive[f as usize])
    }

    /// Vertices sharing a live face with `v`, sorted and unique, into `out`.
    fn neighbours(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        out.extend(self.live_around(v).flat_map(|f| self.faces[f as usize]).filter(|&w| w != v));
        out.sort_unstable();
        out.dedup();
    }

    /// Whether collapsing `(u, v)` into `target` keeps the surface a manifold of the same
    /// topology with no face folded over or squashed flat.
    fn can_collapse(&mut self, u: u32, v: u32, target: Point3) -> bool {
        let (mut nu, mut nv) = std::mem::take(&mut self.scratch);
        let ok = self.link_and_flip_ok(u, v, target, &mut nu, &mut nv);
        self.scratch = (nu, nv);
        ok
    }

    fn link_and_flip_ok(&self, u: u32, v: u32, target: Point3, nu: &mut Vec<u32>, nv: &mut Vec<u32>) -> bool {
        if self.live_around(u).filter(|&f| self.faces[f as usize].contains(&v)).count() != 2 {
            return false;
        }
        // Link condition: the only common neighbours are the two apexes of the edge's faces;
        // any other would pinch the surface (a handle or a wall would be cut through).
        self.neighbours(u, nu);
        self.neighbours(v, nv);
        let common = nu.iter().filter(|w| nv.binary_search(w).is_ok()).count();
        if common != 2 || nu.len() + nv.len() < 8 {
            return false;
        }
        for w in [u, v] {
            for f in self.live_around(w) {
                let t = self.faces[f as usize];
                if t.contains(&u) && t.contains(&v) {
                    continue;
                }
                let corner = |i: u32| self.pos[i as usize];
                let moved = |i: u32| if i == w { target } else { corner(i) };
                let n_old = (corner(t[1]) - corner(t[0])).cross(&(corner(t[2]) - corner(t[0])));
                let n_new = (moved(t[1]) - moved(t[0])).cross(&(moved(t[2]) - moved(t[0])));
                // A face of zero area (an isosurface crossing exactly at a lattice point) has no
                // orientation to keep; were it checked, its vertices could never move.
                if n_old == Vector3::zeros() {
                    continue;
                }
                // Reject turns beyond ~80° and slivers: both would fold or crease the surface.
                if n_new.dot(&n_old) <= 0.2 * n_new.norm() * n_old.norm() || n_new.norm() <= 1e-3 * n_old.norm() {
                    return false;
                }
            }
        }
        true
    }

    fn collapse(&mut self, u: u32, v: u32, target: Point3) {
        for n in 0..self.around[v as usize].len() {
            let f = self.around[v as usize][n];
            if !self.face_alive[f as usize] {
                continue;
            }
            let t = &mut self.faces[f as usize];
            if t.contains(&u) {
                self.face_alive[f as usize] = false;
                self.live_faces -= 1;
            } else {
                t.iter_mut().filter(|i| **i == v).for_each(|i| *i = u);
                self.around[u as usize].push(f);
            }
        }
        self.around[u as usize].retain(|&f| self.face_alive[f as usize]);
        self.around[v as usize].clear();
        self.alive[v as usize] = false;
        self.pos[u as usize] = target;
        let qv = self.quadric[v as usize];
        self.quadric[u as usize].add(&qv);
    }

    /// Passes over the live edges, each collapsing the cheapest. An edge's cost depends only on
    /// its two vertices, so within a pass a collapse makes stale only the edges at the vertex it
    /// moved: that vertex is locked until the next pass. A pass does at most half of the faces'
    /// worth of collapses, so that the order stays close to a global cheapest-first one. A
    /// priority queue would keep it exact, but its sifts over 10⁶ stale entries miss the cache
    /// at every level and ran 20x slower.
    fn run(&mut self, max_faces: usize) {
        let mut locked = vec![false; self.pos.len()];
        // Each face's three edge costs from the pass that last computed them (NaN: frozen). Only
        // edges at a vertex moved by the previous pass need new ones, a small share after the
        // first pass; the rest are the same numbers, so the result does not change.
        let mut cost = vec![f32::NAN; 3 * self.faces.len()];
        let mut moved = vec![true; self.pos.len()];
        while self.live_faces > max_faces {
            // Each edge of a closed, consistently wound surface runs low-to-high in exactly one
            // of its two faces; edges that do not are frozen (boundary) anyway.
            let queue: Vec<Collapse> = self
                .faces
                .iter()
                .zip(&self.face_alive)
                .enumerate()
                .filter(|(_, (_, a))| **a)
                .flat_map(|(f, (t, _))| (0..3).map(move |k| (3 * f + k, t[k], t[(k + 1) % 3])))
                .filter(|(_, u, v)| u < v)
                .filter_map(|(slot, u, v)| {
                    if moved[u as usize] || moved[v as usize] {
                        cost[slot] = self.cost(u, v);
                    }
                    (!cost[slot].is_nan()).then_some(Collapse { cost: cost[slot], u, v })
                })
                .collect();
            let budget = ((self.live_faces - max_faces).div_ceil(2)).min(self.live_faces / 4 + 1);
            // The pass takes edges below a cost quantile in mesh order, not sorted by cost: a
            // collapse touches a few kilobytes of faces and vertices, which mesh order finds in
            // cache and cost order does not (3x slower on a 300 000-face isosurface).
            let mut costs: Vec<f32> = queue.iter().map(|c| c.cost).collect();
            locked.iter_mut().for_each(|l| *l = false);
            let mut done = 0;
            let mut keep = 2 * budget;
            // The cheapest edges can all be blocked (by the link condition or folds): then the
            // quantile widens, fourfold at a time, until the pass has made progress.
            loop {
                let limit = if keep < costs.len() {
                    *costs.select_nth_unstable_by(keep, f32::total_cmp).1
                } else {
                    f32::INFINITY
                };
                done += self.sweep(&queue, limit, budget - done, max_faces, &mut locked);
                if done > 0 || limit == f32::INFINITY {
                    break;
                }
                keep *= 4;
            }
            if done == 0 {
                break;
            }
            std::mem::swap(&mut moved, &mut locked);
        }
    }

    /// Collapses up to `budget` edges of `queue` costing at most `limit`, in queue order, each
    /// if it is still valid and touches no vertex moved in this pass; returns how many.
    fn sweep(&mut self, queue: &[Collapse], limit: f32, budget: usize, max_faces: usize, locked: &mut [bool]) -> usize {
        let mut done = 0;
        for c in queue {
            if done == budget || self.live_faces <= max_faces {
                break;
            }
            let (u, v) = (c.u, c.v);
            if c.cost > limit
                || locked[u as usize]
                || locked[v as usize]
                || !self.alive[u as usize]
                || !self.alive[v as usize]
            {
                continue;
            }
            let target = self.target(u, v).1;
            if self.can_collapse(u, v, target) {
                self.collapse(u, v, target);
                locked[u as usize] = true;
                done += 1;
            }
        }
        done
    }

    /// The live faces over the live vertices, renumbered in order of first use.
    fn finish(self) -> TriMesh {
        let mut index = vec![u32::MAX; self.pos.len()];
        let mut vertices = Vec::new();
        let mut triangles = Vec::with_capacity(self.live_faces);
        for (t, _) in self.faces.iter().zip(&self.face_alive).filter(|(_, a)| **a) {
            triangles.push(t.map(|v| {
                if index[v as usize] == u32::MAX {
                    index[v as usize] = vertices.len() as u32;
                    vertices.push(self.pos[v as usize]);
                }
                index[v as usize]
            }));
        }
        TriMesh { vertices, triangles }
    }
}

/// `mesh` with at most `max_faces` triangles where the surface allows, by quadric edge collapse.
///
/// Topology is kept: a closed mesh stays closed with the same genus, open boundaries and
/// non-manifold edges stay where they are, and no face is folded over. A collapse that would
/// break one of these is skipped, so a mesh can end above `max_faces`. A mesh already at or
/// below `max_faces` is returned unchanged. Deterministic.
pub fn simplify(mesh: &TriMesh, max_faces: usize) -> TriMesh {
    if mesh.triangles.len() <= max_faces {
        return mesh.clone();
    }
    let mut d = Decimator::new(mesh);
    d.run(max_faces);
    d.finish()
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::mesh::sample_surface;

    /// A UV sphere of radius `r` with `n` rings: closed, genus 0, `2 n (2n - 1)`-ish faces.
    fn sphere(r: Real, n: usize) -> TriMesh {
        let mut vertices = vec![Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r)];
        let m = 2 * n;
        for i in 1..n {
            let th = std::f64::consts::PI * i as Real / n as Real;
            for j in 0..m {
                let ph = std::f64::consts::TAU * j as Real / m as Real;
                vertices.push(Point3::new(r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()));
            }
        }
        let ring = |i: usize, j: usize| (2 + (i - 1) * m + j % m) as u32;
        let mut triangles = Vec::new();
        for j in 0..m {
            triangles.push([0, ring(1, j), ring(1, j + 1)]);
            triangles.push([1, ring(n - 1, j + 1), ring(n - 1, j)]);
        }
        for i in 1..n - 1 {
            for j in 0..m {
                triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        TriMesh { vertices, triangles }
    }

    #[test]
    fn a_dense_sphere_stays_a_closed_sphere() {
        let s = sphere(0.05, 80);
        let out = simplify(&s, 2000);
        assert!(out.triangles.len() <= 2000 && out.triangles.len() > 1500, "{}", out.triangles.len());
        let t = out.topology();
        assert!(t.is_watertight() && t.euler_characteristic == 2, "{t:?}");
        assert!((out.volume() / s.volume() - 1.0).abs() < 0.01, "{} vs {}", out.volume(), s.volume());
        let (pts, _) = sample_surface(&out, 2000, 1);
        let worst = pts.iter().map(|p| (p.coords.norm() - 0.05).abs()).fold(0.0, Real::max);
        assert!(worst < 0.0005, "surface off the sphere by {worst} m");
        assert_eq!(out, simplify(&s, 2000), "not deterministic");
    }

    #[test]
    fn a_thin_shell_keeps_both_walls() {
        // Two nested spheres 2 mm apart, the inner one turned inward: a hollow ball, like a
        // bowl's wall; simplification must not join the walls.
        let outer = sphere(0.05, 60);
        let mut inner = sphere(0.048, 60);
        inner.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let mut shell = outer.clone();
        shell.append(&inner);
        let out = simplify(&shell, 1500);
        let t = out.topology();
        assert!(t.is_watertight(), "{t:?}");
        assert_eq!(out.components().len(), 2);
        assert!((out.volume() / shell.volume() - 1.0).abs() < 0.05, "{} vs {}", out.volume(), shell.volume());
    }

    #[test]
    fn open_boundaries_stay_and_small_meshes_are_untouched() {
        let cube = TriMesh::cuboid(Vector3::new(0.1, 0.1, 0.1));
        assert_eq!(simplify(&cube, 12), cube);
        let mut open = sphere(0.05, 40);
        let cut = open.triangles.len() / 2;
        open.triangles.truncate(cut);
        let before = open.topology().boundary_edges;
        let out = simplify(&open, 300);
        assert!(out.triangles.len() < cut);
        assert_eq!(out.topology().boundary_edges, before);
    }
}
