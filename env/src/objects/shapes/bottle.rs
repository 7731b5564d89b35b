use rand::Rng;
use serde::{Deserialize, Serialize};

use super::Build;
use crate::math::Real;
use crate::mesh::TriMesh;
use crate::objects::revolve::{revolve, revolve_parts};

/// A capped bottle: a cylindrical body, a curved shoulder, a neck and a cap whose lip overhangs
/// the neck, from slender wine bottles to squat jars.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BottleShape {
    /// Overall height including the cap, m (range 0.15-0.30).
    pub height: Real,
    /// Radius of the body, m (range 0.03-0.05).
    pub body_radius: Real,
    /// Height of the cylindrical body, m (about half to four fifths of the height below the cap).
    pub body_height: Real,
    /// Height of the shoulder between body and neck, m (range 0.10-0.22 of the height below the cap).
    pub shoulder_height: Real,
    /// Shape of the shoulder: 0 an S-curve like a wine bottle, 1 a dome (range 0-1).
    pub shoulder_roundness: Real,
    /// Radius of the neck, m (range 0.011-0.017).
    pub neck_radius: Real,
    /// Height of the cap, m (range 0.012-0.024).
    pub cap_height: Real,
    /// How far the cap's lip overhangs the neck, m (range 0.0015-0.003).
    pub cap_overhang: Real,
    /// Bevel at the base rim, m (range 0.002-0.006).
    pub bevel: Real,
}

/// Angular resolution of revolved bottles.
const SEGMENTS: usize = 40;
/// Profile points along the shoulder curve.
const SHOULDER_STEPS: usize = 8;
/// Bevel of the cap's top edge, m.
const CAP_BEVEL: Real = 0.001;

impl BottleShape {
    /// Samples the ranges of real household bottles.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let height = rng.random_range(0.15..0.30);
        let cap_height = rng.random_range(0.012..0.024);
        let below_cap = height - cap_height;
        let shoulder_height = below_cap * rng.random_range(0.10..0.22);
        let neck_height = below_cap * rng.random_range(0.10..0.28);
        BottleShape {
            height,
            body_radius: rng.random_range(0.03..0.05),
            body_height: below_cap - shoulder_height - neck_height,
            shoulder_height,
            shoulder_roundness: rng.random_range(0.0..1.0),
            neck_radius: rng.random_range(0.011..0.017),
            cap_height,
            cap_overhang: rng.random_range(0.0015..0.003),
            bevel: rng.random_range(0.002..0.006),
        }
    }

    /// Outer silhouette from the base to the top of the neck, `(r, z)` with increasing z.
    fn lower_outline(&self) -> Vec<(Real, Real)> {
        let (r, rn, b) = (self.body_radius, self.neck_radius, self.bevel);
        let mut outline = vec![(r - b, 0.0), (r, b), (r, self.body_height)];
        for k in 1..=SHOULDER_STEPS {
            let t = k as Real / SHOULDER_STEPS as Real;
            let s_curve = (1.0 + (std::f64::consts::PI * t).cos()) / 2.0;
            let dome = (1.0 - t * t).max(0.0).sqrt();
            let blend = (1.0 - self.shoulder_roundness) * s_curve + self.shoulder_roundness * dome;
            outline.push((rn + (r - rn) * blend, self.body_height + t * self.shoulder_height));
        }
        outline.push((rn, self.height - self.cap_height));
        outline
    }

    /// Outer silhouette of the cap, `(r, z)` with increasing z.
    fn cap_outline(&self) -> Vec<(Real, Real)> {
        let rc = self.neck_radius + self.cap_overhang;
        vec![(rc, self.height - self.cap_height), (rc, self.height - CAP_BEVEL), (rc - CAP_BEVEL, self.height)]
    }
}

impl Build for BottleShape {
    fn build(&self) -> (TriMesh, Vec<TriMesh>) {
        let (lower, cap) = (self.lower_outline(), self.cap_outline());
        let profile: Vec<(Real, Real)> = [(0.0, 0.0)]
            .into_iter()
            .chain(lower.iter().copied())
            .chain(cap.iter().copied())
            .chain([(0.0, self.height)])
            .collect();
        let mesh = revolve(&profile, SEGMENTS);
        // The lip is a step in r(z), so neck and cap are decomposed on their own.
        let mut parts = revolve_parts(&lower, SEGMENTS, 1e-3);
        parts.extend(revolve_parts(&cap, SEGMENTS, 1e-3));
        (mesh, parts)
    }
}

#[cfg(test)]
mod test {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn outline_rises_and_narrows_to_a_lipped_cap() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..200 {
            let b = BottleShape::sample(&mut rng);
            let lower = b.lower_outline();
            assert!(lower.windows(2).all(|w| w[1].1 > w[0].1), "case {case}: z not increasing {lower:?}");
            assert!(lower[2..].windows(2).all(|w| w[1].0 <= w[0].0 + 1e-12), "case {case}: radius grows {lower:?}");
            let neck_height = b.height - b.cap_height - b.body_height - b.shoulder_height;
            assert!(neck_height > 0.01 && b.body_height > 0.05, "case {case}: {b:?}");
            assert!(b.cap_outline()[0].0 >= b.neck_radius + 0.0015, "case {case}: no lip");
        }
    }

    #[test]
    fn parts_match_the_volume_and_split_at_the_neck() {
        let b = BottleShape::sample(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        let (mesh, parts) = b.build();
        let sum: Real = parts.iter().map(|p| p.volume()).sum();
        assert!((sum / mesh.volume() - 1.0).abs() < 0.01, "{sum} vs {}", mesh.volume());
        assert!(parts.len() >= 3, "body, neck and cap at least: {}", parts.len());
    }
}
