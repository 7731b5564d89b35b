//! Exact pinhole rasterization of an indexed triangle soup: for every pixel centre, the nearest
//! triangle its camera ray crosses and the z-depth of that crossing.
//!
//! Every ray of a pinhole view starts at the camera centre, so "the ray of pixel (u, v) crosses
//! triangle T" is the same statement as "(u, v) lies inside T's projection", and the depth of
//! the crossing follows in closed form from T's plane: 1/z is affine in (u, v). That makes this
//! ray casting without a search structure. The inside tests run in f64 on per-vertex projections
//! that neighbouring triangles share bit for bit, each edge's function is computed once from its
//! lower-numbered vertex, and a top-left rule settles pixel centres exactly on an edge, so a
//! centre on a shared edge belongs to exactly one of the two triangles (no cracks, no double
//! hits). Triangles that reach behind [`MIN_DEPTH`] cannot be projected; their pixels are
//! decided by an exact ray–triangle test instead.
//!
//! Work is split into bands of image rows, in parallel with rayon; each band visits its
//! triangles in index order, so the output does not depend on the thread count.

use rayon::prelude::*;

use super::Camera;
use crate::math::Point3;

/// Surfaces closer to the camera plane than this (m) are not seen; it keeps projections finite.
pub const MIN_DEPTH: f64 = 1e-4;

/// Image rows per parallel band.
const BAND: usize = 8;

/// Triangles whose pixel rectangle is narrower than this test every pixel of a row instead of
/// bounding the row's span first.
const NARROW: usize = 8;

/// Triangles per set-up chunk, as a power of two (bin entries pack chunk and slot in a u32).
const CHUNK_BITS: usize = 12;

/// `Raster::triangle` of pixels that see nothing.
pub(crate) const NO_HIT: u32 = u32::MAX;

/// Per pixel (row-major): the z-depth of the first surface (0 = none) and its triangle.
pub(crate) struct Raster {
    pub depth: Vec<f32>,
    pub triangle: Vec<u32>,
}

/// One edge's inside test: E(u, v) = a·u + (b·v + c) > 0, or = 0 when the edge is closed
/// (top-left). Neighbours hold the same edge with every coefficient negated, which is exact.
#[derive(Clone, Copy)]
struct Edge {
    a: f64,
    b: f64,
    c: f64,
    /// E must exceed this: 0 for an open edge, and for a closed one the negative number nearest
    /// zero, since no f64 lies between it and 0, E > it is exactly E ≥ 0. One comparison per
    /// edge instead of two.
    floor: f64,
}

/// [`Edge::floor`] of a closed edge.
const CLOSED: f64 = -f64::from_bits(1);

impl Edge {
    /// The edge function of the segment lo → hi: positive to its left in image coordinates.
    fn through(lo: [f64; 2], hi: [f64; 2]) -> Edge {
        let (dx, dy) = (hi[0] - lo[0], hi[1] - lo[1]);
        Edge { a: -dy, b: dx, c: dy * lo[0] - dx * lo[1], floor: 0.0 }
    }

    fn flipped(self, flip: bool) -> Edge {
        if flip { Edge { a: -self.a, b: -self.b, c: -self.c, floor: self.floor } } else { self }
    }

    /// `row` is b·v + c for the pixel row. The callers combine edges without short-circuits:
    /// whether a pixel of a small triangle is inside is a coin toss, so a branch per edge would
    /// mostly mispredict.
    #[inline(always)]
    fn inside(&self, u: f64, row: f64) -> bool {
        self.a * u + row > self.floor
    }
}

/// Inclusive pixel rectangle.
#[derive(Clone, Copy)]
struct Rect {
    u0: usize,
    u1: usize,
    v0: usize,
    v1: usize,
}

/// What one triangle needs to cover its pixels.
enum Prim {
    /// Entirely in front of [`MIN_DEPTH`]: edge tests plus the inverse-depth plane
    /// 1/z = w[0]·u + (w[1]·v + w[2]).
    Flat { edges: [Edge; 3], w: [f64; 3], rect: Rect, tri: u32 },
    /// Partly behind it: camera-frame corners for a ray–triangle test per pixel.
    Near { q: [[f64; 3]; 3], rect: Rect, tri: u32 },
}

impl Prim {
    fn rect(&self) -> Rect {
        match self {
            Prim::Flat { rect, .. } | Prim::Near { rect, .. } => *rect,
        }
    }
}

/// The camera's pinhole and world-to-camera transform, in f64.
struct View {
    rot: [[f64; 3]; 3],
    eye: [f64; 3],
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: usize,
    height: usize,
}

impl View {
    fn new(camera: &Camera) -> View {
        let r = camera.extrinsics.rotation.to_rotation_matrix();
        let m = r.matrix();
        let eye = camera.position();
        let k = camera.intrinsics;
        View {
            // Rows of Rᵀ: world-to-camera rotation.
            rot: std::array::from_fn(|i| std::array::from_fn(|j| m[(j, i)])),
            eye: [eye.x, eye.y, eye.z],
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            width: k.width,
            height: k.height,
        }
    }

    fn to_camera(&self, p: &Point3) -> [f64; 3] {
        let d = [p.x - self.eye[0], p.y - self.eye[1], p.z - self.eye[2]];
        std::array::from_fn(|i| self.rot[i][0] * d[0] + self.rot[i][1] * d[1] + self.rot[i][2] * d[2])
    }

    fn project(&self, q: &[f64; 3]) -> [f64; 2] {
        [self.fx * q[0] / q[2] + self.cx, self.fy * q[1] / q[2] + self.cy]
    }

    /// Pixels whose centres lie in [lo, hi], or `None` if that misses the image.
    fn rect(&self, lo: [f64; 2], hi: [f64; 2]) -> Option<Rect> {
        let (wm, hm) = ((self.width - 1) as f64, (self.height - 1) as f64);
        // Clamped to the image first, so that ceil and floor reduce to truncation (x ≥ 0): on
        // baseline x86-64 `f64::ceil` is a library call, a cost per triangle per view.
        let (u0, u1) = (ceil_non_negative(lo[0].max(0.0)), hi[0].min(wm));
        let (v0, v1) = (ceil_non_negative(lo[1].max(0.0)), hi[1].min(hm));
        // Written so that NaN bounds also give `None`; u0, v0 ≥ 0, so passing keeps u1, v1 ≥ 0.
        if !(u0 <= u1 && v0 <= v1) {
            return None;
        }
        // Through i64, which converts in one instruction (all four are in 0..2¹⁵).
        let px = |x: f64| x as i64 as usize;
        Some(Rect { u0: px(u0), u1: px(u1), v0: px(v0), v1: px(v1) })
    }
}

/// ⌈x⌉ for 0 ≤ x < 2⁵³, by truncation (through i64: one instruction each way, where u64 takes
/// several).
fn ceil_non_negative(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t < x { t + 1.0 } else { t }
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Ray parameter t of the crossing of `origin + t·dir` with triangle `q` (either side), if any.
pub(crate) fn ray_triangle(origin: &[f64; 3], dir: &[f64; 3], q: &[[f64; 3]; 3]) -> Option<f64> {
    let (e1, e2) = (sub(&q[1], &q[0]), sub(&q[2], &q[0]));
    let p = cross(dir, &e2);
    let det = dot(&e1, &p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(origin, &q[0]);
    let b1 = dot(&s, &p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let r = cross(&s, &e1);
    let b2 = dot(dir, &r) * inv;
    if !(b2 >= 0.0 && b1 + b2 <= 1.0) {
        return None;
    }
    Some(dot(&e2, &r) * inv)
}

/// Sets up triangle `tri` (corners `ids`) for the view, or `None` if no pixel can see it.
/// With `cull`, a triangle whose outward (counter-clockwise) side faces away from the camera is
/// dropped: the caller knows it cannot be the first surface any ray meets.
fn setup(view: &View, cam: &[[f64; 3]], screen: &[[f64; 2]], ids: [u32; 3], tri: u32, cull: bool) -> Option<Prim> {
    let q = ids.map(|i| cam[i as usize]);
    // The triangle's plane n·p = k; the camera centre (the origin) is on its outward side iff k < 0.
    let n = cross(&sub(&q[1], &q[0]), &sub(&q[2], &q[0]));
    let k = dot(&n, &q[0]);
    if cull && k > 0.0 {
        return None;
    }
    let zmin = q[0][2].min(q[1][2]).min(q[2][2]);
    let zmax = q[0][2].max(q[1][2]).max(q[2][2]);
    // Corners are finite (checked when indexed), so these comparisons see no NaN.
    if zmax < MIN_DEPTH {
        return None;
    }
    if zmin < MIN_DEPTH {
        // Clip to z ≥ MIN_DEPTH only to bound the pixels; the per-pixel test is exact anyway.
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for k in 0..3 {
            let (a, b) = (q[k], q[(k + 1) % 3]);
            let mut add = |p: [f64; 3]| {
                let s = view.project(&p);
                for i in 0..2 {
                    lo[i] = lo[i].min(s[i]);
                    hi[i] = hi[i].max(s[i]);
                }
            };
            if a[2] >= MIN_DEPTH {
                add(a);
            }
            if (a[2] >= MIN_DEPTH) != (b[2] >= MIN_DEPTH) {
                let t = (MIN_DEPTH - a[2]) / (b[2] - a[2]);
                add([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), MIN_DEPTH]);
            }
        }
        return Some(Prim::Near { q, rect: view.rect(lo, hi)?, tri });
    }
    let s = ids.map(|i| screen[i as usize]);
    let lo = [s[0][0].min(s[1][0]).min(s[2][0]), s[0][1].min(s[1][1]).min(s[2][1])];
    let hi = [s[0][0].max(s[1][0]).max(s[2][0]), s[0][1].max(s[1][1]).max(s[2][1])];
    let rect = view.rect(lo, hi)?;
    // Edge k runs from corner k to corner k + 1; its function comes from the lower vertex id.
    let edges: [Edge; 3] = std::array::from_fn(|k| {
        let (i, j) = (ids[k], ids[(k + 1) % 3]);
        if i < j {
            Edge::through(screen[i as usize], screen[j as usize])
        } else {
            Edge::through(screen[j as usize], screen[i as usize]).flipped(true)
        }
    });
    // Twice the signed area, from the edge opposite corner 2.
    let area = edges[0].a * s[2][0] + (edges[0].b * s[2][1] + edges[0].c);
    if !(area != 0.0 && area.is_finite()) || ids[0] == ids[1] || ids[1] == ids[2] || ids[2] == ids[0] {
        return None;
    }
    let edges = edges.map(|e| {
        let e = e.flipped(area < 0.0);
        let closed = e.a > 0.0 || (e.a == 0.0 && e.b > 0.0);
        Edge { floor: if closed { CLOSED } else { 0.0 }, ..e }
    });
    // 1/z on the plane along the pixel ray ((u − cx)/fx, (v − cy)/fy, 1).
    if !(k != 0.0 && k.is_finite()) {
        return None;
    }
    let (a, b) = (n[0] / view.fx, n[1] / view.fy);
    let w = [a / k, b / k, (n[2] - a * view.cx - b * view.cy) / k];
    Some(Prim::Flat { edges, w, rect, tri })
}

/// Columns of one row: `outer` holds every pixel that can pass all three edge tests (a pixel
/// of slack on each side, so that rounding in the division never hides one), and `inner`
/// (possibly empty) holds pixels at least a pixel inside every edge, which pass for certain.
struct Span {
    outer: (i64, i64),
    inner: (i64, i64),
}

/// The [`Span`] of a row within `rect`, or `None` if no pixel of it can be inside.
#[inline]
fn span(edges: &[Edge; 3], rows: &[f64; 3], rect: &Rect) -> Option<Span> {
    let (mut lo, mut hi) = (rect.u0 as i64, rect.u1 as i64);
    let (mut ilo, mut ihi) = (lo, hi);
    for (e, &r) in edges.iter().zip(rows) {
        // a·u + r ≥ 0  ⇔  u ≥ −r/a (a > 0) or u ≤ −r/a (a < 0). A bound far outside the image
        // (a nearly horizontal edge) is too coarse to trust, so it only limits `outer` loosely
        // and makes `inner` empty.
        let x = -r / e.a;
        let trusted = x.abs() < 1e6;
        if e.a > 0.0 && trusted {
            // trunc(x) − 2 ≤ x − 1 and trunc(x) + 2 ≥ x + 1.
            lo = lo.max(x as i64 - 2);
            ilo = ilo.max(x as i64 + 2);
        } else if e.a < 0.0 && trusted {
            hi = hi.min(x as i64 + 2);
            ihi = ihi.min(x as i64 - 2);
        } else if e.a == 0.0 && r < 0.0 {
            return None;
        } else if !(e.a == 0.0 && r > 0.0) {
            (ilo, ihi) = (1, 0);
        }
    }
    (lo <= hi).then_some(Span { outer: (lo, hi), inner: (ilo.max(lo), ihi.min(hi)) })
}

/// Rasterizes the triangles (corners index `vertices`, world frame) in `camera`'s view. Only
/// surfaces with z in [`MIN_DEPTH`], `max_depth`) are seen. `cull(t)` says whether triangle t
/// may be dropped when it faces away from the camera.
pub(crate) fn rasterize(
    vertices: &[Point3],
    triangles: &[[u32; 3]],
    camera: &Camera,
    max_depth: f64,
    cull: impl Fn(usize) -> bool + Sync,
) -> Raster {
    let view = View::new(camera);
    let (w, h) = (view.width, view.height);
    let cam: Vec<[f64; 3]> = vertices.par_iter().with_min_len(4096).map(|p| view.to_camera(p)).collect();
    let screen: Vec<[f64; 2]> = cam.par_iter().with_min_len(4096).map(|q| view.project(q)).collect();
    // Set up in chunks that each keep their own list: one filtered list of all triangles would be
    // gathered from the threads' pieces by copying megabytes. A bin entry is chunk << CHUNK_BITS | slot.
    let chunks: Vec<Vec<Prim>> = triangles
        .par_chunks(1 << CHUNK_BITS)
        .enumerate()
        .map(|(c, ids)| {
            let t0 = c << CHUNK_BITS;
            let setup = |(j, ids): (usize, &[u32; 3])| setup(&view, &cam, &screen, *ids, (t0 + j) as u32, cull(t0 + j));
            ids.iter().enumerate().filter_map(setup).collect()
        })
        .collect();
    let prim = |e: u32| &chunks[(e >> CHUNK_BITS) as usize][(e & ((1 << CHUNK_BITS) - 1)) as usize];
    let bands = h.div_ceil(BAND);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (c, chunk) in chunks.iter().enumerate() {
        for (j, p) in chunk.iter().enumerate() {
            let r = p.rect();
            for bin in &mut bins[r.v0 / BAND..=r.v1 / BAND] {
                bin.push(((c << CHUNK_BITS) | j) as u32);
            }
        }
    }
    let mut depth = vec![0f32; w * h];
    let mut triangle = vec![NO_HIT; w * h];
    let far = 1.0 / max_depth;
    depth.par_chunks_mut(BAND * w).zip(triangle.par_chunks_mut(BAND * w)).zip(&bins).enumerate().for_each(
        |(band, ((dout, tout), bin))| {
            let top = band * BAND;
            let bottom = top + dout.len() / w - 1;
            // Nearest inverse depth so far; starting at 1/max_depth also enforces the far limit.
            let mut best = vec![far; dout.len()];
            for &pi in bin {
                match prim(pi) {
                    Prim::Flat { edges, w: plane, rect, tri } => {
                        for v in rect.v0.max(top)..=rect.v1.min(bottom) {
                            // Pixel coordinates fit u32 (validated sizes), which converts in one step.
                            let vf = v as u32 as f64;
                            let rows = edges.map(|e| e.b * vf + e.c);
                            let wrow = plane[1] * vf + plane[2];
                            let o = (v - top) * w;
                            // `uf` is the pixel's u as f64, kept alongside: converting a usize costs
                            // more than the edge tests. Selects instead of branches, as in `Edge::inside`.
                            let test = |uf: f64, b: &mut f64, t: &mut u32| {
                                let iw = plane[0] * uf + wrow;
                                let hit = edges[0].inside(uf, rows[0])
                                    & edges[1].inside(uf, rows[1])
                                    & edges[2].inside(uf, rows[2])
                                    & (iw > *b);
                                *b = if hit { iw } else { *b };
                                *t = if hit { *tri } else { *t };
                            };
                            // A few pixels wide (most triangles of a fine mesh): testing each pixel
                            // costs less than the span's three divisions.
                            if rect.u1 - rect.u0 < NARROW {
                                let row = o + rect.u0..=o + rect.u1;
                                let mut uf = rect.u0 as u32 as f64;
                                for (b, t) in best[row.clone()].iter_mut().zip(&mut tout[row]) {
                                    test(uf, b, t);
                                    uf += 1.0;
                                }
                                continue;
                            }
                            let Some(sp) = span(edges, &rows, rect) else { continue };
                            let (lo, hi) = sp.outer;
                            let (ilo, ihi) = if sp.inner.0 <= sp.inner.1 { sp.inner } else { (hi + 1, hi) };
                            for u in lo..ilo.min(hi + 1) {
                                test(u as f64, &mut best[o + u as usize], &mut tout[o + u as usize]);
                            }
                            // Certainly inside: only the depth test is left.
                            if ilo <= ihi {
                                let (b, t) = (
                                    &mut best[o + ilo as usize..=o + ihi as usize],
                                    &mut tout[o + ilo as usize..=o + ihi as usize],
                                );
                                let mut uf = ilo as f64;
                                for (bk, tk) in b.iter_mut().zip(t.iter_mut()) {
                                    let iw = plane[0] * uf + wrow;
                                    if iw > *bk {
                                        *bk = iw;
                                        *tk = *tri;
                                    }
                                    uf += 1.0;
                                }
                            }
                            for u in (ihi + 1).max(ilo)..=hi {
                                test(u as f64, &mut best[o + u as usize], &mut tout[o + u as usize]);
                            }
                        }
                    }
                    Prim::Near { q, rect, tri } => {
                        for v in rect.v0.max(top)..=rect.v1.min(bottom) {
                            let o = (v - top) * w;
                            for u in rect.u0..=rect.u1 {
                                let dir = [(u as f64 - view.cx) / view.fx, (v as f64 - view.cy) / view.fy, 1.0];
                                let Some(z) = ray_triangle(&[0.0; 3], &dir, q) else { continue };
                                if z >= MIN_DEPTH && 1.0 / z > best[o + u] {
                                    best[o + u] = 1.0 / z;
                                    tout[o + u] = *tri;
                                }
                            }
                        }
                    }
                }
            }
            // A select, not a branch, so that the divisions vectorize.
            for ((d, &b), &t) in dout.iter_mut().zip(&best).zip(tout.iter()) {
                let z = (1.0 / b) as f32;
                *d = if t != NO_HIT { z } else { 0.0 };
            }
        },
    );
    Raster { depth, triangle }
}

/// Unnormalised normal (b − a) × (c − a) of triangle `q`.
pub(crate) fn triangle_normal(q: &[[f64; 3]; 3]) -> [f64; 3] {
    cross(&sub(&q[1], &q[0]), &sub(&q[2], &q[0]))
}
