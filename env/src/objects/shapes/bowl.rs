use rand::Rng;
use serde::{Deserialize, Serialize};

use super::Build;
use crate::math::{Point3, Real};
use crate::mesh::TriMesh;
use crate::objects::revolve::{Profile, convex_hull, revolve, rim_pairs, rim_profile, ring_point, wall_parts};

/// A thin-walled bowl: a half-ellipsoidal shell of constant thickness on a foot ring, with the
/// bottom centre recessed inside the foot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BowlShape {
    /// Outer radius at the rim, m (range 0.05-0.11: 10-22 cm across).
    pub radius: Real,
    /// Overall height, m (range 0.55-0.9 × `radius`).
    pub height: Real,
    /// Wall thickness, m (range 0.0025-0.006; larger bowls have thicker walls).
    pub wall: Real,
    /// Outer radius of the foot ring, m (range 0.35-0.55 × `radius`).
    pub foot_radius: Real,
    /// Radial width of the foot ring, m (range 0.003-0.006).
    pub foot_width: Real,
    /// Depth of the recess under the bottom centre, m (range 0.002-0.008, at most 0.3 × `height` − `wall`).
    pub foot_height: Real,
    /// Whether the rim is a rounded half circle or flat.
    pub rounded_rim: bool,
}

/// Angular resolution of revolved bowls.
const SEGMENTS: usize = 40;
/// Profile samples along the shell from the bottom centre to the rim.
const SHELL_STEPS: usize = 8;
/// Segments of a rounded rim's half circle.
const RIM_STEPS: usize = 6;
/// Relative hull overshoot allowed per convex piece: a thin shell needs one piece per facet of
/// its inner face where the chords cut deeper, so this trades piece count against accuracy.
const PART_TOLERANCE: Real = 0.06;

impl BowlShape {
    /// Samples the ranges of real household bowls.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let radius = rng.random_range(0.05..0.11);
        let height = radius * rng.random_range(0.55..0.9);
        // Large bowls are thicker, like real ones; it also keeps their convex pieces few.
        let wall = rng.random_range(0.0025..0.004) + (radius - 0.05) / 0.06 * 0.002;
        let foot_height = rng.random_range(0.002..0.008f64).min(0.3 * height - wall);
        BowlShape {
            radius,
            height,
            wall,
            foot_radius: radius * rng.random_range(0.35..0.55),
            foot_width: rng.random_range(0.003..0.006),
            foot_height,
            rounded_rim: rng.random_bool(0.5),
        }
    }

    /// Volume the collision pieces add to the mesh, m³: the recess inside the foot ring, below
    /// its top, is solid in them (a 40-gon prism, as the ring is revolved).
    pub fn filled_recess_volume(&self) -> Real {
        let r = self.foot_radius - self.foot_width;
        0.5 * SEGMENTS as Real * r * r * (std::f64::consts::TAU / SEGMENTS as Real).sin() * self.foot_height
    }

    /// Height of the inner bottom centre above the table, m.
    pub fn inner_bottom(&self) -> Real {
        self.foot_height + self.wall
    }

    /// Height where the walls end and the rim begins, m.
    fn rim_base(&self) -> Real {
        if self.rounded_rim { self.height - self.wall / 2.0 } else { self.height }
    }

    /// The outer and inner shell points at ellipse angle `theta` (0 at the bottom centre, π/2 at
    /// the rim): the mid-surface is a quarter ellipse, offset by half the wall along its normal.
    fn shell(&self, theta: Real) -> ((Real, Real), (Real, Real)) {
        let half = self.wall / 2.0;
        let z_mid_bottom = self.foot_height + half;
        let (a, b) = (self.radius - half, self.rim_base() - z_mid_bottom);
        let (s, c) = theta.sin_cos();
        let (r, z) = (a * s, self.rim_base() - b * c);
        let (nr, nz) = (s / a, -c / b);
        let norm = (nr * nr + nz * nz).sqrt();
        let (nr, nz) = (nr / norm * half, nz / norm * half);
        ((r + nr, z + nz), (r - nr, z - nz))
    }

    /// The ellipse angle where the outer shell reaches radius `r` (the outer radius grows with the angle).
    fn angle_at_radius(&self, r: Real) -> Real {
        let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
        for _ in 0..60 {
            let mid = (lo + hi) / 2.0;
            if self.shell(mid).0.0 < r { lo = mid } else { hi = mid }
        }
        (lo + hi) / 2.0
    }

    /// Sample angles along the shell, including the two where the foot ring meets it and none
    /// between them (that stretch of the underside is inside the foot).
    fn angles(&self) -> (Vec<Real>, usize) {
        let inner_foot = self.angle_at_radius(self.foot_radius - self.foot_width);
        let outer_foot = self.angle_at_radius(self.foot_radius);
        let step = std::f64::consts::FRAC_PI_2 / SHELL_STEPS as Real;
        let mut angles: Vec<Real> = (0..=SHELL_STEPS)
            .map(|k| k as Real * step)
            .filter(|&t| t == 0.0 || t < inner_foot - 0.3 * step || t > outer_foot + 0.3 * step)
            .collect();
        angles.extend([inner_foot, outer_foot]);
        angles.sort_by(|a, b| a.total_cmp(b));
        let foot = angles.iter().position(|&t| t == inner_foot).expect("inserted above");
        (angles, foot)
    }
}

impl Build for BowlShape {
    fn build(&self) -> (TriMesh, Vec<TriMesh>) {
        let (angles, foot) = self.angles();
        let (outer, inner): (Profile, Profile) = angles.iter().map(|&t| self.shell(t)).unzip();
        let rim_steps = if self.rounded_rim { RIM_STEPS } else { 1 };
        let rim = rim_profile(self.radius, self.wall, self.rim_base(), rim_steps);
        let (rf, rw) = (self.foot_radius, self.foot_width);

        // One closed profile: underside out to the foot, down and around the foot ring, the
        // outer shell up to the rim, over the rim, and the inner shell back down to the axis.
        let mut profile: Vec<(Real, Real)> = outer[..=foot].to_vec();
        profile.extend([(rf - rw, 0.0), (rf, 0.0)]);
        profile.extend_from_slice(&outer[foot + 1..]);
        profile.extend_from_slice(&rim[1..rim.len() - 1]);
        profile.extend(inner.iter().rev());
        let mesh = revolve(&profile, SEGMENTS);

        let (rim_outer, rim_inner) = rim_pairs(&rim);
        let shell_outer: Vec<(Real, Real)> = outer.iter().copied().chain(rim_outer).collect();
        let shell_inner: Vec<(Real, Real)> = inner.iter().copied().chain(rim_inner).collect();
        let mut parts = wall_parts(&shell_outer, &shell_inner, SEGMENTS, PART_TOLERANCE);
        // Up to the recess's top the foot ring and the recess it encloses are one solid disc:
        // the recess faces only the table, and a ring would stand on it as 40 thin sectors (40
        // contact manifolds each step a bowl is held). Above the disc the ring goes on as
        // sectors up to the shell.
        let disc: Vec<Point3> = (0..SEGMENTS)
            .flat_map(|j| [ring_point(rf, 0.0, j, SEGMENTS), ring_point(rf, self.foot_height, j, SEGMENTS)])
            .collect();
        parts.push(convex_hull(&disc));
        parts.extend(wall_parts(
            &[(rf, self.foot_height), outer[foot + 1]],
            &[(rf - rw, self.foot_height), outer[foot]],
            SEGMENTS,
            PART_TOLERANCE,
        ));
        (mesh, parts)
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn shell_has_constant_thickness_and_meets_the_rim() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..100 {
            let b = BowlShape::sample(&mut rng);
            for k in 0..=20 {
                let ((ro, zo), (ri, zi)) = b.shell(std::f64::consts::FRAC_PI_2 * k as Real / 20.0);
                let t = ((ro - ri).powi(2) + (zo - zi).powi(2)).sqrt();
                assert!((t - b.wall).abs() < 1e-12, "case {case} step {k}: thickness {t} vs {}", b.wall);
            }
            let ((ro, zo), (ri, _)) = b.shell(std::f64::consts::FRAC_PI_2);
            assert!((ro - b.radius).abs() < 1e-12 && (zo - b.rim_base()).abs() < 1e-12, "case {case}");
            assert!((ri - (b.radius - b.wall)).abs() < 1e-12, "case {case}");
            assert!(b.height - b.inner_bottom() >= 0.5 * b.height, "case {case}: too shallow {b:?}");
        }
    }

    #[test]
    fn foot_angles_bracket_the_foot_ring() {
        let b = BowlShape::sample(&mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
        let (angles, foot) = b.angles();
        assert_eq!(angles[0], 0.0);
        assert!((b.shell(angles[foot]).0.0 - (b.foot_radius - b.foot_width)).abs() < 1e-9);
        assert!((b.shell(angles[foot + 1]).0.0 - b.foot_radius).abs() < 1e-9);
    }
}
