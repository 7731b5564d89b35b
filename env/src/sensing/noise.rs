//! Depth noise models, their knobs, and the seeded random streams they draw from.
//!
//! Every draw comes from a ChaCha8 stream keyed by (seed, purpose, row), so a row's noise does
//! not depend on which thread renders it or in what order: the output is the same bytes at any
//! rayon thread count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{GammaParams, KinectParams, SensingError};

/// Which depth noise to add to rendered depth.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NoiseModel {
    /// Perfect depth.
    #[default]
    None,
    /// SimKinect: pixel jitter, 1/8-pixel disparity quantization, dot-pattern filter with holes,
    /// Barron–Malik axial noise.
    Kinect(KinectParams),
    /// GIGA's "dex" noise: one Gamma multiplier per image plus smooth Gaussian noise.
    Gamma(GammaParams),
}

/// Adds `model`'s noise to one `width × height` depth image (m, 0 = no hit) at strength `level`
/// (0 = none, 1 = the reference model; range 0 to 10). Level 0 or [`NoiseModel::None`] returns
/// the input unchanged. Non-finite or negative depth is treated as no hit (0).
pub fn apply_noise(
    depth: &[f32],
    width: usize,
    height: usize,
    model: &NoiseModel,
    level: f64,
    seed: u64,
) -> Result<Vec<f32>, SensingError> {
    if depth.len() != width * height {
        return Err(SensingError::Shape { what: "depth image".into(), expected: width * height, got: depth.len() });
    }
    if !(0.0..=10.0).contains(&level) {
        return Err(SensingError::parameter("noise.level", level, "must be in [0, 10]"));
    }
    if level == 0.0 || matches!(model, NoiseModel::None) {
        return Ok(depth.to_vec());
    }
    let clean: Vec<f32> = depth.iter().map(|&z| if z.is_finite() && z > 0.0 { z } else { 0.0 }).collect();
    match model {
        NoiseModel::None => unreachable!("handled above"),
        NoiseModel::Kinect(p) => p.apply(&clean, width, height, level, seed),
        NoiseModel::Gamma(p) => p.apply(&clean, width, height, level, seed),
    }
}

/// Purposes of random streams, so that two steps never share draws.
#[derive(Clone, Copy)]
pub(crate) enum Stream {
    KinectShift = 1,
    KinectAxial = 2,
    GammaImage = 3,
}

/// The random stream of (`seed`, `purpose`, `row`).
pub(crate) fn stream_rng(seed: u64, purpose: Stream, row: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((purpose as u64) << 48) | row as u64);
    rng
}

/// A standard normal draw (Box–Muller, one of the pair; simple and exact enough for noise).
pub(crate) fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A Gamma(shape, scale) draw, shape ≥ 1 (Marsaglia–Tsang squeeze method).
pub(crate) fn gamma(rng: &mut impl Rng, shape: f64, scale: f64) -> f64 {
    let d = shape - 1.0 / 3.0;
    let c = 1.0 / (9.0 * d).sqrt();
    loop {
        let x = standard_normal(rng);
        let v = (1.0 + c * x).powi(3);
        if v <= 0.0 {
            continue;
        }
        let u = 1.0 - rng.random::<f64>();
        if u.ln() < 0.5 * x * x + d - d * v + d * v.ln() {
            return d * v * scale;
        }
    }
}

/// A per-view seed derived from an observation seed (splitmix64), so views get unrelated noise.
pub fn view_seed(seed: u64, view: usize) -> u64 {
    crate::seed::splitmix64(
        seed ^ (view as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0x6A09_E667_F3BC_C909),
    )
}

impl NoiseModel {
    /// The names [`std::str::FromStr`] accepts.
    pub const NAMES: [&'static str; 3] = ["none", "kinect", "gamma"];

    /// The model's name, as [`std::str::FromStr`] reads it.
    pub fn name(&self) -> &'static str {
        match self {
            NoiseModel::None => "none",
            NoiseModel::Kinect(_) => "kinect",
            NoiseModel::Gamma(_) => "gamma",
        }
    }
}

/// A model by name, with its reference parameters: `none`, `kinect` (SimKinect) or `gamma` (GIGA).
impl std::str::FromStr for NoiseModel {
    type Err = SensingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(NoiseModel::None),
            "kinect" => Ok(NoiseModel::Kinect(KinectParams::default())),
            "gamma" => Ok(NoiseModel::Gamma(GammaParams::default())),
            other => Err(SensingError::parameter("noise", format!("{other:?}"), "expected none, kinect or gamma")),
        }
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn samplers_have_the_right_moments() {
        let mut rng = stream_rng(7, Stream::GammaImage, 0);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01, "normal mean {mean} var {var}");
        let gs: Vec<f64> = (0..50_000).map(|_| gamma(&mut rng, 1000.0, 0.001)).collect();
        let m = gs.iter().sum::<f64>() / gs.len() as f64;
        let sd = (gs.iter().map(|g| (g - m).powi(2)).sum::<f64>() / gs.len() as f64).sqrt();
        assert!((m - 1.0).abs() < 1e-3 && (sd - 0.0316).abs() < 1e-3, "gamma mean {m} sd {sd}");
    }
}
