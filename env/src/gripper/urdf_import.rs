//! URDF (urdf-rs) to [`GripperModel`]: fixed joints merged, mimic chains resolved to the drive.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rapier3d::prelude::{MassProperties, SharedShape};
use urdf_rs::{Geometry, JointType};

use super::gripper_model::Parts;
use super::urdf_source::{MAX_DAE_DEPTH, UrdfSource, check_xml_depth};
use super::{DEFAULT_DENSITY, GripperError, GripperJoint, GripperLink, GripperManifest, GripperModel, JointKind};
use crate::math::{Isometry3, Point3, Real, Translation3, UnitQuaternion, Vector3, to_glam_pose, to_glam_vector};
use crate::sim::collision_hull;

/// How far past a joint limit the manifest's open or closed value may put a joint, m or rad:
/// rounding in a written manifest, not a reachable opening.
const LIMIT_SLACK: Real = 1e-6;

/// Sides of the prism that stands in for a URDF cylinder (parry's cylinder contacts rock).
const CYLINDER_SIDES: usize = 24;

struct Ctx<'a> {
    path: &'a Path,
    dir: PathBuf,
    packages: &'a Packages,
    /// Each mesh URI met and the file it resolved to.
    meshes: std::cell::RefCell<Vec<(String, PathBuf)>>,
}

/// Where `package://NAME/...` URIs point.
#[derive(Clone, Debug, Default)]
pub struct Packages {
    /// Folders by package name (`--package NAME=DIR`): `package://NAME/sub` is `DIR/sub`.
    pub named: Vec<(String, PathBuf)>,
    /// A folder that holds packages: `root/NAME/sub`, else `root/sub`.
    pub root: Option<PathBuf>,
}

/// A URDF's kinematic tree with every moving joint coupled to one drive joint.
pub(super) struct Tree {
    /// The bodies, palm first.
    pub links: Vec<GripperLink>,
    /// The moving joints, parents first, couplings resolved.
    pub joints: Vec<GripperJoint>,
    /// Index of the drive joint.
    pub drive: usize,
    /// Each URDF link's body and its pose in that body's frame.
    pub placed: HashMap<String, (usize, Isometry3)>,
    /// Each collision mesh URI and the file it resolved to, in order of first use.
    pub meshes: Vec<(String, PathBuf)>,
}

/// Loads the URDF at `path` with `manifest` (read from `manifest_path`). An arm-plus-hand URDF
/// is cut to the hand that holds the manifest's drive joint.
pub(super) fn import(
    path: &Path,
    manifest: GripperManifest,
    manifest_path: &Path,
    package_root: Option<&Path>,
) -> Result<GripperModel, GripperError> {
    import_source(path, UrdfSource::read(path)?, manifest, manifest_path, package_root)
}

/// [`import`] of an already parsed URDF (`path` names it and its folder resolves mesh files).
pub(super) fn import_source(
    path: &Path,
    source: UrdfSource,
    manifest: GripperManifest,
    manifest_path: &Path,
    package_root: Option<&Path>,
) -> Result<GripperModel, GripperError> {
    let mut notes = source.notes;
    let robot = hand_holding(source.robot, &manifest.drive_joint, &mut notes);
    let packages = Packages { named: Vec::new(), root: package_root.map(Path::to_path_buf) };
    let t = tree(path, &robot, &packages, &manifest.drive_joint, "drive_joint")?;
    let m = &manifest;
    let link_of = |field: &'static str, name: &str| {
        t.placed.get(name).cloned().ok_or_else(|| GripperError::BadManifest {
            path: manifest_path.into(),
            field,
            value: name.into(),
            reason: "no link of that name in the URDF".into(),
        })
    };
    // The manifest's opening and closing drive values must be reachable: within the drive
    // joint's limits, and each coupled joint's value within its own.
    for (field, q) in [("open_value", m.open_value), ("closed_value", m.closed_value)] {
        if let Some(j) = t.joints.iter().find(|j| {
            let [lo, hi] = j.limits;
            let v = j.value(q);
            !(lo - LIMIT_SLACK..=hi + LIMIT_SLACK).contains(&v)
        }) {
            return Err(GripperError::BadManifest {
                path: manifest_path.into(),
                field,
                value: q.to_string(),
                reason: format!(
                    "puts joint {} at {} (drive joint {}), outside its limits [{}, {}] in {}",
                    j.name,
                    j.value(q),
                    m.drive_joint,
                    j.limits[0],
                    j.limits[1],
                    path.display()
                ),
            });
        }
    }
    let (tcp_body, tcp_offset) = link_of("tcp_link", &m.tcp_link)?;
    if tcp_body != 0 {
        return Err(GripperError::BadManifest {
            path: manifest_path.into(),
            field: "tcp_link",
            value: m.tcp_link.clone(),
            reason: "must be the root link or fixed to it, not on a moving finger".into(),
        });
    }
    let mut fingers = [0; 2];
    for (k, name) in m.finger_links.iter().enumerate() {
        let (body, _) = link_of("finger_links", name)?;
        if body == 0 {
            return Err(GripperError::BadManifest {
                path: manifest_path.into(),
                field: "finger_links",
                value: name.clone(),
                reason: "must be a moving link, not the palm".into(),
            });
        }
        fingers[k] = body;
    }
    let local = m.grasp_frame();
    let files_digest =
        digest_files([path, manifest_path].into_iter().chain(t.meshes.iter().map(|(_, f)| f.as_path())))?;
    let parts = Parts {
        links: t.links,
        joints: t.joints,
        drive: t.drive,
        fingers,
        tcp_link_offset: tcp_offset,
        tcp: tcp_offset * local,
        notes,
    };
    let mut g = GripperModel::assemble(parts, manifest, manifest_path)?;
    g.files_digest = files_digest;
    Ok(g)
}

/// SHA-256 (hex) over each file's name and bytes (each length-prefixed), in order.
fn digest_files<'a>(files: impl Iterator<Item = &'a Path>) -> Result<String, GripperError> {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for f in files {
        let bytes = std::fs::read(f).map_err(|source| GripperError::Io { path: f.into(), source })?;
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        h.update((name.len() as u64).to_le_bytes());
        h.update(name.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// `robot` cut to the hand that holds joint `drive` when other joints move too (an arm), with
/// a note; unchanged otherwise (and then any stray moving joint is refused by [`tree`]).
fn hand_holding(robot: urdf_rs::Robot, drive: &str, notes: &mut Vec<String>) -> urdf_rs::Robot {
    let Some(hand) = super::hand::hands(&robot).into_iter().find(|h| h.joints.iter().any(|j| j == drive)) else {
        return robot;
    };
    let moving = robot.joints.iter().filter(|j| super::hand::moves(&j.joint_type)).count();
    if moving == hand.joints.len() {
        return robot;
    }
    let cut = super::hand::hand_robot(&robot, &hand);
    let kept = cut.joints.iter().filter(|j| super::hand::moves(&j.joint_type)).count();
    notes.push(format!(
        "used the hand below link {} ({} of the URDF's {} links; {} moving joints above or beside it left out)",
        hand.root,
        cut.links.len(),
        robot.links.len(),
        moving - kept
    ));
    cut
}

/// The kinematic tree of `robot` (read from `path`) driven by joint `drive`; `drive_field` names
/// where the drive's name came from in errors.
pub(super) fn tree(
    path: &Path,
    robot: &urdf_rs::Robot,
    packages: &Packages,
    drive: &str,
    drive_field: &'static str,
) -> Result<Tree, GripperError> {
    let ctx = Ctx {
        path,
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        packages,
        meshes: Default::default(),
    };
    let bad = |element: String, value: String, reason: &str| GripperError::BadElement {
        path: path.into(),
        element,
        value,
        reason: reason.into(),
    };

    let mut by_name: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if by_name.insert(l.name.as_str(), l).is_some() {
            return Err(bad(format!("link {}", l.name), l.name.clone(), "link name is used twice"));
        }
    }
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut has_parent: HashMap<&str, &str> = HashMap::new();
    for j in &robot.joints {
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !by_name.contains_key(link.as_str()) {
                return Err(bad(format!("joint {} <{role} link>", j.name), link.clone(), "no link of that name"));
            }
        }
        if let Some(other) = has_parent.insert(j.child.link.as_str(), j.name.as_str()) {
            return Err(bad(
                format!("joint {} <child link>", j.name),
                j.child.link.clone(),
                &format!("link already has parent joint {other}: a gripper must be a tree"),
            ));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<&str> =
        robot.links.iter().map(|l| l.name.as_str()).filter(|n| !has_parent.contains_key(n)).collect();
    if roots.len() != 1 {
        return Err(bad("robot".into(), format!("{roots:?}"), "must have exactly one root link (the palm)"));
    }

    // Depth-first walk: fixed children merge into their parent's body, moving ones start a new one.
    let mut links: Vec<GripperLink> = Vec::new();
    let mut joints: Vec<GripperJoint> = Vec::new();
    let mut raw_mimic: Vec<Option<urdf_rs::Mimic>> = Vec::new();
    let mut placed: HashMap<String, (usize, Isometry3)> = HashMap::new();
    let mut stack: Vec<(&str, usize, Isometry3)> = vec![(roots[0], 0, Isometry3::identity())];
    links.push(empty_link(roots[0]));
    while let Some((name, body, offset)) = stack.pop() {
        if placed.len() > robot.links.len() {
            return Err(bad("robot".into(), name.into(), "the joints form a cycle"));
        }
        let link = by_name[name];
        add_link_geometry(&ctx, link, &mut links[body], &offset)?;
        placed.insert(name.to_string(), (body, offset));
        for j in children.get(name).map(Vec::as_slice).unwrap_or_default().iter().rev() {
            let origin = offset * pose(&j.origin);
            let kind = match j.joint_type {
                JointType::Fixed => {
                    stack.push((j.child.link.as_str(), body, origin));
                    continue;
                }
                JointType::Prismatic => JointKind::Prismatic,
                JointType::Revolute => JointKind::Revolute,
                ref other => {
                    return Err(GripperError::Unsupported {
                        path: path.into(),
                        element: format!("joint {} ({other:?})", j.name).to_lowercase(),
                        reason: "gripper joints must be fixed, prismatic or revolute (with limits)".into(),
                    });
                }
            };
            let kind_name = if kind == JointKind::Prismatic { "prismatic" } else { "revolute" };
            let l = &j.limit;
            if l.lower == 0.0 && l.upper == 0.0 && l.effort == 0.0 {
                return Err(GripperError::MissingLimit { path: path.into(), joint: j.name.clone(), kind: kind_name });
            }
            if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                return Err(bad(
                    format!("joint {} <limit lower upper>", j.name),
                    format!("[{}, {}]", l.lower, l.upper),
                    "must be finite with lower < upper",
                ));
            }
            if !(l.effort.is_finite() && l.effort > 0.0) {
                return Err(bad(format!("joint {} <limit effort>", j.name), l.effort.to_string(), "must be positive"));
            }
            let axis = Vector3::from(*j.axis.xyz);
            let axis = nalgebra::Unit::try_new(axis, 1e-9).ok_or_else(|| {
                bad(format!("joint {} <axis xyz>", j.name), format!("{:?}", *j.axis.xyz), "must be non-zero")
            })?;
            let child = links.len();
            links.push(empty_link(&j.child.link));
            joints.push(GripperJoint {
                name: j.name.clone(),
                kind,
                parent: body,
                child,
                origin,
                axis,
                limits: [l.lower, l.upper],
                effort: l.effort,
                motor_cap: 0.0,
                coupling: (1.0, 0.0),
            });
            raw_mimic.push(j.mimic.clone());
            stack.push((j.child.link.as_str(), child, Isometry3::identity()));
        }
    }
    // Children were pushed after their parent link but a later sibling's subtree may be walked
    // first; reorder joints so that every parent body is placed before its children.
    let order = topo_order(&joints);
    let joints: Vec<GripperJoint> = order.iter().map(|&k| joints[k].clone()).collect();
    let raw_mimic: Vec<Option<urdf_rs::Mimic>> = order.iter().map(|&k| raw_mimic[k].clone()).collect();

    let drive_index = joints.iter().position(|j| j.name == drive).ok_or_else(|| GripperError::BadManifest {
        path: path.into(),
        field: drive_field,
        value: drive.into(),
        reason: "no prismatic or revolute joint of that name in the URDF".into(),
    })?;
    let couplings = resolve_mimics(path, &joints, &raw_mimic, drive_index)?;
    let mut joints = joints;
    for (j, c) in joints.iter_mut().zip(couplings) {
        j.coupling = c;
    }
    let mut meshes = ctx.meshes.into_inner();
    let mut seen = std::collections::HashSet::new();
    meshes.retain(|(uri, _)| seen.insert(uri.clone()));
    Ok(Tree { links, joints, drive: drive_index, placed, meshes })
}

fn empty_link(name: &str) -> GripperLink {
    GripperLink {
        name: name.into(),
        merged: Vec::new(),
        shapes: Vec::new(),
        mass_properties: MassProperties::default(),
    }
}

fn pose(p: &urdf_rs::Pose) -> Isometry3 {
    let [r, pi, y] = *p.rpy;
    Isometry3::from_parts(Translation3::from(Vector3::from(*p.xyz)), UnitQuaternion::from_euler_angles(r, pi, y))
}

/// Orders joints so that each joint's parent body is some earlier joint's child (or the palm).
fn topo_order(joints: &[GripperJoint]) -> Vec<usize> {
    let mut done = vec![false; joints.len() + 1];
    let mut body_ready = std::collections::HashSet::from([0usize]);
    let mut order = Vec::with_capacity(joints.len());
    while order.len() < joints.len() {
        for (k, j) in joints.iter().enumerate() {
            if !done[k] && body_ready.contains(&j.parent) {
                done[k] = true;
                body_ready.insert(j.child);
                order.push(k);
            }
        }
    }
    order
}

/// Each joint's value as `a × drive + b`, following `<mimic>` chains to the drive joint.
fn resolve_mimics(
    path: &Path,
    joints: &[GripperJoint],
    mimic: &[Option<urdf_rs::Mimic>],
    drive: usize,
) -> Result<Vec<(Real, Real)>, GripperError> {
    let mut out = Vec::with_capacity(joints.len());
    for start in 0..joints.len() {
        let (mut a, mut b) = (1.0, 0.0);
        let mut k = start;
        let mut hops = 0;
        while k != drive {
            let Some(m) = &mimic[k] else {
                return Err(GripperError::Unsupported {
                    path: path.into(),
                    element: format!("joint {}", joints[k].name),
                    reason: format!(
                        "it moves but neither is the drive joint ({}) nor mimics it; passive joints are not simulated",
                        joints[drive].name
                    ),
                });
            };
            let (mult, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            let here = joints[k].name.clone();
            let bad_mimic = |reason: &str| GripperError::BadElement {
                path: path.into(),
                element: format!("joint {here} <mimic joint>"),
                value: m.joint.clone(),
                reason: reason.into(),
            };
            if !(mult.is_finite() && off.is_finite()) {
                return Err(bad_mimic("multiplier and offset must be finite"));
            }
            // q_start = a·q_k + b and q_k = mult·q_m + off, so q_start = (a·mult)·q_m + (a·off + b).
            b += a * off;
            a *= mult;
            k = joints
                .iter()
                .position(|j| j.name == m.joint)
                .ok_or_else(|| bad_mimic("no moving joint of that name"))?;
            hops += 1;
            if hops > joints.len() {
                return Err(bad_mimic("mimic joints form a cycle"));
            }
        }
        out.push((a, b));
    }
    Ok(out)
}

fn add_link_geometry(
    ctx: &Ctx,
    link: &urdf_rs::Link,
    body: &mut GripperLink,
    offset: &Isometry3,
) -> Result<(), GripperError> {
    body.merged.push(link.name.clone());
    let mut shape_mass = MassProperties::default();
    for c in &link.collision {
        let shape = geometry_shape(ctx, &link.name, &c.geometry)?;
        let at = offset * pose(&c.origin);
        shape_mass += shape.mass_properties(DEFAULT_DENSITY as f32).transform_by(&to_glam_pose(&at));
        body.shapes.push((at, shape));
    }
    let inertial = &link.inertial;
    let mp = if inertial.mass.value > 0.0 {
        let i = &inertial.inertia;
        let tensor = nalgebra::Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let frame = offset * pose(&inertial.origin);
        let r = frame.rotation.to_rotation_matrix();
        let t = r.matrix() * tensor * r.matrix().transpose();
        let m3 = rapier3d::math::Matrix::from_cols_array(
            &t.transpose().as_slice().iter().map(|v| *v as f32).collect::<Vec<_>>().try_into().unwrap_or([0.0; 9]),
        );
        MassProperties::with_inertia_matrix(to_glam_vector(&frame.translation.vector), inertial.mass.value as f32, m3)
    } else if shape_mass.mass() > 0.0 {
        shape_mass
    } else {
        // A link with neither inertial nor collision (e.g. a visual-only knuckle) still needs
        // some mass for the solver: 10 g, 1e-6 kg·m².
        MassProperties::new(to_glam_vector(&offset.translation.vector), 0.01, rapier3d::math::Vector::splat(1e-6))
    };
    body.mass_properties += mp;
    Ok(())
}

fn geometry_shape(ctx: &Ctx, link: &str, g: &Geometry) -> Result<SharedShape, GripperError> {
    let bad = |element: &str, value: String| GripperError::BadElement {
        path: ctx.path.into(),
        element: format!("link {link} <collision><geometry><{element}>"),
        value,
        reason: "sizes must be finite and positive".into(),
    };
    let pos = |v: &[f64]| v.iter().all(|x| x.is_finite() && *x > 0.0);
    Ok(match g {
        Geometry::Box { size } => {
            if !pos(&size[..]) {
                return Err(bad("box size", format!("{:?}", **size)));
            }
            SharedShape::cuboid(size[0] as f32 / 2.0, size[1] as f32 / 2.0, size[2] as f32 / 2.0)
        }
        Geometry::Sphere { radius } => {
            if !pos(&[*radius]) {
                return Err(bad("sphere radius", radius.to_string()));
            }
            SharedShape::ball(*radius as f32)
        }
        Geometry::Capsule { radius, length } => {
            if !pos(&[*radius, *length]) {
                return Err(bad("capsule", format!("radius {radius} length {length}")));
            }
            SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32)
        }
        Geometry::Cylinder { radius, length } => {
            if !pos(&[*radius, *length]) {
                return Err(bad("cylinder", format!("radius {radius} length {length}")));
            }
            let mut pts = Vec::with_capacity(2 * CYLINDER_SIDES);
            for k in 0..CYLINDER_SIDES {
                let a = std::f64::consts::TAU * k as f64 / CYLINDER_SIDES as f64;
                for z in [-length / 2.0, length / 2.0] {
                    pts.push(Point3::new(radius * a.cos(), radius * a.sin(), z));
                }
            }
            hull(ctx, link, "cylinder", &pts)?
        }
        Geometry::Mesh { filename, scale } => {
            let s = scale.map(|s| *s).unwrap_or([1.0; 3]);
            if !pos(&s) {
                return Err(GripperError::BadElement {
                    path: ctx.path.into(),
                    element: format!("link {link} <mesh filename={filename:?} scale>"),
                    value: format!("{s:?}"),
                    reason: "scale must be finite and positive".into(),
                });
            }
            let mesh_err = |reason: String| GripperError::Mesh {
                path: ctx.path.into(),
                link: link.into(),
                filename: filename.clone(),
                reason,
            };
            let file = resolve_uri(filename, &ctx.dir, ctx.packages).map_err(&mesh_err)?;
            ctx.meshes.borrow_mut().push((filename.clone(), file.clone()));
            let pts = read_points(&file).map_err(|e| mesh_err(format!("{}: {e}", file.display())))?;
            let pts: Vec<Point3> = pts.iter().map(|p| Point3::new(p.x * s[0], p.y * s[1], p.z * s[2])).collect();
            hull(ctx, link, filename, &pts)?
        }
    })
}

fn hull(ctx: &Ctx, link: &str, what: &str, pts: &[Point3]) -> Result<SharedShape, GripperError> {
    let g: Vec<_> = pts.iter().map(crate::math::to_glam_point).collect();
    collision_hull(&g).ok_or_else(|| GripperError::Mesh {
        path: ctx.path.into(),
        link: link.into(),
        filename: what.into(),
        reason: format!("its {} points span no volume", pts.len()),
    })
}

/// `package://NAME/sub`: a named package's folder, else `root/NAME/sub` or `root/sub`, else the
/// folder above the URDF that is named NAME or holds `NAME/sub` (the ROS layout). `file://` is
/// absolute, or relative to the URDF's folder; other paths are relative to it. Never asks rospack.
fn resolve_uri(uri: &str, urdf_dir: &Path, packages: &Packages) -> Result<PathBuf, String> {
    if let Some(rest) = uri.strip_prefix("package://") {
        let (pkg, sub) = rest.split_once('/').ok_or("package:// URI has no path after the package name")?;
        let mut tried: Vec<PathBuf> =
            packages.named.iter().filter(|(n, _)| n == pkg).map(|(_, d)| d.join(sub)).collect();
        if let Some(root) = &packages.root {
            tried.extend([root.join(pkg).join(sub), root.join(sub)]);
        }
        for above in urdf_dir.ancestors() {
            if above.file_name().is_some_and(|n| n == pkg) {
                tried.push(above.join(sub));
            }
            tried.push(above.join(pkg).join(sub));
        }
        return tried.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
            format!(
                "package {pkg:?} not found in {} places, first {} (name its folder with --package {pkg}=DIR)",
                tried.len(),
                tried.first().map(|p| p.display().to_string()).unwrap_or_default()
            )
        });
    }
    if let Some(rest) = uri.strip_prefix("file://") {
        let p = urdf_dir.join(rest);
        return if p.exists() { Ok(p) } else { Err(format!("{} does not exist", p.display())) };
    }
    if let Some((scheme, _)) = uri.split_once("://") {
        return Err(format!("URI scheme {scheme}:// is not supported (use package://, file:// or a path)"));
    }
    // Anything there (a FIFO, a folder) is left to the mesh reader, which says what it is.
    let p = urdf_dir.join(uri);
    if p.exists() { Ok(p) } else { Err(format!("{} does not exist", p.display())) }
}

/// The vertices of a mesh file: OBJ, STL and PLY through `crate::mesh`, COLLADA through
/// mesh-loader (only the `<triangles>`/`<polylist>` positions matter for a hull). A COLLADA file
/// is bounded like the other meshes (a regular file of at most `MAX_MESH_BYTES`) and its nesting
/// by [`MAX_DAE_DEPTH`] before mesh-loader parses it.
fn read_points(path: &Path) -> Result<Vec<Point3>, String> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "dae" {
        let bytes = crate::io::read_regular(path, crate::mesh::MAX_MESH_BYTES).map_err(|e| e.to_string())?;
        check_xml_depth(&bytes, MAX_DAE_DEPTH)?;
        let scene = mesh_loader::Loader::default().load_collada_from_slice(&bytes, path).map_err(|e| e.to_string())?;
        let pts: Vec<Point3> = scene
            .meshes
            .iter()
            .flat_map(|m| m.vertices.iter().map(|v| Point3::new(v[0] as Real, v[1] as Real, v[2] as Real)))
            .collect();
        if pts.is_empty() {
            return Err("COLLADA file has no mesh vertices".into());
        }
        return Ok(pts);
    }
    crate::mesh::read_mesh(path).map(|m| m.vertices).map_err(|e| e.to_string())
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn regress_dae_nesting_is_bounded_before_mesh_loader() {
        // Nested 200,000 deep, mesh-loader crashed the process (a segfault, no message).
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("deep.dae");
        let n = 200_000;
        std::fs::write(&p, format!("<COLLADA>{}{}</COLLADA>", "<node>".repeat(n), "</node>".repeat(n))).unwrap();
        let e = read_points(&p).unwrap_err();
        assert!(e.contains("<node>") && e.contains("depth 129") && e.contains("deeper than 128"), "{e}");
        let folder = dir.path().join("folder.dae");
        std::fs::create_dir(&folder).unwrap();
        let e = read_points(&folder).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }
}
