use rand::Rng;
use serde::{Deserialize, Serialize};

use super::Build;
use crate::math::Real;
use crate::mesh::TriMesh;
use crate::objects::revolve::{revolve, revolve_parts};

/// A closed can: a cylinder with bevelled rims, like a drinks or food can.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CanShape {
    /// Outer radius, m (range 0.025-0.05: 5-10 cm across).
    pub radius: Real,
    /// Height, m (range 0.07-0.15).
    pub height: Real,
    /// Bevel at the top and bottom rims, m (range 0-0.006).
    pub bevel: Real,
}

/// Angular resolution of revolved cans.
const SEGMENTS: usize = 40;

impl CanShape {
    /// Samples the ranges of real household cans.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let radius = rng.random_range(0.025..0.05);
        let height = rng.random_range(0.07..0.15);
        let bevel = rng.random_range(0.002..0.006f64).min(radius * 0.15);
        CanShape { radius, height, bevel }
    }

    fn profile(&self) -> Vec<(Real, Real)> {
        let (r, h, b) = (self.radius, self.height, self.bevel);
        vec![(0.0, 0.0), (r - b, 0.0), (r, b), (r, h - b), (r - b, h), (0.0, h)]
    }
}

impl Build for CanShape {
    fn build(&self) -> (TriMesh, Vec<TriMesh>) {
        let profile = self.profile();
        let mesh = revolve(&profile, SEGMENTS);
        let outline: Vec<(Real, Real)> = profile[1..profile.len() - 1].to_vec();
        let parts = revolve_parts(&outline, SEGMENTS, 1e-3);
        (mesh, parts)
    }
}
