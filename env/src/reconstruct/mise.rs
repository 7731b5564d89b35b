//! Multiresolution IsoSurface Extraction (MISE, Mescheder et al. 2019), network-agnostic.

use super::ReconstructError;
use crate::math::{Point3, Real};

/// The knobs of [`mise`]; the defaults are ConvONet's generation settings.
#[derive(Clone, Debug, PartialEq)]
pub struct MiseParams {
    /// Cells per axis of the first, uniform lattice (default 32, range 2-256).
    pub resolution_0: usize,
    /// Times a cell that straddles the surface is split in eight (default 2, range 0-4): the
    /// finest lattice has `resolution_0 · 2^upsampling_steps` cells per axis.
    pub upsampling_steps: u32,
    /// Occupancy probability of the surface (default 0.2, ConvONet's; range (0, 1)); compared in
    /// logit space. 0.3 scored a higher mean IoU on held-out scenes (bottles and cans gain,
    /// bowls collapse above it), but its replicas were unstable in rapier: a labelling run's
    /// neighbour_disturbed trials rose from 2 to 69 of 210, so the default stays 0.2.
    pub threshold: Real,
    /// The lattice spans `[-(1 + padding)/2, (1 + padding)/2]³` of the normalized frame (default 0.1, ≥ 0).
    pub padding: Real,
    /// Most points handed to the occupancy callback at once (default 8192, ≥ 1). A network's
    /// activations for a batch this size stay in cache: ConvONet's decoder ran 2.5x faster per
    /// point on 8192-point batches than on 70 000-point ones.
    pub batch_points: usize,
}

impl Default for MiseParams {
    fn default() -> Self {
        MiseParams { resolution_0: 32, upsampling_steps: 2, threshold: 0.2, padding: 0.1, batch_points: 8192 }
    }
}

impl MiseParams {
    /// Cells per axis of the finest lattice.
    pub fn resolution(&self) -> usize {
        self.resolution_0 << self.upsampling_steps
    }

    /// `log(τ) − log(1 − τ)`: the threshold as a logit, the callback's unit.
    pub fn logit_threshold(&self) -> f32 {
        (self.threshold.ln() - (1.0 - self.threshold).ln()) as f32
    }

    /// Edge of the cube the lattice spans, normalized units.
    pub fn box_size(&self) -> Real {
        1.0 + self.padding
    }

    /// Checks every knob against its range: a NaN threshold is refused here, for the whole
    /// run, instead of failing each object into its convex hull.
    pub fn validate(&self) -> Result<(), ReconstructError> {
        fn bad(f: &str, v: impl std::fmt::Display, r: &str) -> ReconstructError {
            ReconstructError::parameter(f, v, r)
        }
        if !(2..=256).contains(&self.resolution_0) {
            return Err(bad("resolution_0", self.resolution_0, "must be in 2-256"));
        }
        if self.upsampling_steps > 4 {
            return Err(bad("upsampling_steps", self.upsampling_steps, "must be in 0-4"));
        }
        if self.resolution() > 512 {
            return Err(bad(
                "upsampling_steps",
                self.upsampling_steps,
                "gives a finest lattice above 512 cells per axis",
            ));
        }
        if !(self.threshold > 0.0 && self.threshold < 1.0) {
            return Err(bad("threshold", self.threshold, "must be in (0, 1)"));
        }
        if !(self.padding.is_finite() && self.padding >= 0.0) {
            return Err(bad("padding", self.padding, "must be finite and ≥ 0"));
        }
        if self.batch_points == 0 {
            return Err(bad("batch_points", 0, "must be ≥ 1"));
        }
        Ok(())
    }
}

/// Occupancy logits on the finest lattice of MISE, dense.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    /// Lattice points per axis (finest resolution + 1).
    pub n: usize,
    /// Logits, index `(i·n + j)·n + k` for the point `(i, j, k)` along (x, y, z). Points MISE
    /// never evaluated hold the value of their lower neighbour along x, else y, else z.
    pub values: Vec<f32>,
    /// Edge of the spanned cube, normalized units.
    pub box_size: Real,
    /// The surface's logit.
    pub threshold: f32,
    /// How many points the callback evaluated.
    pub evaluated: usize,
}

impl OccupancyGrid {
    /// Normalized-frame position of the (possibly fractional, possibly outside) lattice point `g`.
    pub fn position(&self, g: [Real; 3]) -> Point3 {
        let r = (self.n - 1) as Real;
        Point3::new(
            self.box_size * (g[0] / r - 0.5),
            self.box_size * (g[1] / r - 0.5),
            self.box_size * (g[2] / r - 0.5),
        )
    }

    /// The logit at lattice point `(i, j, k)`.
    pub fn value(&self, i: usize, j: usize, k: usize) -> f32 {
        self.values[(i * self.n + j) * self.n + k]
    }
}

/// Extracts the occupancy of one object with MISE.
///
/// `occupancy` maps normalized-frame points to logits (one per point, in order). The coarse
/// lattice is evaluated first; then, round after round, every leaf cell with a known lattice
/// point at or above the threshold and one at or below it, among all known points touching it,
/// is split in eight and the new lattice points are evaluated, until no cell splits. Only
/// lattice corners are ever evaluated. Deterministic: the queries come in lattice order.
pub fn mise<F>(params: &MiseParams, mut occupancy: F) -> Result<OccupancyGrid, ReconstructError>
where
    F: FnMut(&[[f32; 3]]) -> Vec<f32>,
{
    params.validate()?;
    let res = params.resolution();
    let n = res + 1;
    let size0 = 1usize << params.upsampling_steps;
    let depth = params.upsampling_steps as u8;
    let thr = params.logit_threshold();
    let point_index = |i: usize, j: usize, k: usize| (i * n + j) * n + k;
    let cell_index = |i: usize, j: usize, k: usize| (i * res + j) * res + k;

    let mut values = vec![f32::NAN; n * n * n];
    let mut known: Vec<usize> = Vec::new();
    // Level of the leaf holding each finest cell; a leaf of level l has edge size0 >> l.
    let mut level = vec![0u8; res * res * res];
    let mut queued = vec![false; n * n * n];
    let mut marks = vec![0u8; res * res * res];
    let mut query: Vec<usize> = Vec::new();
    for i in (0..n).step_by(size0) {
        for j in (0..n).step_by(size0) {
            for k in (0..n).step_by(size0) {
                query.push(point_index(i, j, k));
            }
        }
    }
    let box_size = params.box_size();
    let mut evaluated = 0;
    let mut batch: Vec<[f32; 3]> = Vec::with_capacity(params.batch_points.min(query.len()));
    while !query.is_empty() {
        for chunk in query.chunks(params.batch_points) {
            batch.clear();
            batch.extend(chunk.iter().map(|&p| {
                let (i, j, k) = (p / (n * n), (p / n) % n, p % n);
                let f = |g: usize| (box_size * (g as Real / res as Real - 0.5)) as f32;
                [f(i), f(j), f(k)]
            }));
            let out = occupancy(&batch);
            if out.len() != chunk.len() {
                return Err(ReconstructError::Occupancy {
                    reason: format!("returned {} values for {} points", out.len(), chunk.len()),
                });
            }
            if let Some(v) = out.iter().find(|v| v.is_nan()) {
                return Err(ReconstructError::Occupancy { reason: format!("returned {v}") });
            }
            for (&p, &v) in chunk.iter().zip(&out) {
                values[p] = v;
            }
            evaluated += chunk.len();
        }
        known.extend_from_slice(&query);
        query.clear();
        if depth == 0 {
            break;
        }

        // Mark every leaf touched by a known point as next to a positive and/or a negative value.
        let mut touched: Vec<usize> = Vec::new();
        for &p in &known {
            let (i, j, k) = (p / (n * n), (p / n) % n, p % n);
            let v = values[p];
            let flag = (if v >= thr { 1 } else { 0 }) | (if v <= thr { 2 } else { 0 });
            for di in 0..2 {
                for dj in 0..2 {
                    for dk in 0..2 {
                        let (Some(ci), Some(cj), Some(ck)) = (i.checked_sub(di), j.checked_sub(dj), k.checked_sub(dk))
                        else {
                            continue;
                        };
                        if ci >= res || cj >= res || ck >= res {
                            continue;
                        }
                        let l = level[cell_index(ci, cj, ck)];
                        let s = size0 >> l;
                        let origin = cell_index(ci - ci % s, cj - cj % s, ck - ck % s);
                        if marks[origin] == 0 {
                            touched.push(origin);
                        }
                        marks[origin] |= flag;
                    }
                }
            }
        }
        touched.sort_unstable();
        for &origin in &touched {
            let both = marks[origin] == 3;
            marks[origin] = 0;
            let l = level[origin];
            if !both || l >= depth {
                continue;
            }
            let (oi, oj, ok) = (origin / (res * res), (origin / res) % res, origin % res);
            let s = size0 >> l;
            for ci in oi..oi + s {
                for cj in oj..oj + s {
                    for ck in ok..ok + s {
                        level[cell_index(ci, cj, ck)] = l + 1;
                    }
                }
            }
            let h = s / 2;
            for a in 0..3 {
                for b in 0..3 {
                    for c in 0..3 {
                        let p = point_index(oi + a * h, oj + b * h, ok + c * h);
                        if values[p].is_nan() && !queued[p] {
                            queued[p] = true;
                            query.push(p);
                        }
                    }
                }
            }
        }
        query.sort_unstable();
    }

    // Forward fill: every unevaluated point lies in an unsplit leaf, whose known points are all
    // on one side of the threshold, so its lower neighbour's value is on the same side.
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = point_index(i, j, k);
                if values[p].is_nan() {
                    values[p] = if i > 0 {
                        values[point_index(i - 1, j, k)]
                    } else if j > 0 {
                        values[point_index(i, j - 1, k)]
                    } else {
                        values[point_index(i, j, k - 1)]
                    };
                }
            }
        }
    }
    Ok(OccupancyGrid { n, values, box_size, threshold: thr, evaluated })
}

#[cfg(test)]
mod test {
    use super::*;

    fn sphere(points: &[[f32; 3]]) -> Vec<f32> {
        points.iter().map(|p| 100.0 * (0.3 - (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())).collect()
    }

    #[test]
    fn refines_only_near_the_surface() {
        let params = MiseParams::default();
        let grid = mise(&params, sphere).unwrap();
        assert_eq!(grid.n, 129);
        // Far fewer evaluations than the dense 129³ lattice.
        assert!(grid.evaluated < 129 * 129 * 129 / 4, "{}", grid.evaluated);
        assert!(grid.evaluated > 33 * 33 * 33);
        // The centre is inside, the corner outside.
        assert!(grid.value(64, 64, 64) > grid.threshold);
        assert!(grid.value(0, 0, 0) < grid.threshold);
    }

    #[test]
    fn the_callback_must_return_one_value_per_point() {
        let err = mise(&MiseParams::default(), |p| vec![0.0; p.len() - 1]).unwrap_err();
        assert!(err.to_string().contains("values for"), "{err}");
        assert!(mise(&MiseParams { threshold: 1.0, ..Default::default() }, sphere).is_err());
    }

    #[test]
    fn threshold_is_a_logit() {
        assert!((MiseParams::default().logit_threshold() + 1.386_294_4).abs() < 1e-6);
    }
}
