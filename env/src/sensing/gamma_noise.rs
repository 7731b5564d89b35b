//! GIGA's "dex" depth noise: a Gamma multiplier per image plus smooth additive Gaussian noise.

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::SensingError;
use super::noise::{Stream, gamma, standard_normal, stream_rng};

/// Knobs of the dex model; the defaults are GIGA's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GammaParams {
    /// Shape k of the Gamma multiplier (default 1000, ≥ 1).
    pub shape: f64,
    /// Scale θ of the Gamma multiplier (default 0.001; mean kθ = 1).
    pub scale: f64,
    /// Standard deviation of the additive noise at level 1, m (default 0.005).
    pub sigma: f64,
    /// Down-sampling of the additive noise grid: one sample per `grid_scale` pixels (default 4).
    pub grid_scale: usize,
    /// Probability that an image gets the additive noise at all (default 0.5, range 0-1).
    pub rate: f64,
}

impl Default for GammaParams {
    fn default() -> Self {
        GammaParams { shape: 1000.0, scale: 0.001, sigma: 0.005, grid_scale: 4, rate: 0.5 }
    }
}

impl GammaParams {
    /// Checks every knob against its range.
    pub(crate) fn validate(&self) -> Result<(), SensingError> {
        if !(self.shape.is_finite() && self.shape >= 1.0) {
            return Err(SensingError::parameter("gamma.shape", self.shape, "must be finite and ≥ 1"));
        }
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(SensingError::parameter("gamma.scale", self.scale, "must be finite and > 0"));
        }
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(SensingError::parameter("gamma.sigma", self.sigma, "must be finite and ≥ 0"));
        }
        if self.grid_scale == 0 {
            return Err(SensingError::parameter("gamma.grid_scale", self.grid_scale, "must be ≥ 1"));
        }
        if !(0.0..=1.0).contains(&self.rate) {
            return Err(SensingError::parameter("gamma.rate", self.rate, "must be in [0, 1]"));
        }
        Ok(())
    }

    /// The model on clean depth. `level` scales the multiplier's deviation from 1 and the
    /// additive sigma. The coarse grid is upsampled bilinearly (GIGA uses bicubic).
    pub(crate) fn apply(
        &self,
        depth: &[f32],
        w: usize,
        h: usize,
        level: f64,
        seed: u64,
    ) -> Result<Vec<f32>, SensingError> {
        self.validate()?;
        // The per-image draws are few, so one serial stream keeps them thread-independent.
        let mut rng = stream_rng(seed, Stream::GammaImage, 0);
        let mult = 1.0 + level * (gamma(&mut rng, self.shape, self.scale) - 1.0);
        let additive = rng.random::<f64>() < self.rate;
        let (gw, gh) = (w.div_ceil(self.grid_scale), h.div_ceil(self.grid_scale));
        let grid: Vec<f64> = if additive {
            (0..gw * gh).map(|_| level * self.sigma * standard_normal(&mut rng)).collect()
        } else {
            Vec::new()
        };
        let s = self.grid_scale as f64;
        let mut out = vec![0f32; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let gy = ((v as f64 + 0.5) / s - 0.5).clamp(0.0, (gh - 1) as f64);
            let (y0, fy) = (gy.floor() as usize, gy.fract());
            let y1 = (y0 + 1).min(gh - 1);
            for (u, o) in row.iter_mut().enumerate() {
                let z = depth[v * w + u] as f64;
                if z <= 0.0 {
                    continue;
                }
                let mut n = 0.0;
                if additive {
                    let gx = ((u as f64 + 0.5) / s - 0.5).clamp(0.0, (gw - 1) as f64);
                    let (x0, fx) = (gx.floor() as usize, gx.fract());
                    let x1 = (x0 + 1).min(gw - 1);
                    let g = |x: usize, y: usize| grid[y * gw + x];
                    n = (1.0 - fy) * ((1.0 - fx) * g(x0, y0) + fx * g(x1, y0))
                        + fy * ((1.0 - fx) * g(x0, y1) + fx * g(x1, y1));
                }
                *o = ((z * mult + n).max(0.0)) as f32;
            }
        });
        Ok(out)
    }
}
