//! Outlier removal with Open3D's exact semantics (`PointCloud::RemoveStatisticalOutliers` and
//! `RemoveRadiusOutliers`), returning the indices of the points kept.

use rayon::prelude::*;

use super::{NeighborGrid, SensingError};
use crate::math::Point3;

/// Mean distance of each point to its `k` nearest neighbours, the point itself included (at
/// distance 0) as Open3D's k-d tree returns it. Fewer than `k` points: all of them.
pub fn mean_neighbor_distances(points: &[Point3], k: usize) -> Vec<f64> {
    // Summed nearest first, as Open3D sums its sorted k-NN distances.
    NeighborGrid::for_knn(points, k)
        .map_self_knn(k, |_, nn| nn.iter().map(|(d2, _)| d2.sqrt()).sum::<f64>() / nn.len() as f64)
}

/// Statistical outlier removal, Open3D's rule: with d̄ᵢ the mean distance to the k = `nb_neighbors`
/// nearest neighbours (self included), μ = Σ_{d̄ᵢ>0} d̄ᵢ / N and σ² = Σ_{d̄ᵢ>0} (d̄ᵢ − μ)² / (N − 1)
/// over all N points (Open3D's `valid_distances` counts every point), a point is kept when
/// 0 < d̄ᵢ < μ + `std_ratio`·σ. An empty cloud gives no indices.
///
/// `nb_neighbors` ≥ 1 (Open3D default in most callers 20); `std_ratio` > 0 (commonly 2.0).
pub fn remove_statistical_outliers(
    points: &[Point3],
    nb_neighbors: usize,
    std_ratio: f64,
) -> Result<Vec<usize>, SensingError> {
    if nb_neighbors < 1 {
        return Err(SensingError::parameter("nb_neighbors", nb_neighbors, "must be ≥ 1"));
    }
    if !(std_ratio.is_finite() && std_ratio > 0.0) {
        return Err(SensingError::parameter("std_ratio", std_ratio, "must be finite and > 0"));
    }
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let avg = mean_neighbor_distances(points, nb_neighbors);
    // Serial sums in index order, like std::accumulate, so borderline points fall the same way.
    let n = avg.len() as f64;
    let mean = avg.iter().fold(0.0, |acc, &d| if d > 0.0 { acc + d } else { acc }) / n;
    let sq = avg.iter().fold(0.0, |acc, &d| if d > 0.0 { acc + (d - mean) * (d - mean) } else { acc });
    // One point gives 0/0 = NaN here, as in Open3D, and then nothing passes the test.
    let std = (sq / (n - 1.0)).sqrt();
    let threshold = mean + std_ratio * std;
    Ok((0..avg.len()).filter(|&i| avg[i] > 0.0 && avg[i] < threshold).collect())
}

/// Radius outlier removal, Open3D's rule: keep a point when more than `nb_points` points (itself
/// included) lie strictly within `radius` (m, > 0) of it.
pub fn remove_radius_outliers(points: &[Point3], nb_points: usize, radius: f64) -> Result<Vec<usize>, SensingError> {
    if nb_points < 1 {
        return Err(SensingError::parameter("nb_points", nb_points, "must be ≥ 1"));
    }
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SensingError::parameter("radius", radius, "must be finite and > 0"));
    }
    let grid = NeighborGrid::with_cell(points, radius);
    let keep: Vec<bool> = points.par_iter().map(|p| grid.count_within(p, radius) > nb_points).collect();
    Ok((0..points.len()).filter(|&i| keep[i]).collect())
}

#[cfg(test)]
mod test {
    use rand::{Rng, SeedableRng};

    use super::*;

    /// Open3D's rule written out with brute-force neighbours, nothing shared with the code above.
    fn brute_force_open3d(points: &[Point3], k: usize, std_ratio: f64) -> Vec<usize> {
        let avg: Vec<f64> = points
            .iter()
            .map(|q| {
                let mut d: Vec<f64> = points.iter().map(|p| (p - q).norm_squared()).collect();
                d.sort_by(f64::total_cmp);
                d.truncate(k);
                d.iter().map(|x| x.sqrt()).sum::<f64>() / d.len() as f64
            })
            .collect();
        let valid = avg.len() as f64;
        let mut mean = 0.0;
        for &a in &avg {
            if a > 0.0 {
                mean += a;
            }
        }
        mean /= valid;
        let mut sq = 0.0;
        for &a in &avg {
            if a > 0.0 {
                sq += (a - mean) * (a - mean);
            }
        }
        let thr = mean + std_ratio * (sq / (valid - 1.0)).sqrt();
        (0..avg.len()).filter(|&i| avg[i] > 0.0 && avg[i] < thr).collect()
    }

    #[test]
    fn statistical_removal_matches_open3d_rule_on_planted_outliers() {
        for seed in 0..4u64 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut pts: Vec<Point3> = (0..1500)
                .map(|_| {
                    let (a, b): (f64, f64) =
                        (rng.random_range(0.0..std::f64::consts::TAU), rng.random_range(-1.0..1.0));
                    Point3::new(0.1 * a.cos() * (1.0 - b * b).sqrt(), 0.1 * a.sin() * (1.0 - b * b).sqrt(), 0.1 * b)
                })
                .collect();
            let planted: Vec<usize> = (0..40).map(|_| rng.random_range(0..pts.len())).collect();
            for &i in &planted {
                pts[i] =
                    Point3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5), rng.random_range(0.35..0.5));
            }
            // Exact duplicates make d̄ = 0 for some points: Open3D drops them, and so must we.
            pts.extend(std::iter::repeat_n(Point3::new(0.0, 0.0, 0.1), 4));
            for (k, ratio) in [(20, 2.0), (8, 1.0), (50, 0.5), (3, 2.0)] {
                let ours = remove_statistical_outliers(&pts, k, ratio).unwrap();
                assert_eq!(ours, brute_force_open3d(&pts, k, ratio), "seed {seed}, k {k}, ratio {ratio}");
                // With k = 3 two planted points that happen to be close keep each other: that is the rule.
                if k >= 8 {
                    assert!(
                        planted.iter().all(|i| ours.binary_search(i).is_err()),
                        "seed {seed}, k {k}: a planted point was kept"
                    );
                }
            }
        }
    }

    #[test]
    fn edge_cases_are_well_defined() {
        assert!(remove_statistical_outliers(&[], 20, 2.0).unwrap().is_empty());
        assert!(remove_statistical_outliers(&[Point3::origin()], 20, 2.0).unwrap().is_empty());
        assert!(
            remove_statistical_outliers(&[Point3::origin()], 0, 2.0)
                .unwrap_err()
                .to_string()
                .contains("nb_neighbors = 0")
        );
        assert!(remove_radius_outliers(&[Point3::origin()], 1, -1.0).unwrap_err().to_string().contains("radius = -1"));
        let pts = [Point3::origin(), Point3::new(0.01, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)];
        assert_eq!(remove_radius_outliers(&pts, 1, 0.05).unwrap(), vec![0, 1]);
    }
}
