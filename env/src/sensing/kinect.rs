//! SimKinect depth noise (Handa et al. 2014, as in `ankurhanda/simkinect`), vectorized.
//!
//! The reference fills the output in raster order, each accepted dot overwriting a neighbour
//! only with a strictly larger fill weight 1/(1 + r²). The winner at a pixel is therefore the
//! accepted dot nearest to it, ties going to the dot first in raster order; computing that per
//! pixel gives the same image without the sequential loop, so rows run in parallel.

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::SensingError;
use super::noise::{Stream, standard_normal, stream_rng};

/// Disparity that marks "no measurement" in the reference code.
const INVALID_DISP: f64 = 99_999_999.9;
/// Side of the dot-pattern filter window, pixels.
const WINDOW: usize = 9;
/// Seed of the fixed projector pattern: the pattern belongs to the sensor, not to a frame.
const PATTERN_SEED: u64 = 0x5EED_D075;

/// Knobs of the SimKinect model; the defaults are the reference's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KinectParams {
    /// Focal length used for disparity, pixels (default 480).
    pub focal_length: f64,
    /// Projector–camera baseline, m (default 0.075).
    pub baseline: f64,
    /// Standard deviation of the per-pixel x and y jitter at level 1, pixels (default 0.5).
    pub shift_std: f64,
    /// Depth scale of the Barron–Malik step: 100 works in cm; 100-200 changes the banding (default 100).
    pub scale_factor: f64,
    /// Standard deviation of the disparity noise in the Barron–Malik step at level 1 (default 1/6).
    pub axial_std: f64,
    /// Largest weighted deviation from the window mean that still counts a dot as an inlier (default 0.1).
    pub inlier_distance: f64,
    /// Side of the projector-pattern cells, pixels: one dot per cell at a fixed random spot
    /// (default 3). The reference's pattern image is not shipped; this stands in for it.
    pub pattern_cell: usize,
}

impl Default for KinectParams {
    fn default() -> Self {
        KinectParams {
            focal_length: 480.0,
            baseline: 0.075,
            shift_std: 0.5,
            scale_factor: 100.0,
            axial_std: 1.0 / 6.0,
            inlier_distance: 0.1,
            pattern_cell: 3,
        }
    }
}

impl KinectParams {
    /// Checks every knob against its range.
    pub(crate) fn validate(&self) -> Result<(), SensingError> {
        for (field, v) in [
            ("kinect.focal_length", self.focal_length),
            ("kinect.baseline", self.baseline),
            ("kinect.scale_factor", self.scale_factor),
            ("kinect.inlier_distance", self.inlier_distance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SensingError::parameter(field, v, "must be finite and > 0"));
            }
        }
        for (field, v) in [("kinect.shift_std", self.shift_std), ("kinect.axial_std", self.axial_std)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SensingError::parameter(field, v, "must be finite and ≥ 0"));
            }
        }
        if !(1..=WINDOW / 2).contains(&self.pattern_cell) {
            return Err(SensingError::parameter("kinect.pattern_cell", self.pattern_cell, "must be in 1..=4"));
        }
        Ok(())
    }

    /// The projector's dot pattern for a `width × height` image: true where a dot falls.
    pub fn dot_pattern(&self, width: usize, height: usize) -> Vec<bool> {
        let cell = self.pattern_cell;
        let mut pattern = vec![false; width * height];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(PATTERN_SEED);
        for cy in (0..height).step_by(cell) {
            for cx in (0..width).step_by(cell) {
                let (y, x) = (cy + rng.random_range(0..cell), cx + rng.random_range(0..cell));
                if y < height && x < width {
                    pattern[y * width + x] = true;
                }
            }
        }
        pattern
    }

    /// The full model on clean depth (m, 0 = no hit).
    pub(crate) fn apply(
        &self,
        depth: &[f32],
        w: usize,
        h: usize,
        level: f64,
        seed: u64,
    ) -> Result<Vec<f32>, SensingError> {
        self.validate()?;
        let fb = self.focal_length * self.baseline;
        let shifted = self.shift(depth, w, h, level, seed);
        let disp: Vec<f64> = shifted.iter().map(|&z| ((fb / (z + 1e-10)) * 8.0).round_ties_even() / 8.0).collect();
        let filtered = self.filter_disparity(&disp, w, h);
        let s = self.scale_factor;
        let mut out = vec![0f32; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let mut rng = stream_rng(seed, Stream::KinectAxial, v);
            for (u, o) in row.iter_mut().enumerate() {
                // One draw per pixel, hit or not, so a pixel's noise does not depend on its row's holes.
                let n = standard_normal(&mut rng);
                let d = filtered[v * w + u];
                if d >= INVALID_DISP {
                    continue;
                }
                let cm = (fb / d * s).round_ties_even();
                if cm <= 0.0 {
                    continue;
                }
                let denom = (35130.0 / cm + level * self.axial_std * n + 0.5).round_ties_even();
                if denom > 0.0 {
                    *o = (35130.0 / denom / s) as f32;
                }
            }
        });
        Ok(out)
    }

    /// Bilinear resampling at Gaussian-jittered pixel positions; samples outside the image read 0.
    fn shift(&self, depth: &[f32], w: usize, h: usize, level: f64, seed: u64) -> Vec<f64> {
        let std = self.shift_std * level;
        let at = |x: i64, y: i64| -> f64 {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                0.0
            } else {
                depth[y as usize * w + x as usize] as f64
            }
        };
        let mut out = vec![0f64; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let mut rng = stream_rng(seed, Stream::KinectShift, v);
            for (u, o) in row.iter_mut().enumerate() {
                let x = (u as f64 + std * standard_normal(&mut rng)).clamp(0.0, w as f64);
                let y = (v as f64 + std * standard_normal(&mut rng)).clamp(0.0, h as f64);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                *o = (1.0 - fy) * ((1.0 - fx) * at(x0, y0) + fx * at(x0 + 1, y0))
                    + fy * ((1.0 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
            }
        });
        out
    }

    /// The reference's `filterDisp`: keeps a dot's disparity when the dots of its 9 × 9 window
    /// agree, and spreads it to pixels within radius 3; everything else becomes invalid.
    fn filter_disparity(&self, disp: &[f64], w: usize, h: usize) -> Vec<f64> {
        let pattern = self.dot_pattern(w, h);
        let c = WINDOW / 2;
        let weights: Vec<f64> = (0..WINDOW * WINDOW)
            .map(|k| {
                let (dy, dx) = ((k / WINDOW) as f64 - c as f64, (k % WINDOW) as f64 - c as f64);
                let r2 = (dy * dy + dx * dx) * 1.2 * 1.2;
                if r2 == 0.0 { 1.0 } else { 1.0 / r2 }
            })
            .collect();
        // Dot centres (r + c, col + c) with window corners r < h − 9, col < w − 9, as in the reference.
        let accepted_row = |y: usize| -> Vec<f64> {
            let mut row = vec![f64::NAN; w];
            if y < c || y + c + 1 >= h || w <= WINDOW {
                return row;
            }
            let r = y - c;
            for (x, slot) in row.iter_mut().enumerate().take(w - WINDOW + c).skip(c) {
                if !pattern[y * w + x] {
                    continue;
                }
                let col = x - c;
                let (mut n_dots, mut n_valid, mut sum, mut n_px) = (0usize, 0usize, 0.0, 0usize);
                for wy in 0..WINDOW {
                    for wx in 0..WINDOW {
                        let i = (r + wy) * w + col + wx;
                        let valid = disp[i] < INVALID_DISP;
                        n_dots += pattern[i] as usize;
                        n_valid += (pattern[i] && valid) as usize;
                        if valid {
                            sum += disp[i];
                            n_px += 1;
                        }
                    }
                }
                let thresh = n_dots as f64 / 1.2;
                if n_valid as f64 <= thresh {
                    continue;
                }
                let mean = sum / n_px as f64;
                let mut inliers = 0usize;
                for wy in 0..WINDOW {
                    for wx in 0..WINDOW {
                        let i = (r + wy) * w + col + wx;
                        let dev = (disp[i] - mean).abs() * weights[wy * WINDOW + wx];
                        inliers += (pattern[i] && disp[i] < INVALID_DISP && dev < self.inlier_distance) as usize;
                    }
                }
                let centre = disp[y * w + x];
                if inliers as f64 > thresh && centre < INVALID_DISP {
                    *slot = (centre * 8.0).round_ties_even() / 8.0;
                }
            }
            row
        };
        let accepted: Vec<f64> = (0..h).into_par_iter().flat_map_iter(accepted_row).collect();
        // Fill offsets nearest first; equal distances in the raster order of the dot.
        let mut offsets: Vec<(i64, i64)> = (-3i64..=3)
            .flat_map(|dy| (-3i64..=3).map(move |dx| (dy, dx)))
            .filter(|(dy, dx)| dy * dy + dx * dx <= 9)
            .collect();
        offsets.sort_by_key(|&(dy, dx)| (dy * dy + dx * dx, dy, dx));
        let mut out = vec![INVALID_DISP; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, o) in row.iter_mut().enumerate() {
                for &(dy, dx) in &offsets {
                    let (dot_y, dot_x) = (y as i64 + dy, x as i64 + dx);
                    if dot_y < 0 || dot_x < 0 || dot_y >= h as i64 || dot_x >= w as i64 {
                        continue;
                    }
                    let a = accepted[dot_y as usize * w + dot_x as usize];
                    if !a.is_nan() {
                        *o = a;
                        break;
                    }
                }
            }
        });
        out
    }
}
