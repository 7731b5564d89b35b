//! A picture of a gripper a person can check at a glance: its collision shapes open and closed,
//! from the front and from the side, with the TCP, the grasp axes and the opening drawn over.
//!
//! A small orthographic rasterizer of its own: flat-shaded, depth-buffered triangles, outlined
//! where one shape ends, and overlays drawn on top. Everything is `f64` arithmetic in a fixed
//! order, so the same gripper gives the same bytes.

use rapier3d::prelude::SharedShape;

use super::GripperModel;
use crate::math::{Point3, Real, Vector3};
use crate::sensing::RgbImage;

/// Background of every panel: light, so that the grey palm and the overlays stand out.
const BACKGROUND: [u8; 3] = [248, 248, 244];
/// Panel borders.
const BORDER: [u8; 3] = [185, 185, 185];
/// Palm and every link that is not a fingertip: a cool grey.
const BODY_COLOUR: [u8; 3] = [150, 162, 182];
/// Fingertip links: a warm orange, so that the pads read apart from the palm.
const FINGER_COLOUR: [u8; 3] = [235, 150, 60];
/// The TCP disc.
const TCP_COLOUR: [u8; 3] = [230, 0, 0];
/// Grasp x (closing), y and z (approach) axes, in the usual red, green, blue.
const AXIS_COLOURS: [[u8; 3]; 3] = [[220, 30, 30], [20, 160, 50], [30, 70, 230]];
/// The opening's dimension line: dark enough to read over an orange pad.
const OPENING_COLOUR: [u8; 3] = [80, 80, 80];

/// Length of each drawn grasp axis, m: about half a Panda's opening, long enough to read the
/// direction without covering the fingers.
const AXIS_LENGTH: Real = 0.03;
/// Free border around the gripper in each panel, as a fraction of the panel's shorter edge.
const MARGIN: Real = 0.08;
/// Light kept by a face turned away from the light: faces never go black, so shapes stay
/// readable against each other.
const AMBIENT: Real = 0.4;
/// How much darker an outline pixel is than the face it lies on.
const OUTLINE_SHADE: Real = 0.55;
/// Curved shapes are drawn as meshes with this many segments around: smooth enough at a few
/// hundred pixels, few enough triangles to stay quick.
const CURVE_SEGMENTS: u32 = 16;
/// Panel edge, pixels, at which line widths and the TCP disc have their nominal size; they
/// scale with the panel so that large pictures do not get hairlines.
const NOMINAL_PANEL: Real = 240.0;
/// Sentinel in the shape-id buffer: no shape covers this pixel.
const NO_SHAPE: u32 = u32::MAX;

/// Side of the square picture `grippers show` draws by default, pixels: four 480-pixel panels,
/// enough to see a 1 mm pad edge on an 8 cm gripper.
pub const GRIPPER_PICTURE_SIZE: usize = 960;

/// A picture of `gripper` open (top row) and closed (bottom row), each seen from the front
/// (closing axis across, approach pointing down the picture, fingertips at the bottom; left
/// column) and from the side (grasp y across; right column), with its TCP and grasp axes.
///
/// The picture is `width × height` pixels, split into four equal panels that share one scale,
/// chosen so that the whole gripper, open and closed, fits each panel with a margin. Fingertip
/// links are orange, the other links grey; the TCP is a red disc with the grasp x (red), y
/// (green) and z (approach, blue) axes, 3 cm long, drawn over the shapes; grey ticks
/// in the front view mark the opening, `±width/2` along x at the TCP's height.
///
/// Deterministic: the same gripper and size give the same bytes.
pub fn gripper_picture(gripper: &GripperModel, width: usize, height: usize) -> RgbImage {
    let mut image = RgbImage { width, height, data: BACKGROUND.repeat(width * height) };
    let (pw, ph) = (width / 2, height / 2);
    if pw < 2 || ph < 2 {
        return image;
    }
    let drives = [gripper.manifest.open_value, gripper.manifest.closed_value];
    let meshes: Vec<Vec<Part>> = drives.iter().map(|&q| gripper_parts(gripper, q)).collect();
    let views = [View::front(), View::side()];
    let projections = fit(&views, &meshes, pw as Real, ph as Real);
    for (row, (&q, parts)) in drives.iter().zip(&meshes).enumerate() {
        for (col, (view, proj)) in views.iter().zip(&projections).enumerate() {
            let x0 = col * width / 2;
            let y0 = row * height / 2;
            let mut panel = Panel::new((col + 1) * width / 2 - x0, (row + 1) * height / 2 - y0);
            for (id, part) in parts.iter().enumerate() {
                panel.fill_part(view, proj, part, id as u32);
            }
            panel.outline();
            draw_overlays(&mut panel, view, proj, col == 0, gripper.width_for_drive(q));
            panel.border();
            panel.blit(&mut image, x0, y0);
        }
    }
    image
}

/// One collision shape as triangles in the grasp frame, with its colour.
struct Part {
    triangles: Vec<[Point3; 3]>,
    colour: [u8; 3],
}

/// Every collision shape of `gripper` at drive value `q`, in the grasp frame, in link order.
fn gripper_parts(gripper: &GripperModel, q: Real) -> Vec<Part> {
    let poses = gripper.link_poses(q);
    let mut parts = Vec::new();
    for (k, (link, pose)) in gripper.links.iter().zip(&poses).enumerate() {
        let colour = if gripper.fingers.contains(&k) { FINGER_COLOUR } else { BODY_COLOUR };
        for (at, shape) in &link.shapes {
            let to_grasp = pose * at;
            let triangles = shape_triangles(shape).into_iter().map(|t| t.map(|p| to_grasp * p)).collect();
            parts.push(Part { triangles, colour });
        }
    }
    parts
}

/// The boundary of `shape` as triangles in its own frame, each wound outward. Shapes without a
/// mesh of their own here are drawn as their bounding box, so nothing goes missing unseen.
fn shape_triangles(shape: &SharedShape) -> Vec<[Point3; 3]> {
    let (points, faces) = if let Some(p) = shape.as_convex_polyhedron() {
        p.to_trimesh()
    } else if let Some(c) = shape.as_cuboid() {
        c.to_trimesh()
    } else if let Some(b) = shape.as_ball() {
        b.to_trimesh(CURVE_SEGMENTS, CURVE_SEGMENTS / 2)
    } else if let Some(c) = shape.as_capsule() {
        c.to_trimesh(CURVE_SEGMENTS, CURVE_SEGMENTS / 2)
    } else if let Some(c) = shape.as_cylinder() {
        c.to_trimesh(CURVE_SEGMENTS)
    } else if let Some(c) = shape.as_cone() {
        c.to_trimesh(CURVE_SEGMENTS)
    } else {
        shape.compute_local_aabb().to_trimesh()
    };
    let points: Vec<Point3> = points.iter().map(|p| Point3::new(p.x as Real, p.y as Real, p.z as Real)).collect();
    outward(&points, &faces)
}

/// The triangles `faces` of the convex mesh `points`, each wound so that its normal points away
/// from the mesh's centroid: parry's windings differ between shapes, the convexity does not.
fn outward(points: &[Point3], faces: &[[u32; 3]]) -> Vec<[Point3; 3]> {
    if points.is_empty() {
        return Vec::new();
    }
    let centroid = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / points.len() as Real;
    faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| points[i as usize]);
            let n = (b - a).cross(&(c - a));
            let middle = (a.coords + b.coords + c.coords) / 3.0;
            if n.dot(&(middle - centroid)) < 0.0 { [a, c, b] } else { [a, b, c] }
        })
        .collect()
}

/// An orthographic view direction: grasp-frame directions of the picture's right and down.
struct View {
    right: Vector3,
    down: Vector3,
}

impl View {
    /// Closing axis (x) to the right, approach (z) down the picture: the viewer sits on +y.
    fn front() -> View {
        View { right: Vector3::x(), down: Vector3::z() }
    }

    /// Grasp y to the right, approach down: the viewer sits on −x.
    fn side() -> View {
        View { right: Vector3::y(), down: Vector3::z() }
    }

    /// Unit vector from the gripper towards the viewer: larger along it is nearer.
    fn toward(&self) -> Vector3 {
        self.down.cross(&self.right)
    }

    /// Direction to the light: from the viewer's upper left, so that the faces turned to the
    /// viewer are lit and the top and left faces read brighter than the bottom and right.
    fn light(&self) -> Vector3 {
        (self.toward() - 0.6 * self.down - 0.4 * self.right).normalize()
    }
}

/// Where a view's plane lands in a panel: pixels per metre and the plane point at the panel's
/// centre.
struct Projection {
    scale: Real,
    centre: (Real, Real),
    panel: (Real, Real),
}

impl Projection {
    /// Pixel position (x right, y down, continuous) and depth (larger is nearer) of `p`.
    fn project(&self, view: &View, p: &Point3) -> (Real, Real, Real) {
        let (r, d) = (p.coords.dot(&view.right), p.coords.dot(&view.down));
        let x = self.panel.0 / 2.0 + self.scale * (r - self.centre.0);
        let y = self.panel.1 / 2.0 + self.scale * (d - self.centre.1);
        (x, y, p.coords.dot(&view.toward()))
    }
}

/// One projection per view, all with the same scale: the largest at which every part, open and
/// closed, and the overlays fit a `pw × ph` panel inside the margin. Each view is centred on
/// its own extent across, all on their common extent down, so the TCP sits at one height in
/// every panel and at one place in both panels of a column.
fn fit(views: &[View], meshes: &[Vec<Part>], pw: Real, ph: Real) -> Vec<Projection> {
    let mut points: Vec<Point3> = meshes.iter().flatten().flat_map(|p| p.triangles.iter().flatten().copied()).collect();
    points.push(Point3::origin());
    points.extend([Vector3::x(), Vector3::y(), Vector3::z()].map(|a| Point3::from(a * AXIS_LENGTH)));
    let extent = |dir: &Vector3| {
        let along = points.iter().map(|p| p.coords.dot(dir));
        along.clone().fold(Real::INFINITY, Real::min)..=along.fold(Real::NEG_INFINITY, Real::max)
    };
    let downs = extent(&views[0].down);
    let acrosses: Vec<_> = views.iter().map(|v| extent(&v.right)).collect();
    let margin = MARGIN * pw.min(ph);
    let room = |pixels: Real, span: Real| (pixels - 2.0 * margin).max(1.0) / span.max(1e-6);
    let scale =
        acrosses.iter().map(|a| room(pw, a.end() - a.start())).fold(room(ph, downs.end() - downs.start()), Real::min);
    let mid = |r: &std::ops::RangeInclusive<Real>| (r.start() + r.end()) / 2.0;
    acrosses.iter().map(|a| Projection { scale, centre: (mid(a), mid(&downs)), panel: (pw, ph) }).collect()
}

/// The TCP, the grasp axes and (in the front view) the opening, drawn over the shapes.
fn draw_overlays(panel: &mut Panel, view: &View, proj: &Projection, front: bool, opening: Real) {
    let unit = (panel.width.min(panel.height) as Real / NOMINAL_PANEL).max(1.0);
    let at = |p: Point3| {
        let (x, y, _) = proj.project(view, &p);
        (x, y)
    };
    let tcp = at(Point3::origin());
    if front {
        let (l, r) = (at(Point3::new(-opening / 2.0, 0.0, 0.0)), at(Point3::new(opening / 2.0, 0.0, 0.0)));
        // Ticks reach a little above and below the TCP: long enough to find, short enough not
        // to hide the pads they mark.
        let tick = 12.0 * unit;
        panel.stroke(l, r, 0.5 * unit, OPENING_COLOUR);
        for (x, y) in [l, r] {
            panel.stroke((x, y - tick), (x, y + tick), 0.8 * unit, OPENING_COLOUR);
        }
    }
    for (axis, colour) in [Vector3::x(), Vector3::y(), Vector3::z()].iter().zip(AXIS_COLOURS) {
        panel.stroke(tcp, at(Point3::from(axis * AXIS_LENGTH)), 1.0 * unit, colour);
    }
    panel.stroke(tcp, tcp, 3.5 * unit, TCP_COLOUR);
}

/// One panel being drawn: colour, depth and the id of the shape seen at each pixel.
struct Panel {
    width: usize,
    height: usize,
    colour: Vec<[u8; 3]>,
    depth: Vec<Real>,
    shape: Vec<u32>,
}

impl Panel {
    fn new(width: usize, height: usize) -> Panel {
        let n = width * height;
        Panel {
            width,
            height,
            colour: vec![BACKGROUND; n],
            depth: vec![Real::NEG_INFINITY; n],
            shape: vec![NO_SHAPE; n],
        }
    }

    /// Draws the faces of `part` turned towards the viewer, flat-shaded, nearest face winning.
    fn fill_part(&mut self, view: &View, proj: &Projection, part: &Part, id: u32) {
        let (toward, light) = (view.toward(), view.light());
        for t in &part.triangles {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            let len = n.norm();
            // Back faces of a closed convex shape are hidden by its front faces anyway.
            if len < 1e-15 || n.dot(&toward) <= 0.0 {
                continue;
            }
            let lit = AMBIENT + (1.0 - AMBIENT) * (n.dot(&light) / len).max(0.0);
            let colour = part.colour.map(|c| (c as Real * lit).round() as u8);
            self.fill_triangle(&t.map(|p| proj.project(view, &p)), colour, id);
        }
    }

    /// Fills the pixels whose centres lie in the projected triangle `q` (x, y, depth) where it
    /// is nearer than what is there.
    fn fill_triangle(&mut self, q: &[(Real, Real, Real); 3], colour: [u8; 3], id: u32) {
        let edge = |a: (Real, Real, Real), b: (Real, Real, Real), x: Real, y: Real| {
            (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0)
        };
        let area = edge(q[0], q[1], q[2].0, q[2].1);
        if area.abs() < 1e-12 {
            return;
        }
        let Some((xs, ys)) = self.pixel_box(q.iter().map(|p| (p.0, p.1)), 0.0) else { return };
        for y in ys {
            for x in xs.clone() {
                let (cx, cy) = (x as Real + 0.5, y as Real + 0.5);
                let w =
                    [edge(q[1], q[2], cx, cy), edge(q[2], q[0], cx, cy), edge(q[0], q[1], cx, cy)].map(|w| w / area);
                if w.iter().any(|&w| w < 0.0) {
                    continue;
                }
                let z = w[0] * q[0].2 + w[1] * q[1].2 + w[2] * q[2].2;
                let i = y * self.width + x;
                if z > self.depth[i] {
                    self.depth[i] = z;
                    self.colour[i] = colour;
                    self.shape[i] = id;
                }
            }
        }
    }

    /// Darkens each shape pixel next to another shape it is in front of, or to the background:
    /// the outline of every part, on its own side.
    fn outline(&mut self) {
        let mut dark = Vec::new();
        for y in 0..self.height {
            for x in 0..self.width {
                let i = y * self.width + x;
                if self.shape[i] == NO_SHAPE {
                    continue;
                }
                let neighbours = [(x > 0, i.wrapping_sub(1)), (x + 1 < self.width, i + 1)]
                    .into_iter()
                    .chain([(y > 0, i.wrapping_sub(self.width)), (y + 1 < self.height, i + self.width)]);
                let edge = neighbours
                    .filter(|&(inside, _)| inside)
                    .any(|(_, j)| self.shape[j] != self.shape[i] && self.depth[j] < self.depth[i]);
                if edge {
                    dark.push(i);
                }
            }
        }
        for i in dark {
            self.colour[i] = self.colour[i].map(|c| (c as Real * OUTLINE_SHADE).round() as u8);
        }
    }

    /// Paints every pixel whose centre lies within `radius` of the segment `a`–`b` (a disc when
    /// they coincide), over whatever is there.
    fn stroke(&mut self, a: (Real, Real), b: (Real, Real), radius: Real, colour: [u8; 3]) {
        let Some((xs, ys)) = self.pixel_box([a, b].into_iter(), radius) else { return };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for y in ys {
            for x in xs.clone() {
                let (px, py) = (x as Real + 0.5 - a.0, y as Real + 0.5 - a.1);
                let t = if len2 > 0.0 { ((px * dx + py * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let (ex, ey) = (px - t * dx, py - t * dy);
                if ex * ex + ey * ey <= radius * radius {
                    self.colour[y * self.width + x] = colour;
                }
            }
        }
    }

    /// The pixel columns and rows that the points, grown by `pad`, may touch, clipped to the
    /// panel; `None` when that is nothing.
    fn pixel_box(
        &self,
        points: impl Iterator<Item = (Real, Real)>,
        pad: Real,
    ) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
        let (mut lo, mut hi) = ((Real::INFINITY, Real::INFINITY), (Real::NEG_INFINITY, Real::NEG_INFINITY));
        for (x, y) in points {
            lo = (lo.0.min(x - pad), lo.1.min(y - pad));
            hi = (hi.0.max(x + pad), hi.1.max(y + pad));
        }
        let clip = |lo: Real, hi: Real, n: usize| {
            let a = lo.floor().max(0.0);
            let b = (hi.ceil() + 1.0).min(n as Real);
            (a < b).then_some(a as usize..b as usize)
        };
        Some((clip(lo.0, hi.0, self.width)?, clip(lo.1, hi.1, self.height)?))
    }

    /// A one-pixel frame around the panel.
    fn border(&mut self) {
        let (w, h) = (self.width, self.height);
        for x in 0..w {
            self.colour[x] = BORDER;
            self.colour[(h - 1) * w + x] = BORDER;
        }
        for y in 0..h {
            self.colour[y * w] = BORDER;
            self.colour[y * w + w - 1] = BORDER;
        }
    }

    /// Copies the panel into `image` with its top-left corner at (`x0`, `y0`).
    fn blit(&self, image: &mut RgbImage, x0: usize, y0: usize) {
        for y in 0..self.height {
            for x in 0..self.width {
                let at = ((y0 + y) * image.width + x0 + x) * 3;
                image.data[at..at + 3].copy_from_slice(&self.colour[y * self.width + x]);
            }
        }
    }
}
