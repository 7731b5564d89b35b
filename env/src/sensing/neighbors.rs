//! Exact nearest-neighbour and radius queries on a uniform grid of cells.
//!
//! Points are bucketed by a counting sort on their cell (deterministic, no hashing); a k-NN
//! query visits cells in rings of growing Chebyshev radius and stops once no unvisited cell can
//! hold a closer point, so the answer is exact, not approximate.

use crate::math::Point3;

/// Largest number of cells per point the grid may allocate.
const CELLS_PER_POINT: usize = 8;

/// A uniform-grid index over a fixed set of points.
pub struct NeighborGrid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    /// `starts[c]..starts[c + 1]` are the slots of cell `c` in `order` and `sorted`.
    starts: Vec<u32>,
    order: Vec<u32>,
    sorted: Vec<[f64; 3]>,
}

impl NeighborGrid {
    /// Indexes `points` with a cell size chosen so that there are about as many cells as points.
    pub fn new(points: &[Point3]) -> NeighborGrid {
        let (lo, hi) = bounds(points);
        let ext: Vec<f64> = (0..3).map(|a| hi[a] - lo[a]).collect();
        let max_ext = ext.iter().cloned().fold(0.0, f64::max).max(1e-9);
        // Flat clouds (a table top) would give a zero volume; floor each extent at 0.1 % of the largest.
        let vol: f64 = ext.iter().map(|e| e.max(max_ext * 1e-3)).product();
        let cell = (vol / points.len().max(1) as f64).cbrt();
        Self::with_cell(points, cell)
    }

    /// Indexes `points` with cells of edge `cell` (m, > 0), enlarged if the grid would be huge.
    pub fn with_cell(points: &[Point3], cell: f64) -> NeighborGrid {
        let (lo, hi) = bounds(points);
        let max_cells = (CELLS_PER_POINT * points.len()).max(1);
        let mut cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
        let dims = loop {
            let d: [usize; 3] = std::array::from_fn(|a| (((hi[a] - lo[a]) / cell).floor() as usize + 1).min(1 << 20));
            if d[0] * d[1] * d[2] <= max_cells {
                break d;
            }
            cell *= 1.25;
        };
        let mut grid = NeighborGrid {
            lo,
            cell,
            dims,
            starts: vec![0; dims[0] * dims[1] * dims[2] + 1],
            order: vec![],
            sorted: vec![],
        };
        let keys: Vec<usize> = points.iter().map(|p| grid.cell_index(&grid.cell_of(p))).collect();
        for &k in &keys {
            grid.starts[k + 1] += 1;
        }
        for c in 0..grid.starts.len() - 1 {
            grid.starts[c + 1] += grid.starts[c];
        }
        let mut fill = grid.starts.clone();
        grid.order = vec![0; points.len()];
        grid.sorted = vec![[0.0; 3]; points.len()];
        for (i, &k) in keys.iter().enumerate() {
            let slot = fill[k] as usize;
            fill[k] += 1;
            grid.order[slot] = i as u32;
            grid.sorted[slot] = [points[i].x, points[i].y, points[i].z];
        }
        grid
    }

    fn cell_of(&self, p: &Point3) -> [i64; 3] {
        let q = [p.x, p.y, p.z];
        std::array::from_fn(|a| (((q[a] - self.lo[a]) / self.cell).floor() as i64).clamp(0, self.dims[a] as i64 - 1))
    }

    fn cell_index(&self, c: &[i64; 3]) -> usize {
        (c[2] as usize * self.dims[1] + c[1] as usize) * self.dims[0] + c[0] as usize
    }

    /// Calls `f(squared distance, point index)` for every point in cell `c` (if inside the grid).
    fn visit_cell(&self, q: &[f64; 3], c: [i64; 3], f: &mut impl FnMut(f64, u32)) {
        if (0..3).any(|a| c[a] < 0 || c[a] >= self.dims[a] as i64) {
            return;
        }
        let k = self.cell_index(&c);
        for s in self.starts[k] as usize..self.starts[k + 1] as usize {
            let p = &self.sorted[s];
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            f(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], self.order[s]);
        }
    }

    /// The `k` nearest indexed points to `q` as (squared distance, index), nearest first, written
    /// to `out`. A query at an indexed point finds that point itself at distance 0.
    pub fn knn(&self, q: &Point3, k: usize, out: &mut Vec<(f64, u32)>) {
        out.clear();
        if k == 0 || self.order.is_empty() {
            return;
        }
        let qa = [q.x, q.y, q.z];
        let c = self.cell_of(q);
        // Distance from q to the nearest face of its own cell: the slack of the ring bound.
        let gap = (0..3)
            .map(|a| {
                let lo = self.lo[a] + c[a] as f64 * self.cell;
                (qa[a] - lo).min(lo + self.cell - qa[a]).max(0.0)
            })
            .fold(f64::INFINITY, f64::min);
        let max_ring = *self.dims.iter().max().unwrap() as i64;
        for r in 0..=max_ring {
            for dz in -r..=r {
                for dy in -r..=r {
                    let shell = dz.abs() == r || dy.abs() == r;
                    let mut dx = -r;
                    while dx <= r {
                        self.visit_cell(&qa, [c[0] + dx, c[1] + dy, c[2] + dz], &mut |d2, i| {
                            push_nearest(out, k, d2, i)
                        });
                        dx += if shell || r == 0 { 1 } else { 2 * r };
                    }
                }
            }
            if out.len() == k {
                let bound = r as f64 * self.cell + gap;
                if out[k - 1].0 <= bound * bound {
                    break;
                }
            }
        }
    }

    /// Number of indexed points strictly closer than `radius` to `q` (the point itself included).
    pub fn count_within(&self, q: &Point3, radius: f64) -> usize {
        let qa = [q.x, q.y, q.z];
        let r2 = radius * radius;
        let reach = (radius / self.cell).ceil() as i64;
        let c = self.cell_of(q);
        let mut n = 0;
        for dz in -reach..=reach {
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    self.visit_cell(&qa, [c[0] + dx, c[1] + dy, c[2] + dz], &mut |d2, _| n += (d2 < r2) as usize);
                }
            }
        }
        n
    }
}

/// Inserts (d2, i) into the sorted best-`k` list `out` if it is among the `k` nearest so far.
fn push_nearest(out: &mut Vec<(f64, u32)>, k: usize, d2: f64, i: u32) {
    if out.len() == k {
        if d2 >= out[k - 1].0 {
            return;
        }
        out.pop();
    }
    let at = out.partition_point(|e| e.0 <= d2);
    out.insert(at, (d2, i));
}

fn bounds(points: &[Point3]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    if points.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    (lo, hi)
}

#[cfg(test)]
mod test {
    use rand::{Rng, SeedableRng};

    use super::*;

    #[test]
    fn knn_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // A dense plane plus a few far points: exercises empty cells and long ring searches.
        let mut pts: Vec<Point3> =
            (0..3000).map(|_| Point3::new(rng.random_range(0.0..1.0), rng.random_range(0.0..1.0), 0.0)).collect();
        pts.extend((0..30).map(|_| {
            Point3::new(rng.random_range(-1.0..2.0), rng.random_range(-1.0..2.0), rng.random_range(0.0..1.0))
        }));
        let grid = NeighborGrid::new(&pts);
        let mut out = Vec::new();
        for (qi, q) in pts.iter().enumerate().step_by(37) {
            grid.knn(q, 12, &mut out);
            let mut brute: Vec<f64> = pts.iter().map(|p| (p - q).norm_squared()).collect();
            brute.sort_by(f64::total_cmp);
            for (j, (d2, _)) in out.iter().enumerate() {
                assert_eq!(*d2, brute[j], "query {qi}, neighbour {j}");
            }
            let n = grid.count_within(q, 0.05);
            assert_eq!(n, brute.iter().filter(|&&d| d < 0.05 * 0.05).count(), "radius count at {qi}");
        }
    }
}
