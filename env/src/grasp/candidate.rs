//! A grasp candidate in both of the representations the networks use.

use serde::{Deserialize, Serialize};

use nalgebra::Rotation3;

use crate::math::{Isometry3, Point3, Real, Translation3, UnitQuaternion, Vector3};
use crate::sim::Grasp;

/// Which sampler proposed a candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Two surface contacts inside each other's friction cones (ACRONYM / Contact-GraspNet).
    Antipodal,
    /// A surface point pushed along its normal, approached along the anti-normal, in yaw steps
    /// (VGN's generator).
    Vgn,
}

impl SamplerKind {
    /// The snake_case name (`antipodal`, `vgn`).
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Antipodal => "antipodal",
            SamplerKind::Vgn => "vgn",
        }
    }

    /// The code stored in label files: 0 antipodal, 1 vgn.
    pub fn code(self) -> u8 {
        self as u8
    }
}

/// A grasp proposal on one object. In Contact-GraspNet's terms it is a contact point `contact`,
/// an approach `a`, a baseline `b` (the closing direction, from this contact towards the other
/// finger) and a width `w`; as a pose it is the design's grasp frame `[b, a×b, a]` at the TCP
/// `contact + w/2·b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Index of the object it was sampled on.
    pub object: usize,
    /// The sampler that proposed it.
    pub sampler: SamplerKind,
    /// The first finger's contact point, world frame, m.
    pub contact: Point3,
    /// The second finger's contact point (for VGN-style candidates, where the fingers would
    /// meet at full opening).
    pub opposite: Point3,
    /// Approach direction (grasp z), unit.
    pub approach: Vector3,
    /// Closing direction (grasp x), unit, perpendicular to `approach`.
    pub baseline: Vector3,
    /// Opening to pre-shape to, m.
    pub width: Real,
}

impl Candidate {
    /// A candidate from its two contacts and an approach perpendicular to their baseline.
    pub fn from_contacts(object: usize, sampler: SamplerKind, c1: Point3, c2: Point3, approach: Vector3) -> Candidate {
        let d = c2 - c1;
        let width = d.norm();
        Candidate { object, sampler, contact: c1, opposite: c2, approach, baseline: d / width, width }
    }

    /// A candidate from a grasp pose and width: contacts at ±w/2 along the pose's x.
    pub fn from_pose(object: usize, sampler: SamplerKind, pose: &Isometry3, width: Real) -> Candidate {
        let b = pose.rotation * Vector3::x();
        let a = pose.rotation * Vector3::z();
        let tcp = Point3::from(pose.translation.vector);
        Candidate {
            object,
            sampler,
            contact: tcp - b * (width / 2.0),
            opposite: tcp + b * (width / 2.0),
            approach: a,
            baseline: b,
            width,
        }
    }

    /// The TCP: midway between the contacts.
    pub fn tcp(&self) -> Point3 {
        self.contact + self.baseline * (self.width / 2.0)
    }

    /// The grasp frame `[b, a×b, a]` at the TCP.
    pub fn pose(&self) -> Isometry3 {
        let (a, b) = (self.approach, self.baseline);
        let r = Rotation3::from_basis_unchecked(&[b, a.cross(&b), a]);
        Isometry3::from_parts(Translation3::from(self.tcp().coords), UnitQuaternion::from_rotation_matrix(&r))
    }

    /// The grasp to simulate.
    pub fn grasp(&self) -> Grasp {
        Grasp { pose: self.pose(), width: self.width }
    }
}
