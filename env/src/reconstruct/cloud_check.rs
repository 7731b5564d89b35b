//! Bad input: clouds too small, all outliers, or masks that merge two objects.

use super::ReconstructError;
use crate::math::Point3;
use crate::sensing::{NeighborGrid, remove_statistical_outliers};
use crate::union_find::find_root;

/// Thresholds of [`check_cloud`].
#[derive(Clone, Debug, PartialEq)]
pub struct CloudCheckParams {
    /// Fewest points an object cloud needs to be reconstructed (default 50, ≥ 4).
    pub min_points: usize,
    /// Neighbours of the statistical outlier removal (default 20, ≥ 1).
    pub nb_neighbors: usize,
    /// Standard deviations of the outlier removal (default 2.0, > 0).
    pub std_ratio: f64,
    /// Points closer than this belong to one piece when looking for merged masks, m (default 0.02, > 0).
    pub link_distance: f64,
    /// A second piece with at least this fraction of the points means a merged mask (default 0.2, 0-1).
    pub merged_fraction: f64,
}

impl Default for CloudCheckParams {
    fn default() -> Self {
        CloudCheckParams { min_points: 50, nb_neighbors: 20, std_ratio: 2.0, link_distance: 0.02, merged_fraction: 0.2 }
    }
}

/// What [`check_cloud`] decided about one object's cloud.
#[derive(Clone, Debug, PartialEq)]
pub enum CloudVerdict {
    /// The filtered cloud, with a note when a fallback was taken.
    Use {
        /// The points to reconstruct from.
        points: Vec<Point3>,
        /// Why the points are not simply the outlier-filtered cloud, if they are not.
        note: Option<String>,
    },
    /// Too few points: the object is left out, for the reason given.
    Skip(String),
}

/// Applies Algorithm 1's outlier removal and the bad-input fallbacks:
/// - fewer than `min_points` points: skip the object;
/// - outlier removal leaves fewer than `min_points`: use the unfiltered cloud;
/// - the filtered cloud falls apart into two or more large pieces (a mask merging objects):
///   keep the largest piece.
pub fn check_cloud(points: &[Point3], params: &CloudCheckParams) -> Result<CloudVerdict, ReconstructError> {
    if params.min_points < 4 {
        return Err(ReconstructError::parameter("min_points", params.min_points, "must be ≥ 4"));
    }
    if params.link_distance.is_nan() || params.link_distance <= 0.0 {
        return Err(ReconstructError::parameter("link_distance", params.link_distance, "must be > 0"));
    }
    if points.len() < params.min_points {
        return Ok(CloudVerdict::Skip(format!(
            "{} points, fewer than {}: left out of the replica",
            points.len(),
            params.min_points
        )));
    }
    let kept = remove_statistical_outliers(points, params.nb_neighbors, params.std_ratio)?;
    if kept.len() < params.min_points {
        return Ok(CloudVerdict::Use {
            points: points.to_vec(),
            note: Some(format!(
                "outlier removal kept {} of {} points, fewer than {}: used the unfiltered cloud",
                kept.len(),
                points.len(),
                params.min_points
            )),
        });
    }
    let filtered: Vec<Point3> = kept.iter().map(|&i| points[i]).collect();
    let pieces = pieces(&filtered, params.link_distance);
    if pieces.len() >= 2 && pieces[1].len() as f64 >= params.merged_fraction * filtered.len() as f64 {
        let sizes: Vec<usize> = pieces.iter().take(4).map(Vec::len).collect();
        let largest: Vec<Point3> = pieces[0].iter().map(|&i| filtered[i]).collect();
        return Ok(CloudVerdict::Use {
            points: largest,
            note: Some(format!(
                "the mask looks merged: pieces of {sizes:?} points more than {} m apart; kept the largest",
                params.link_distance
            )),
        });
    }
    Ok(CloudVerdict::Use { points: filtered, note: None })
}

/// Neighbours per point that [`pieces`] links (those nearer than the link distance).
const LINKS: usize = 8;

/// Connected pieces of the graph linking each point to its neighbours within `link`, largest first.
fn pieces(points: &[Point3], link: f64) -> Vec<Vec<usize>> {
    // The neighbour lists in parallel; the union-find that joins them is cheap and serial.
    let near: Vec<[u32; LINKS]> = NeighborGrid::for_knn(points, LINKS).map_self_knn(LINKS, |i, nn| {
        std::array::from_fn(|j| nn.get(j).filter(|e| e.0 < link * link).map_or(i as u32, |e| e.1))
    });
    let mut parent: Vec<u32> = (0..points.len() as u32).collect();
    for (i, links) in near.iter().enumerate() {
        for &j in links {
            let (a, b) = (find_root(&mut parent, i as u32), find_root(&mut parent, j));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..points.len() {
        let r = find_root(&mut parent, i as u32) as usize;
        groups.entry(r).or_default().push(i);
    }
    let mut v: Vec<Vec<usize>> = groups.into_values().collect();
    v.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    v
}

#[cfg(test)]
mod test {
    use super::*;

    fn blob(center: [f64; 3], n: usize) -> Vec<Point3> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.618_033_988_7;
                Point3::new(
                    center[0] + 0.03 * (t * 7.0).sin(),
                    center[1] + 0.03 * (t * 3.0).cos(),
                    center[2] + 0.03 * (i as f64 / n as f64),
                )
            })
            .collect()
    }

    #[test]
    fn small_clouds_are_skipped_and_merged_masks_split() {
        let p = CloudCheckParams::default();
        assert!(matches!(check_cloud(&blob([0.0; 3], 20), &p).unwrap(), CloudVerdict::Skip(_)));
        let mut two = blob([0.0; 3], 400);
        two.extend(blob([0.3, 0.0, 0.0], 300));
        match check_cloud(&two, &p).unwrap() {
            CloudVerdict::Use { points, note } => {
                assert!(note.unwrap().contains("merged"));
                assert!(points.iter().all(|q| q.x < 0.1) && points.len() > 300);
            }
            v => panic!("{v:?}"),
        }
        match check_cloud(&blob([0.0; 3], 400), &p).unwrap() {
            CloudVerdict::Use { note, .. } => assert_eq!(note, None),
            v => panic!("{v:?}"),
        }
    }
}
