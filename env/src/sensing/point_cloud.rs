//! Point clouds: back-projection of depth views, fusion in the world frame, per-object
//! extraction by mask, and voxel down-sampling.

use rayon::prelude::*;

use super::neighbors::counting_sort;
use super::{Camera, SensingError, TABLE_ID};
use crate::math::{Point3, Real, Vector3};

/// Largest box of voxels, per point, that down-sampling indexes densely rather than by sorting.
const DENSE_VOXELS_PER_POINT: usize = 8;

/// The points grouped by voxel: `order` lists point indices voxel after voxel (linear order,
/// ascending within a voxel) and group g is `order[bounds[g]..bounds[g + 1]]`. A counting sort
/// over the `volume` voxels of the box.
fn group_dense(linear: &[usize], volume: usize) -> (Vec<usize>, Vec<usize>) {
    let (starts, order) = counting_sort(linear, volume);
    let mut bounds: Vec<usize> =
        (0..volume).filter(|&v| starts[v] < starts[v + 1]).map(|v| starts[v] as usize).collect();
    bounds.push(linear.len());
    (order.into_iter().map(|i| i as usize).collect(), bounds)
}

/// A set of world points with optional normals.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// Points, m.
    pub points: Vec<Point3>,
    /// Unit normals, one per point, or empty when not estimated.
    pub normals: Vec<Vector3>,
}

impl PointCloud {
    /// A cloud of `points` without normals.
    pub fn from_points(points: Vec<Point3>) -> Self {
        PointCloud { points, normals: Vec::new() }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points (and normals) at `indices`, in that order.
    pub fn select(&self, indices: &[usize]) -> PointCloud {
        PointCloud {
            points: indices.iter().map(|&i| self.points[i]).collect(),
            normals: if self.normals.is_empty() {
                Vec::new()
            } else {
                indices.iter().map(|&i| self.normals[i]).collect()
            },
        }
    }

    /// Mean of the points, or `None` for an empty cloud.
    pub fn centroid(&self) -> Option<Point3> {
        (!self.is_empty())
            .then(|| Point3::from(self.points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / self.len() as Real))
    }

    /// Open3D's `voxel_down_sample`: voxels of edge `voxel` (m, > 0) anchored half a voxel below
    /// the cloud's minimum corner; each occupied voxel becomes the mean of its points (normals
    /// averaged and renormalised). Output is ordered by voxel (z, then y, then x), not hashed.
    pub fn voxel_down_sample(&self, voxel: Real) -> Result<PointCloud, SensingError> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(SensingError::parameter("voxel", voxel, "must be finite and > 0"));
        }
        if self.is_empty() {
            return Ok(PointCloud::default());
        }
        let mut lo = self.points[0];
        for p in &self.points {
            lo = lo.inf(p);
        }
        let lo = lo - Vector3::repeat(voxel * 0.5);
        // Offsets from `lo` are at least half a voxel, so truncation is the floor (and cheaper:
        // without SSE4.1, `floor` is a library call).
        let cells: Vec<[i64; 3]> = self
            .points
            .iter()
            .map(|p| {
                let r = (p - lo) / voxel;
                [r.z as i64, r.y as i64, r.x as i64]
            })
            .collect();
        let mut hi = [0i64; 3];
        for c in &cells {
            for a in 0..3 {
                hi[a] = hi[a].max(c[a]);
            }
        }
        let dims = hi.map(|h| h as u128 + 1);
        let volume = dims[0] * dims[1] * dims[2];
        let (order, bounds) = if volume <= (DENSE_VOXELS_PER_POINT * self.len() + 4096) as u128 {
            let [_, ny, nx] = dims.map(|d| d as usize);
            let linear: Vec<usize> =
                cells.iter().map(|c| (c[0] as usize * ny + c[1] as usize) * nx + c[2] as usize).collect();
            group_dense(&linear, volume as usize)
        } else {
            let mut keyed: Vec<([i64; 3], usize)> = cells.into_iter().zip(0..).collect();
            keyed.par_sort_unstable();
            let mut bounds: Vec<usize> = (0..keyed.len()).filter(|&j| j == 0 || keyed[j].0 != keyed[j - 1].0).collect();
            bounds.push(keyed.len());
            (keyed.into_iter().map(|e| e.1).collect(), bounds)
        };
        let mut out = PointCloud::default();
        let with_normals = !self.normals.is_empty();
        for g in bounds.windows(2) {
            let group = &order[g[0]..g[1]];
            let m = group.len() as Real;
            let sum = group.iter().fold(Vector3::zeros(), |a, &i| a + self.points[i].coords);
            out.points.push(Point3::from(sum / m));
            if with_normals {
                let n = group.iter().fold(Vector3::zeros(), |a, &i| a + self.normals[i]);
                out.normals.push(n.try_normalize(1e-12).unwrap_or_else(Vector3::z));
            }
        }
        Ok(out)
    }
}

/// World points of one depth view (m, 0 or non-finite = no hit), with their mask ids, row-major.
/// `mask` may be empty, which labels every point 0.
pub fn back_project(depth: &[f32], mask: &[u16], camera: &Camera) -> Result<(Vec<Point3>, Vec<u16>), SensingError> {
    back_project_where(depth, mask, camera, |_| true)
}

/// [`back_project`] of only the pixels whose mask id passes `keep`.
pub(crate) fn back_project_where(
    depth: &[f32],
    mask: &[u16],
    camera: &Camera,
    keep: impl Fn(u16) -> bool + Sync,
) -> Result<(Vec<Point3>, Vec<u16>), SensingError> {
    let k = camera.intrinsics;
    let n = k.pixels();
    if depth.len() != n {
        return Err(SensingError::Shape { what: "depth image".into(), expected: n, got: depth.len() });
    }
    if !mask.is_empty() && mask.len() != n {
        return Err(SensingError::Shape { what: "mask".into(), expected: n, got: mask.len() });
    }
    let xs = k.column_rays();
    let rows: Vec<(Vec<Point3>, Vec<u16>)> = (0..k.height)
        .into_par_iter()
        .map(|v| {
            let mut pts = Vec::new();
            let mut ids = Vec::new();
            let y = k.pixel_ray(0.0, v as Real).y;
            for (u, &x) in xs.iter().enumerate() {
                let z = depth[v * k.width + u];
                let id = if mask.is_empty() { 0 } else { mask[v * k.width + u] };
                if z.is_finite() && z > 0.0 && keep(id) {
                    pts.push(camera.back_project_ray(Vector3::new(x, y, 1.0), z as Real));
                    ids.push(id);
                }
            }
            (pts, ids)
        })
        .collect();
    let (mut pts, mut ids) = (Vec::new(), Vec::new());
    for (p, i) in rows {
        pts.extend(p);
        ids.extend(i);
    }
    Ok((pts, ids))
}

/// Fuses views into one world-frame cloud with per-point mask ids, view by view in order.
pub fn fuse_views(
    depths: &[Vec<f32>],
    masks: &[Vec<u16>],
    cameras: &[Camera],
) -> Result<(Vec<Point3>, Vec<u16>), SensingError> {
    fuse_views_where(depths, masks, cameras, |_| true)
}

/// [`fuse_views`] of only the pixels whose mask id passes `keep`.
pub(crate) fn fuse_views_where(
    depths: &[Vec<f32>],
    masks: &[Vec<u16>],
    cameras: &[Camera],
    keep: impl Fn(u16) -> bool + Sync,
) -> Result<(Vec<Point3>, Vec<u16>), SensingError> {
    if depths.len() != cameras.len() || masks.len() != cameras.len() {
        return Err(SensingError::Shape {
            what: "views (depths, masks)".into(),
            expected: cameras.len(),
            got: depths.len().min(masks.len()),
        });
    }
    let (mut pts, mut ids) = (Vec::new(), Vec::new());
    for ((d, m), c) in depths.iter().zip(masks).zip(cameras) {
        let (p, i) = back_project_where(d, m, c, &keep)?;
        pts.extend(p);
        ids.extend(i);
    }
    Ok((pts, ids))
}

/// The world points of objects 1..=`objects` seen in the views, one list per object (entry i
/// holds id i + 1), in view, row and column order: [`fuse_views`] then [`split_by_instance`] in
/// one pass, without the fused cloud in between.
pub(crate) fn object_points(
    depths: &[Vec<f32>],
    masks: &[Vec<u16>],
    cameras: &[Camera],
    objects: usize,
) -> Result<Vec<Vec<Point3>>, SensingError> {
    if depths.len() != cameras.len() || masks.len() != cameras.len() {
        return Err(SensingError::Shape {
            what: "views (depths, masks)".into(),
            expected: cameras.len(),
            got: depths.len().min(masks.len()),
        });
    }
    for ((d, m), c) in depths.iter().zip(masks).zip(cameras) {
        let n = c.intrinsics.pixels();
        if d.len() != n {
            return Err(SensingError::Shape { what: "depth image".into(), expected: n, got: d.len() });
        }
        if m.len() != n {
            return Err(SensingError::Shape { what: "mask".into(), expected: n, got: m.len() });
        }
    }
    // Bands of rows of every view, each sorting its object pixels into per-object buckets.
    const ROWS: usize = 16;
    let tasks: Vec<(usize, usize)> = cameras
        .iter()
        .enumerate()
        .flat_map(|(view, c)| (0..c.intrinsics.height.div_ceil(ROWS)).map(move |b| (view, b * ROWS)))
        .collect();
    let columns: Vec<Vec<Real>> = cameras.iter().map(|c| c.intrinsics.column_rays()).collect();
    let buckets: Vec<Vec<Vec<Point3>>> = tasks
        .par_iter()
        .map(|&(view, top)| {
            let (camera, depth, mask) = (&cameras[view], &depths[view], &masks[view]);
            let k = camera.intrinsics;
            let mut out = vec![Vec::new(); objects];
            for v in top..(top + ROWS).min(k.height) {
                let y = k.pixel_ray(0.0, v as Real).y;
                let row = v * k.width..(v + 1) * k.width;
                for ((&x, &z), &id) in columns[view].iter().zip(&depth[row.clone()]).zip(&mask[row]) {
                    let id = id as usize;
                    if id >= 1 && id <= objects && id != TABLE_ID as usize && z.is_finite() && z > 0.0 {
                        out[id - 1].push(camera.back_project_ray(Vector3::new(x, y, 1.0), z as Real));
                    }
                }
            }
            out
        })
        .collect();
    Ok((0..objects)
        .into_par_iter()
        .map(|i| {
            let mut points = Vec::with_capacity(buckets.iter().map(|b| b[i].len()).sum());
            for b in &buckets {
                points.extend_from_slice(&b[i]);
            }
            points
        })
        .collect())
}

/// Splits a labelled cloud into one cloud per object: entry i holds the points with id i + 1.
/// An object no pixel saw gets an empty cloud; table and background points are dropped.
pub fn split_by_instance(points: &[Point3], ids: &[u16], objects: usize) -> Vec<PointCloud> {
    let mut clouds = vec![PointCloud::default(); objects];
    for (p, &id) in points.iter().zip(ids) {
        if id != TABLE_ID && id >= 1 && (id as usize) <= objects {
            clouds[id as usize - 1].points.push(*p);
        }
    }
    clouds
}

#[cfg(test)]
mod test {
    use rand::{Rng, SeedableRng};

    use super::*;

    #[test]
    fn dense_and_sorted_voxel_grouping_give_the_same_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let pts: Vec<Point3> = (0..5000)
            .map(|_| Point3::new(rng.random_range(0.0..0.1), rng.random_range(0.0..0.1), rng.random_range(0.0..0.05)))
            .collect();
        let normals: Vec<Vector3> = (0..5000).map(|i| Vector3::new(1.0, i as f64, 2.0).normalize()).collect();
        let dense = PointCloud { points: pts.clone(), normals: normals.clone() }.voxel_down_sample(0.004).unwrap();
        // One far point above the rest leaves the anchor where it was but makes the box too big
        // to index densely: the sorted path must give the same voxels, plus the far one last.
        let far = Point3::new(0.05, 0.05, 1e4);
        let (mut p2, mut n2) = (pts, normals);
        p2.push(far);
        n2.push(Vector3::z());
        let sorted = PointCloud { points: p2, normals: n2 }.voxel_down_sample(0.004).unwrap();
        assert_eq!(sorted.len(), dense.len() + 1);
        assert_eq!(&sorted.points[..dense.len()], &dense.points[..]);
        assert_eq!(&sorted.normals[..dense.len()], &dense.normals[..]);
        assert_eq!(sorted.points[dense.len()], far);
    }
}
