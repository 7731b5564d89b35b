//! Turning rendered views into the env's observation: noise, stable instance ids, and the
//! point-cloud and TSDF modes.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{EnvError, ObsMode, ObsParams, Workspace};
use crate::sensing::{BACKGROUND_ID, Camera, DepthView, MAX_DEPTH, TABLE_ID, Tsdf, apply_noise, fuse_views, view_seed};

/// One observation, laid out for numpy. Only the arrays of the env's [`ObsMode`] are filled.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnvObservation {
    /// Depth mode: (views, height, width) z-depth, m, 0 = no measurement, at most
    /// [`MAX_DEPTH`].
    pub depth: Vec<f32>,
    /// Point-cloud mode: (points, 3) world coordinates inside the workspace, m.
    pub points: Vec<f32>,
    /// TSDF mode: (r, r, r) VGN grid values in [0, 1] ([`Tsdf::vgn_grid`]).
    pub tsdf: Vec<f32>,
    /// Instance ids, one per depth pixel, point or voxel: [`BACKGROUND_ID`], [`TABLE_ID`], or
    /// the object's index in the episode's *original* scene + 1, stable while clutter removal
    /// takes objects away.
    pub segmentation: Vec<u16>,
    /// The target's instance id, 0 when the target rule is `any`.
    pub target: u16,
}

/// An observation and what the episode logic needs from the same render.
pub(crate) struct Seen {
    pub obs: EnvObservation,
    /// The first view's noisy depth, for `render("depth_array")`.
    pub first_depth: Vec<f32>,
    /// Per current object, whether any pixel of any view shows it.
    pub visible: Vec<bool>,
}

/// Builds the observation from clean views of the current scene. `ids[k]` is the stable
/// instance id of current object k; `seed` keys the depth noise and the point sampling.
pub(crate) fn observe_views(
    views: &[DepthView],
    cameras: &[Camera],
    ids: &[u16],
    params: &ObsParams,
    workspace: &Workspace,
    seed: u64,
) -> Result<Seen, EnvError> {
    let mut depths = Vec::with_capacity(views.len());
    let mut masks = Vec::with_capacity(views.len());
    let mut visible = vec![false; ids.len()];
    for (i, v) in views.iter().enumerate() {
        let d = apply_noise(&v.depth, v.width, v.height, &params.noise, params.level, view_seed(seed, i))?;
        depths.push(d.into_iter().map(|z| z.clamp(0.0, MAX_DEPTH)).collect::<Vec<f32>>());
        masks.push(
            v.mask
                .iter()
                .map(|&m| match m {
                    BACKGROUND_ID | TABLE_ID => m,
                    k => {
                        visible[k as usize - 1] = true;
                        ids[k as usize - 1]
                    }
                })
                .collect::<Vec<u16>>(),
        );
    }
    let first_depth = depths.first().cloned().unwrap_or_default();
    let obs = match params.mode {
        ObsMode::Depth => EnvObservation { depth: depths.concat(), segmentation: masks.concat(), ..Default::default() },
        ObsMode::Pointcloud => {
            let (points, seg) = sample_points(&depths, &masks, cameras, workspace, params.points, seed)?;
            EnvObservation { points, segmentation: seg, ..Default::default() }
        }
        ObsMode::Tsdf => {
            let tp = workspace.tsdf_params(params.tsdf_resolution);
            let mut tsdf = Tsdf::new(tp)?;
            for (d, c) in depths.iter().zip(cameras) {
                tsdf.integrate(d, c)?;
            }
            let (pts, pids) = fuse_views(&depths, &masks, cameras)?;
            let seg = voxel_labels(&pts, &pids, &tsdf);
            EnvObservation { tsdf: tsdf.vgn_grid(), segmentation: seg, ..Default::default() }
        }
    };
    Ok(Seen { obs, first_depth, visible })
}

/// Per voxel of `tsdf`'s grid, the most frequent id of the labelled points inside it (ties go to
/// the smaller id, so the grid does not depend on point order); background where none falls.
fn voxel_labels(points: &[crate::math::Point3], ids: &[u16], tsdf: &Tsdf) -> Vec<u16> {
    let p = &tsdf.params;
    let r = p.resolution;
    let voxel = tsdf.voxel_size();
    let cell = |x: f64, a: usize| {
        let c = ((x - p.origin[a]) / voxel).floor();
        (c >= 0.0 && c < r as f64).then_some(c as usize)
    };
    // Bucket the ids by voxel (a counting sort), then vote within each bucket.
    let mut voxel_of: Vec<(usize, u16)> = Vec::with_capacity(points.len());
    for (q, &id) in points.iter().zip(ids).filter(|(_, id)| **id != BACKGROUND_ID) {
        if let (Some(x), Some(y), Some(z)) = (cell(q.x, 0), cell(q.y, 1), cell(q.z, 2)) {
            voxel_of.push((tsdf.index(x, y, z), id));
        }
    }
    let mut start = vec![0usize; r * r * r + 1];
    for &(v, _) in &voxel_of {
        start[v + 1] += 1;
    }
    for v in 0..r * r * r {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut bucketed = vec![0u16; voxel_of.len()];
    for &(v, id) in &voxel_of {
        bucketed[fill[v]] = id;
        fill[v] += 1;
    }
    let mut seg = vec![BACKGROUND_ID; r * r * r];
    for (v, label) in seg.iter_mut().enumerate() {
        let bucket = &mut bucketed[start[v]..start[v + 1]];
        if bucket.is_empty() {
            continue;
        }
        bucket.sort_unstable();
        let (mut best, mut best_n, mut i) = (bucket[0], 0, 0);
        while i < bucket.len() {
            let n = bucket[i..].iter().take_while(|&&b| b == bucket[i]).count();
            if n > best_n {
                (best, best_n) = (bucket[i], n);
            }
            i += n;
        }
        *label = best;
    }
    seg
}

/// Fuses the views, keeps the points inside the workspace and draws exactly `n` of them:
/// without replacement when there are enough, else all of them and then repeats. No point at
/// all gives `n` zeros labelled background.
fn sample_points(
    depths: &[Vec<f32>],
    masks: &[Vec<u16>],
    cameras: &[Camera],
    workspace: &Workspace,
    n: usize,
    seed: u64,
) -> Result<(Vec<f32>, Vec<u16>), EnvError> {
    let (pts, ids) = fuse_views(depths, masks, cameras)?;
    let inside: Vec<usize> = (0..pts.len()).filter(|&i| workspace.contains(&[pts[i].x, pts[i].y, pts[i].z])).collect();
    if inside.is_empty() {
        return Ok((vec![0.0; 3 * n], vec![BACKGROUND_ID; n]));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SAMPLE_STREAM);
    let chosen: Vec<usize> = if inside.len() >= n {
        // Partial Fisher–Yates: the first n of a seeded shuffle.
        let mut pool = inside;
        for k in 0..n {
            let j = rng.random_range(k..pool.len());
            pool.swap(k, j);
        }
        pool.truncate(n);
        pool
    } else {
        let extra: Vec<usize> = (inside.len()..n).map(|_| inside[rng.random_range(0..inside.len())]).collect();
        inside.into_iter().chain(extra).collect()
    };
    let points = chosen.iter().flat_map(|&i| [pts[i].x as f32, pts[i].y as f32, pts[i].z as f32]).collect();
    Ok((points, chosen.iter().map(|&i| ids[i]).collect()))
}

/// Stream of the point sampling, apart from the noise streams keyed by the same seed.
const SAMPLE_STREAM: u64 = 1 << 40;

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Point3;
    use crate::sensing::TsdfParams;

    #[test]
    fn voxel_labels_take_the_majority_and_break_ties_towards_the_smaller_id() {
        let tsdf =
            Tsdf::new(TsdfParams { origin: [0.0; 3], size: 1.0, resolution: 2, ..TsdfParams::default() }).unwrap();
        let (a, b, out) = (Point3::new(0.1, 0.2, 0.3), Point3::new(0.9, 0.8, 0.7), Point3::new(1.5, 0.5, 0.5));
        let points = [a, b, a, b, a, b, b, out, a, a];
        let ids = [3, 7, 5, 5, 3, 7, 5, 9, BACKGROUND_ID, BACKGROUND_ID];
        let seg = voxel_labels(&points, &ids, &tsdf);
        assert_eq!(seg[tsdf.index(0, 0, 0)], 3, "two 3s beat one 5; background points do not vote");
        assert_eq!(seg[tsdf.index(1, 1, 1)], 5, "two 5s tie two 7s");
        assert_eq!(seg.iter().filter(|&&s| s != BACKGROUND_ID).count(), 2, "{seg:?}");
    }
}
