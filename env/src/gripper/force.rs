//! One rule for force: the manifest's grip force (N at each pad) caps every finger motor,
//! converted to a torque through each revolute joint's lever to its pad. The URDF's `effort`
//! counts only when the manifest gives no force, and then loading says so.

use super::measure::Pads;
use super::{GripperModel, JointKind};
use crate::math::{Point3, Real, Vector3};

/// Shortest lever used to turn a grip force into a joint torque, m. A joint whose axis passes
/// within 5 mm of its pad (a distal knuckle) still needs some torque to hold the pad's angle.
pub const MIN_LEVER: Real = 0.005;

/// The lever of each joint, m (1 for prismatic ones): the distance from its axis to the contact
/// point on its side's pad, measured half open.
pub fn levers(g: &GripperModel) -> Vec<Real> {
    let m = &g.manifest;
    let poses = g.link_poses((m.open_value + m.closed_value) / 2.0);
    let pads = Pads::measure(&g.links, &poses, g.fingers, &Vector3::x(), &Vector3::z());
    // The contact points: each pad's inner face on the TCP's line across the pads.
    let contact = pads.inner.map(|x| Point3::new(x, 0.0, 0.0));
    let parent_of = |link: usize| g.joints.iter().find(|j| j.child == link).map(|j| j.parent);
    let above = |joint_child: usize, finger: usize| {
        let mut l = Some(finger);
        while let Some(k) = l {
            if k == joint_child {
                return true;
            }
            l = parent_of(k);
        }
        false
    };
    g.joints
        .iter()
        .map(|j| {
            if j.kind == JointKind::Prismatic {
                return 1.0;
            }
            let frame = poses[j.parent] * j.origin;
            let (o, a) = (Point3::from(frame.translation.vector), frame.rotation * j.axis.into_inner());
            // A joint on one finger's chain levers that finger's pad; a parallel link, the nearer one.
            let side = (0..2)
                .find(|&s| above(j.child, g.fingers[s]))
                .unwrap_or_else(|| if (contact[0] - o).norm() <= (contact[1] - o).norm() { 0 } else { 1 });
            a.cross(&(contact[side] - o)).norm().max(MIN_LEVER)
        })
        .collect()
}

/// The grip force per pad that the drive joint's URDF effort gives, N, and how it was converted
/// (`joint J's URDF effort E N·m over its L m lever`).
pub fn effort_force(g: &GripperModel) -> (Real, String) {
    let j = &g.joints[g.drive];
    let lever = levers(g)[g.drive];
    let mut how = format!("joint {}'s URDF effort {} ", j.name, j.effort);
    match j.kind {
        JointKind::Prismatic => how += "N",
        JointKind::Revolute => how += &format!("N·m over its {lever:.4} m lever"),
    }
    (j.effort / lever, how)
}

/// The grip force per pad, N, and what was said about where it came from.
pub(super) fn grip_force(g: &GripperModel) -> (Real, Vec<String>) {
    if let Some(f) = g.manifest.force_limit {
        return (f, Vec::new());
    }
    let (raw, how) = effort_force(g);
    let force = raw.clamp(1.0, 1000.0);
    let mut note = format!("the manifest gives no force_limit: grip force {force:.1} N from {how}");
    if force != raw {
        note += &format!(" (clamped from {raw:.1} N to 1-1000 N)");
    }
    (force, vec![note + "; set force_limit in the manifest to choose it"])
}

/// Each joint's motor cap for grip force `force`: N for prismatic joints, N·m for revolute ones.
/// (Four times the torque on distal joints, tried as a stand-in for the closed linkage, made
/// pybullet-grasper's Robotiq slip more: 0.44 of the standard cans lifted against 0.57.)
pub(super) fn motor_caps(g: &GripperModel, force: Real) -> Vec<Real> {
    levers(g).into_iter().map(|r| force * r).collect()
}
