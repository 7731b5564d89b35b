use rand::Rng;
use serde::{Deserialize, Serialize};

use super::Build;
use crate::math::{Point3, Real, Vector3};
use crate::mesh::TriMesh;
use crate::objects::revolve::{convex_hull, revolve, revolve_index, rim_pairs, rim_profile, ring_point, wall_parts};
use crate::objects::tube::{loft, tube_parts};

/// A mug: a hollow cylindrical body with a rounded rim and a D-shaped handle on the +x side.
///
/// The handle is a tube that leaves the wall perpendicularly through two rectangular windows cut
/// out of the outer wall, so body and handle are one closed surface of genus 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MugShape {
    /// Outer radius of the body, m (range 0.035-0.05).
    pub radius: Real,
    /// Overall height, m (range 0.08-0.12).
    pub height: Real,
    /// Wall thickness, m (range 0.003-0.006).
    pub wall: Real,
    /// Bottom thickness, m (range 0.005-0.008).
    pub bottom: Real,
    /// Height of the middle of the handle's hole, m (within the body, see `sample`).
    pub handle_centre: Real,
    /// Half the vertical gap between the handle's arms at the wall, m (range 0.016-0.024).
    pub handle_half_gap: Real,
    /// Length of the handle's straight arms before they bend, m (range 0.004-0.012).
    pub handle_arm: Real,
    /// Horizontal half axis of the inner side of the bend, m (enough for a 2 cm finger, see `sample`).
    pub handle_reach: Real,
    /// Thickness of the handle across its path, m (range 0.008-0.012).
    pub handle_thickness: Real,
}

/// Angular resolution of the body; the handle window spans `WINDOW_COLUMNS` of these.
const SEGMENTS: usize = 64;
/// Columns of the outer-wall grid cut out for each end of the handle (even, centred on +x).
const WINDOW_COLUMNS: usize = 4;
/// Segments of the rim's half circle.
const RIM_STEPS: usize = 6;
/// Rings along the handle's bend.
const BEND_STEPS: usize = 12;
/// How far the first handle ring stands off the wall, m.
const STANDOFF: Real = 0.002;
/// Bevel at the base rim, m.
const BEVEL: Real = 0.002;
/// Finger that must fit through the handle: width (horizontal) and height (vertical), m.
const FINGER: (Real, Real) = (0.02, 0.025);
/// Relative hull overshoot allowed per convex piece.
const PART_TOLERANCE: Real = 0.04;

impl MugShape {
    /// Samples the ranges of real household mugs, with a handle a finger fits through.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let radius = rng.random_range(0.035..0.05);
        let height = rng.random_range(0.08..0.12);
        let wall = rng.random_range(0.003..0.006);
        let bottom = rng.random_range(0.005..0.008);
        let thickness = rng.random_range(0.008..0.012);
        // The handle's windows stay clear of the base bevel and of the rim.
        let (lowest, highest) = (BEVEL + 0.006, height - wall / 2.0 - 0.005);
        let half_gap = rng.random_range(0.016..0.024f64).min((highest - lowest) / 2.0 - thickness);
        let arm = rng.random_range(0.004..0.012);
        // The finger box [0, w] × [-h/2, h/2] from the wall must lie inside the inner ellipse.
        let fill = (FINGER.1 / 2.0 / half_gap).powi(2);
        let reach = (FINGER.0 - arm) / (1.0 - fill).sqrt() * 1.15 + rng.random_range(0.0..0.005);
        let span = highest - lowest - 2.0 * (half_gap + thickness);
        let handle_centre = lowest + half_gap + thickness + span * rng.random_range(0.2..0.8);
        MugShape {
            radius,
            height,
            wall,
            bottom,
            handle_centre,
            handle_half_gap: half_gap,
            handle_arm: arm,
            handle_reach: reach,
            handle_thickness: thickness,
        }
    }

    /// Height where the walls end and the rounded rim begins, m.
    fn rim_base(&self) -> Real {
        self.height - self.wall / 2.0
    }

    /// Heights of the handle's path where it leaves (top) and re-enters (bottom) the wall, m.
    fn attachment_heights(&self) -> (Real, Real) {
        let a = self.handle_half_gap + self.handle_thickness / 2.0;
        (self.handle_centre + a, self.handle_centre - a)
    }

    /// The handle's path from the top attachment to the bottom one in the xz plane, as
    /// `(position, unit tangent)`, excluding the two ends on the wall.
    fn handle_path(&self) -> Vec<(Point3, Vector3)> {
        let half = self.handle_thickness / 2.0;
        let (e, a) = (self.handle_reach + half, self.handle_half_gap + half);
        let x0 = self.radius + self.handle_arm;
        let (top, bottom) = self.attachment_heights();
        let mut path = vec![(Point3::new(self.radius + STANDOFF, 0.0, top), Vector3::x())];
        for k in 0..=BEND_STEPS {
            let phi = std::f64::consts::FRAC_PI_2 - std::f64::consts::PI * k as Real / BEND_STEPS as Real;
            let (s, c) = phi.sin_cos();
            let p = Point3::new(x0 + e * c, 0.0, self.handle_centre + a * s);
            path.push((p, Vector3::new(e * s, 0.0, -a * c).normalize()));
        }
        path.push((Point3::new(self.radius + STANDOFF, 0.0, bottom), -Vector3::x()));
        path
    }

    /// The window's boundary in cross-section coordinates `(u, v)`: u along y, v across the path
    /// (up at the top attachment). Lower row left to right, then upper row right to left.
    fn window_uv(&self) -> Vec<(Real, Real)> {
        let half = (WINDOW_COLUMNS / 2) as i64;
        let u = |c: i64| self.radius * (std::f64::consts::TAU * c as Real / SEGMENTS as Real).sin();
        let v = self.handle_thickness / 2.0;
        (-half..=half).map(|c| (u(c), -v)).chain((-half..=half).rev().map(|c| (u(c), v))).collect()
    }

    /// The outer profile z rows of the two windows: (bottom lower, bottom upper, top lower, top upper).
    fn window_rows(&self) -> [Real; 4] {
        let (top, bottom) = self.attachment_heights();
        let v = self.handle_thickness / 2.0;
        [bottom - v, bottom + v, top - v, top + v]
    }
}

impl Build for MugShape {
    fn build(&self) -> (TriMesh, Vec<TriMesh>) {
        let (r, t) = (self.radius, self.wall);
        let rim = rim_profile(r, t, self.rim_base(), RIM_STEPS);
        let rows = self.window_rows();
        // Profile indices 3..=6 are the window rows, so window edges fall on grid lines.
        let mut profile = vec![(0.0, 0.0), (r - BEVEL, 0.0), (r, BEVEL)];
        profile.extend(rows.iter().map(|&z| (r, z)));
        profile.extend_from_slice(&rim);
        profile.extend([(r - t, self.bottom), (0.0, self.bottom)]);
        let mut mesh = revolve(&profile, SEGMENTS);

        let half = (WINDOW_COLUMNS / 2) as i64;
        let column = |c: i64| (c + SEGMENTS as i64) as usize % SEGMENTS;
        let window_loop = |lower: usize, upper: usize| -> Vec<u32> {
            let lo = (-half..=half).map(|c| revolve_index(lower, column(c), SEGMENTS));
            lo.chain((-half..=half).rev().map(|c| revolve_index(upper, column(c), SEGMENTS))).collect()
        };
        // At the bottom attachment the path runs back towards the wall, so its "up" (v) is down.
        let (top_loop, bottom_loop) = (window_loop(5, 6), window_loop(4, 3));
        for window in [&top_loop, &bottom_loop] {
            mesh.triangles.retain(|tri| !tri.iter().all(|v| window.contains(v)));
        }

        let uv = self.window_uv();
        let (wu, wv) = (uv[WINDOW_COLUMNS].0, self.handle_thickness / 2.0);
        let mut rings: Vec<Vec<u32>> = vec![top_loop.clone()];
        let mut ring_points: Vec<Vec<Point3>> = vec![top_loop.iter().map(|&i| mesh.vertices[i as usize]).collect()];
        for (p, tangent) in self.handle_path() {
            let normal = Vector3::new(-tangent.z, 0.0, tangent.x);
            let points: Vec<Point3> = uv
                .iter()
                .map(|&(u, v)| {
                    // Halfway between the window's rectangle and the ellipse through its corners' directions.
                    let (nu, nv) = (u / wu, v / wv);
                    let norm = (nu * nu + nv * nv).sqrt();
                    let (eu, ev) = (nu / norm * wu, nv / norm * wv);
                    p + Vector3::y() * (u + eu) / 2.0 + normal * (v + ev) / 2.0
                })
                .collect();
            let base = mesh.vertices.len() as u32;
            rings.push((base..base + points.len() as u32).collect());
            mesh.vertices.extend_from_slice(&points);
            ring_points.push(points);
        }
        rings.push(bottom_loop.clone());
        ring_points.push(bottom_loop.iter().map(|&i| mesh.vertices[i as usize]).collect());
        // The tube must cross each shared loop edge against the body's direction.
        let body_runs_forward =
            mesh.triangles.iter().any(|tri| (0..3).any(|k| tri[k] == top_loop[0] && tri[(k + 1) % 3] == top_loop[1]));
        mesh.triangles.extend(loft(&rings, body_runs_forward));

        let (rim_outer, rim_inner) = rim_pairs(&rim);
        // Below the inner bottom the mug is solid: the bevelled base and the foot of the wall
        // are one convex piece, so a mug stands on the table with one contact manifold, not
        // one per wall sector (33 of them cost a held mug twice a can's simulation time).
        let outer: Vec<(Real, Real)> = [(r, self.bottom), (r, self.rim_base())].into_iter().chain(rim_outer).collect();
        let inner: Vec<(Real, Real)> =
            [(r - t, self.bottom), (r - t, self.rim_base())].into_iter().chain(rim_inner).collect();
        let mut parts = wall_parts(&outer, &inner, SEGMENTS, PART_TOLERANCE);
        let base: Vec<Point3> = (0..SEGMENTS)
            .flat_map(|j| {
                [(r - BEVEL, 0.0), (r, BEVEL), (r, self.bottom)].map(|(rr, z)| ring_point(rr, z, j, SEGMENTS))
            })
            .collect();
        parts.push(convex_hull(&base));
        parts.extend(tube_parts(&ring_points, PART_TOLERANCE));
        (mesh, parts)
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn handle_fits_in_the_body_and_leaves_the_wall_perpendicularly() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        for case in 0..200 {
            let m = MugShape::sample(&mut rng);
            let rows = m.window_rows();
            assert!(rows[0] > BEVEL + 0.004 && rows[3] < m.rim_base() - 0.004, "case {case}: rows {rows:?} {m:?}");
            assert!(rows[2] - rows[1] >= FINGER.1, "case {case}: vertical gap {}", rows[2] - rows[1]);
            let path = m.handle_path();
            let (first, last) = (path[0].1, path[path.len() - 1].1);
            assert!((first - Vector3::x()).norm() < 1e-12 && (last + Vector3::x()).norm() < 1e-12, "case {case}");
        }
    }
}
