//! Exact nearest-neighbour and radius queries on a uniform grid of cells.
//!
//! Points are bucketed by a counting sort on their cell (deterministic, no hashing); a k-NN
//! query visits cells in rings of growing Chebyshev radius and stops once no unvisited cell can
//! hold a closer point, so the answer is exact, not approximate.
//!
//! The all-points form ([`NeighborGrid::map_self_knn`]) works a cell at a time: every point of a
//! cell shares the same 3×3×3 block of candidates (nine contiguous runs of the sorted points),
//! then, for the few points whose k-th neighbour could lie outside it, the 5×5×5 block, and
//! last a ring search on a coarse grid. Ties are broken by point index, so the neighbour set is
//! unique.

use rayon::prelude::*;

use crate::math::Point3;

/// Largest number of cells per point the grid may allocate.
const CELLS_PER_POINT: usize = 8;
/// Squared slack on the last answer's k-th distance: the second selection radius a query tries,
/// after that distance itself and before the block's whole certified reach.
const HINT_SLACK2: f64 = 1.5;
/// Points whose k-th neighbour distance [`NeighborGrid::for_knn`] measures to size its cells.
const KNN_SAMPLES: usize = 64;
/// Cell edge over the median k-th neighbour distance: from 1 up, a median point's answer always
/// lies in its 3×3×3 block; larger means more candidates per point, smaller more ring searches.
const KNN_CELL_FACTOR: f64 = 1.25;

/// A uniform-grid index over a fixed set of points.
pub struct NeighborGrid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    /// `starts[c]..starts[c + 1]` are the slots of cell `c` in `order` and `sorted`.
    starts: Vec<u32>,
    order: Vec<u32>,
    sorted: Vec<[f64; 3]>,
    /// A grid of the same points with about one cell per point, for the ring searches of
    /// [`Self::map_self_knn`]'s isolated points (fine cells would make their rings long).
    coarse: Option<Box<NeighborGrid>>,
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

    /// Indexes `points` for `k`-nearest-neighbour queries among themselves: the cell edge is about
    /// the typical k-th neighbour distance (measured on a sample), so that a point's 3×3×3 block
    /// of cells nearly always holds its answer, whatever the cloud's shape (surface or volume).
    pub fn for_knn(points: &[Point3], k: usize) -> NeighborGrid {
        let coarse = NeighborGrid::new(points);
        if points.len() <= k || k == 0 {
            return coarse;
        }
        let step = (points.len() / KNN_SAMPLES).max(1);
        let mut buf = Vec::new();
        let mut kth: Vec<f64> = points
            .iter()
            .step_by(step)
            .map(|p| {
                coarse.knn(p, k, &mut buf);
                buf.last().map_or(0.0, |e| e.0.sqrt())
            })
            .collect();
        kth.sort_by(f64::total_cmp);
        let typical = kth[kth.len() / 2];
        if !(typical.is_finite() && typical > 0.0) {
            return coarse;
        }
        let mut grid = Self::with_cell(points, KNN_CELL_FACTOR * typical);
        grid.coarse = Some(Box::new(coarse));
        grid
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
            coarse: None,
        };
        let keys: Vec<usize> = points.iter().map(|p| grid.cell_index(&grid.cell_of(p))).collect();
        (grid.starts, grid.order) = counting_sort(&keys, grid.starts.len() - 1);
        grid.sorted =
            grid.order.iter().map(|&i| [points[i as usize].x, points[i as usize].y, points[i as usize].z]).collect();
        grid
    }

    /// The cell coordinates of linear cell index `c`.
    fn coords(&self, c: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [c % nx, (c / nx) % ny, c / (nx * ny)]
    }

    /// Distance from `q` to the nearest face of its cell `cell`: the slack of a block's bound.
    fn margin(&self, q: &[f64; 3], cell: [usize; 3]) -> f64 {
        (0..3)
            .map(|a| {
                let lo = self.lo[a] + cell[a] as f64 * self.cell;
                (q[a] - lo).min(lo + self.cell - q[a]).max(0.0)
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn cell_of(&self, p: &Point3) -> [i64; 3] {
        let q = [p.x, p.y, p.z];
        // Truncation, not floor: they differ only below zero, which the clamp maps to 0 either
        // way, and on baseline x86-64 `floor` is a library call.
        std::array::from_fn(|a| (((q[a] - self.lo[a]) / self.cell) as i64).clamp(0, self.dims[a] as i64 - 1))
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
        let gap = self.margin(&qa, c.map(|x| x as usize));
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
                // Strict: a point just outside the rings at exactly this distance could win a tie.
                if out[k - 1].0 < bound * bound {
                    return;
                }
            }
        }
    }

    /// `f(i, neighbours)` for every indexed point i, with its `k` nearest indexed points (itself
    /// first, at distance 0) as (squared distance, index), nearest first; run in parallel, the
    /// results returned in point order. The same neighbours as [`Self::knn`], found faster.
    pub fn map_self_knn<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Copy + Send + Sync,
        F: Fn(usize, &[(f64, u32)]) -> T + Sync,
    {
        let cells = self.starts.len() - 1;
        let by_slot: Vec<T> = (0..cells)
            .into_par_iter()
            .with_min_len(64)
            .filter(|&c| self.starts[c] < self.starts[c + 1])
            .map_init(Search::default, |search, c| {
                search.near.gather(self, c, 1);
                search.far_cell = None;
                (self.starts[c] as usize..self.starts[c + 1] as usize)
                    .map(|s| {
                        self.block_knn(s, c, search, k);
                        f(self.order[s] as usize, &search.found)
                    })
                    .collect::<Vec<T>>()
            })
            .flatten_iter()
            .collect();
        let mut slot_of = vec![0u32; self.order.len()];
        for (s, &i) in self.order.iter().enumerate() {
            slot_of[i as usize] = s as u32;
        }
        slot_of.iter().map(|&s| by_slot[s as usize]).collect()
    }

    /// The `k` nearest neighbours of the point in slot `s` (of cell `c`) into `search.found`:
    /// from the cell's 3×3×3 block when that provably holds them, else from its 5×5×5 block
    /// (gathered once per cell, on first need), else by the ring search on the coarse grid.
    fn block_knn(&self, s: usize, c: usize, search: &mut Search, k: usize) {
        let q = self.sorted[s];
        let gap = self.margin(&q, self.coords(c));
        search.found.clear();
        if k == 0 {
            return;
        }
        // Every point outside a block of reach r is at least r cells plus q's margin in its own
        // cell away, so only candidates nearer than that can be certified.
        let hint = search.hint;
        if search.near.select(q, (self.cell + gap).powi(2), hint, k, &mut search.found) {
            search.hint = search.found[k - 1].0;
            return;
        }
        if search.far_cell != Some(c) {
            search.far.gather(self, c, 2);
            search.far_cell = Some(c);
        }
        if search.far.select(q, (2.0 * self.cell + gap).powi(2), hint, k, &mut search.found) {
            return;
        }
        // Isolated points: on the coarse grid their long ring search visits far fewer cells.
        self.coarse.as_deref().unwrap_or(self).knn(&Point3::new(q[0], q[1], q[2]), k, &mut search.found);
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

/// Per-task state of [`NeighborGrid::map_self_knn`]: the current cell's blocks and the answer.
#[derive(Default)]
struct Search {
    near: Block,
    far: Block,
    /// The cell whose 5×5×5 block `far` holds, if any.
    far_cell: Option<usize>,
    /// A guess at the next answer's k-th squared distance (the last one's, with slack).
    hint: f64,
    found: Vec<(f64, u32)>,
}

/// The points of a block of cells around one cell, copied out as columns.
#[derive(Default)]
struct Block {
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    ids: Vec<u32>,
    /// Squared distances of the candidates to the current query.
    d2: Vec<f64>,
    /// Slots of the candidates in reach of the current query.
    slots: Vec<u32>,
    keys: Vec<u128>,
}

impl Block {
    /// Copies out the points of the cells within `reach` cells of cell `c` (per axis): runs of
    /// 2·reach + 1 cells along x, each contiguous in the grid's sorted order.
    fn gather(&mut self, grid: &NeighborGrid, c: usize, reach: usize) {
        let [nx, ny, nz] = grid.dims;
        let [cx, cy, cz] = grid.coords(c);
        let (x0, x1) = (cx.saturating_sub(reach), (cx + reach).min(nx - 1));
        self.xs.clear();
        self.ys.clear();
        self.zs.clear();
        self.ids.clear();
        for z in cz.saturating_sub(reach)..=(cz + reach).min(nz - 1) {
            for y in cy.saturating_sub(reach)..=(cy + reach).min(ny - 1) {
                let row = (z * ny + y) * nx;
                let run = grid.starts[row + x0] as usize..grid.starts[row + x1 + 1] as usize;
                for p in &grid.sorted[run.clone()] {
                    self.xs.push(p[0]);
                    self.ys.push(p[1]);
                    self.zs.push(p[2]);
                }
                self.ids.extend_from_slice(&grid.order[run]);
            }
        }
    }

    /// The `k` nearest of the block's points to `q` into `found`, nearest first, when at least
    /// `k` of them are nearer than √`bound2` (the block's certified reach); false otherwise.
    /// `hint2` (a guess at the k-th squared distance) only narrows the selection: when k
    /// candidates lie within it, they are the k nearest, since every other point is farther.
    fn select(&mut self, q: [f64; 3], bound2: f64, hint2: f64, k: usize, found: &mut Vec<(f64, u32)>) -> bool {
        // Distances first, in a pass the compiler vectorizes; counting and compacting in the same
        // loop would make it scalar, and this loop is most of a k-NN query.
        let n = self.xs.len();
        self.d2.resize(n, 0.0);
        for (((d2, x), y), z) in self.d2.iter_mut().zip(&self.xs).zip(&self.ys).zip(&self.zs) {
            let d = [x - q[0], y - q[1], z - q[2]];
            *d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        }
        let within = |r2: f64| self.d2.iter().map(|&d| (d < r2) as usize).sum::<usize>();
        // The tighter the reach, the fewer candidates to select from; counting is cheap.
        let Some(reach) =
            [hint2, hint2 * HINT_SLACK2, bound2].into_iter().map(|r| r.min(bound2)).find(|&r| within(r) >= k)
        else {
            return false;
        };
        // Branch-free compaction of the slots in reach: every slot is written, and the write
        // position only advances for those in reach.
        self.slots.resize(n, 0);
        let mut m = 0;
        for (j, &d) in self.d2.iter().enumerate() {
            self.slots[m] = j as u32;
            m += (d < reach) as usize;
        }
        // A non-negative f64's bits order like the number, so bits << 32 | index orders as the
        // neighbours do (distance, then index): one integer comparison is all that selecting
        // and sorting need.
        self.keys.clear();
        self.keys.extend(
            self.slots[..m]
                .iter()
                .map(|&j| (self.d2[j as usize].to_bits() as u128) << 32 | self.ids[j as usize] as u128),
        );
        let near = &mut self.keys[..m];
        if m > k {
            near.select_nth_unstable(k - 1);
        }
        let near = &mut near[..k];
        near.sort_unstable();
        found.clear();
        found.extend(near.iter().map(|&key| (f64::from_bits((key >> 32) as u64), key as u32)));
        true
    }
}

/// A stable counting sort of item indices by `keys` (each < `buckets`): `starts[b]..starts[b + 1]`
/// are bucket b's slots in `order`, and `order` lists item indices, ascending within a bucket.
pub(crate) fn counting_sort(keys: &[usize], buckets: usize) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; buckets + 1];
    for &k in keys {
        starts[k + 1] += 1;
    }
    for b in 0..buckets {
        starts[b + 1] += starts[b];
    }
    let mut fill = starts.clone();
    let mut order = vec![0u32; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        order[fill[k] as usize] = i as u32;
        fill[k] += 1;
    }
    (starts, order)
}

/// Inserts (d2, i) into the sorted best-`k` list `out` if it is among the `k` nearest so far
/// (ordered by distance, then index).
fn push_nearest(out: &mut Vec<(f64, u32)>, k: usize, d2: f64, i: u32) {
    if out.len() == k {
        if !nearer(&(d2, i), &out[k - 1]) {
            return;
        }
        out.pop();
    }
    let at = out.partition_point(|e| nearer(e, &(d2, i)));
    out.insert(at, (d2, i));
}

/// The neighbour order: by squared distance, ties by point index.
fn nearer(a: &(f64, u32), b: &(f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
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

    #[test]
    fn all_points_knn_of_degenerate_clouds_is_defined() {
        let none: Vec<Point3> = Vec::new();
        assert!(NeighborGrid::for_knn(&none, 5).map_self_knn(5, |_, nn| nn.len()).is_empty());
        // Fewer points than k: every point gets all of them.
        let few = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 2.0, 0.0)];
        assert_eq!(NeighborGrid::for_knn(&few, 5).map_self_knn(5, |_, nn| nn.len()), vec![3, 3, 3]);
        // All in one spot: every neighbour at distance 0, the lowest indices first.
        let same = vec![Point3::new(0.1, 0.2, 0.3); 40];
        let got = NeighborGrid::for_knn(&same, 4).map_self_knn(4, |_, nn| [nn[0].1, nn[3].1, nn[3].0.to_bits() as u32]);
        assert!(got.iter().all(|g| *g == [0, 3, 0]), "{got:?}");
    }

    #[test]
    fn all_points_knn_equals_brute_force_with_index_ties() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // A cylinder wall (a surface cloud), planted far points, and exact duplicates (ties).
        let mut pts: Vec<Point3> = (0..4000)
            .map(|_| {
                let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                Point3::new(0.03 * a.cos(), 0.03 * a.sin(), rng.random_range(0.0..0.1))
            })
            .collect();
        pts.extend((0..20).map(|_| Point3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5), 0.3)));
        pts.extend(pts[..50].to_vec());
        for k in [1, 8, 20] {
            let grid = NeighborGrid::for_knn(&pts, k);
            let fast: Vec<[(f64, u32); 2]> = grid.map_self_knn(k, |i, nn| {
                assert_eq!(nn.len(), k, "point {i}");
                [nn[0], nn[k - 1]]
            });
            for (i, q) in pts.iter().enumerate().step_by(13) {
                let mut brute: Vec<(f64, u32)> =
                    pts.iter().enumerate().map(|(j, p)| ((p - q).norm_squared(), j as u32)).collect();
                brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                assert_eq!(fast[i], [brute[0], brute[k - 1]], "k {k}, point {i}");
            }
        }
    }
}
