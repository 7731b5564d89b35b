//! A manifest held against its URDF: each declared value beside the one measured by forward
//! kinematics on the collision geometry, refused when they disagree.

use std::path::Path;

use super::measure::{Pads, centroid, link_points};
use super::{GripperError, GripperModel};
use crate::math::{Real, Vector3};

/// Largest declared opening accepted over the measured one: `max_width ≤ measured × 1.1 + 3 mm`.
/// Real pads are softer and rounder than their hulls; 10 % and 3 mm cover the shipped grippers.
pub const WIDTH_SLACK: (Real, Real) = (1.1, 0.003);

/// How far the TCP may sit outside the box of the pads' contact faces, m. A TCP at the palm is
/// 4-10 cm out; one between the fingertips is inside.
pub const TCP_SLACK: Real = 0.01;

/// The least share of the pads' closing motion that must lie along `closing_axis` (cos 60°).
pub const CLOSING_SHARE: Real = 0.5;

/// Checks `g`'s manifest (read from `path`) against its geometry.
pub(super) fn check_geometry(g: &GripperModel, path: &Path) -> Result<(), GripperError> {
    let m = &g.manifest;
    let refuse = |field: &'static str, value: String, reason: String| {
        Err(GripperError::BadManifest { path: path.into(), field, value, reason })
    };
    let (x, z) = (Vector3::x(), Vector3::z());
    let (open, closed) = (g.link_poses(m.open_value), g.link_poses(m.closed_value));
    let (po, pc) =
        (Pads::measure(&g.links, &open, g.fingers, &x, &z), Pads::measure(&g.links, &closed, g.fingers, &x, &z));
    // In the grasp frame: x = closing, z = approach; the TCP is the origin.
    let motion = (po.centroid[0] - po.centroid[1]) - (pc.centroid[0] - pc.centroid[1]);
    let tcp_rot = g.tcp.rotation;
    let in_tcp_link = |v: Vector3| {
        let w = tcp_rot * v;
        format!("[{:.3}, {:.3}, {:.3}]", tidy(w.x), tidy(w.y), tidy(w.z))
    };
    if motion.norm() < 1e-3 {
        return refuse(
            "open_value",
            format!("{} (closed_value {})", m.open_value, m.closed_value),
            format!("the pads move {:.4} m between the two; they must close", motion.norm()),
        );
    }
    let share = motion.x.abs() / motion.norm();
    if share < CLOSING_SHARE {
        return refuse(
            "closing_axis",
            format!("{:?}", m.closing_axis),
            format!(
                "the pads close along {} (measured, in {}'s frame); only {:.0} % of their motion is along the declared axis",
                in_tcp_link(motion.normalize()),
                m.tcp_link,
                100.0 * share
            ),
        );
    }
    let palm = centroid(&link_points(&g.links[0], &open[0]));
    let pads_mid = (po.centroid[0].coords + po.centroid[1].coords) / 2.0;
    if palm.z >= pads_mid.z {
        return refuse(
            "approach_axis",
            format!("{:?}", m.approach_axis),
            format!(
                "points away from the fingers: the palm is {:.3} m ahead of the pads along it (palm to pads is {} in {}'s frame)",
                palm.z - pads_mid.z,
                in_tcp_link((pads_mid - palm.coords).normalize()),
                m.tcp_link
            ),
        );
    }
    let gap = po.gap();
    if m.max_width > gap * WIDTH_SLACK.0 + WIDTH_SLACK.1 {
        return refuse(
            "max_width",
            m.max_width.to_string(),
            format!(
                "declared {:.4} m, but the pads open to {gap:.4} m at open_value (measured on the collision geometry)",
                m.max_width
            ),
        );
    }
    // The region between the pads: across, between their inner faces; along the approach,
    // from the palm's front to the fingertips; sideways, within the pads' width.
    let [lo, hi] = po.distal;
    let palm_front = link_points(&g.links[0], &open[0]).iter().map(|p| p.z).fold(Real::NEG_INFINITY, Real::max);
    let (a, b) = (po.inner[0].min(po.inner[1]), po.inner[0].max(po.inner[1]));
    let inside = a - TCP_SLACK <= 0.0
        && 0.0 <= b + TCP_SLACK
        && palm_front <= -TCP_SLACK
        && -TCP_SLACK <= po.tip
        && lo.y - TCP_SLACK <= 0.0
        && 0.0 <= hi.y + TCP_SLACK;
    if !inside {
        let measured = Vector3::new((a + b) / 2.0, (lo.y + hi.y) / 2.0, po.tip - super::TCP_TIP_INSET);
        return refuse(
            "tcp_xyz",
            format!("{:?}", m.tcp_xyz),
            format!(
                "the TCP is outside the region between the pads: from it, the palm's front is {:.4} m along the approach and the fingertips {:.4} m, the pads' faces {:.4}..{:.4} m across; expected about {} in {}'s frame ({} m behind the tips)",
                palm_front,
                po.tip,
                a,
                b,
                tcp_point(g, measured),
                m.tcp_link,
                super::TCP_TIP_INSET
            ),
        );
    }
    Ok(())
}

/// A point of the grasp frame written in the TCP link's frame.
fn tcp_point(g: &GripperModel, p: Vector3) -> String {
    let local = g.tcp_link_offset.inverse() * g.tcp * crate::math::Point3::from(p);
    format!("[{:.4}, {:.4}, {:.4}]", tidy(local.x), tidy(local.y), tidy(local.z))
}

/// `v` with rounding noise below 0.05 mm written as 0 (not −0.000).
fn tidy(v: Real) -> Real {
    if v.abs() < 5e-5 { 0.0 } else { v }
}
