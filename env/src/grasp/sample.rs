//! Candidate sampling: antipodal contact pairs and VGN-style surface points, both filtered by
//! the gripper's collision geometry before any physics runs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::seeds::candidate_seed;
use super::surface::SurfacePoint;
use super::{Candidate, GraspError, ObjectSurfaces, SamplerKind};
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion, Vector3};
use crate::sim::GraspWorld;

/// How candidates are drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CandidateParams {
    /// Samplers used in turn: candidate `i` comes from `samplers[i % len]` (default antipodal).
    pub samplers: Vec<SamplerKind>,
    /// Friction coefficient that sets the antipodal cone, half-angle atan(μ) (default 0.4,
    /// about 22°; range 0-2). Lower than the simulated friction, so contacts are robust.
    pub friction: Real,
    /// Approach angles tried about an antipodal baseline before giving up on the pair
    /// (default 8, range 1-360); the first collision-free one is kept.
    pub approaches: usize,
    /// VGN's yaw steps over [0, π) (default 6, range 1-360).
    pub yaw_steps: usize,
    /// Draws per candidate before its slot is left empty (default 200, range 1-100000).
    pub max_attempts: usize,
    /// Narrowest antipodal width, m (default 0.002).
    pub min_width: Real,
    /// Contacts lower than this above the table are skipped: no finger reaches them (default 0.003 m).
    pub min_contact_height: Real,
    /// Slot `i` samples only object `i % objects` (default true), as ACRONYM gives every object
    /// the same number of grasps; false draws contacts by area over the whole scene, which
    /// hands most slots to the objects with the most surface (a mug's inner wall).
    pub per_object: bool,
}

impl Default for CandidateParams {
    fn default() -> Self {
        CandidateParams {
            samplers: vec![SamplerKind::Antipodal],
            friction: 0.4,
            approaches: 8,
            yaw_steps: 6,
            max_attempts: 200,
            min_width: 0.002,
            min_contact_height: 0.003,
            per_object: true,
        }
    }
}

impl CandidateParams {
    /// Checks every knob against its documented range.
    pub fn validate(&self) -> Result<(), GraspError> {
        if self.samplers.is_empty() {
            return Err(GraspError::parameter("samplers", "[]", "name at least one sampler"));
        }
        if !(self.friction.is_finite() && (0.0..=2.0).contains(&self.friction)) {
            return Err(GraspError::parameter("friction", self.friction, "must be in 0-2"));
        }
        for (field, v, hi) in [
            ("approaches", self.approaches, 360),
            ("yaw_steps", self.yaw_steps, 360),
            ("max_attempts", self.max_attempts, 100_000),
        ] {
            if !(1..=hi).contains(&v) {
                return Err(GraspError::parameter(field, v, format!("must be in 1-{hi}")));
            }
        }
        for (field, v) in [("min_width", self.min_width), ("min_contact_height", self.min_contact_height)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(GraspError::parameter(field, v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// Draws up to `count` collision-free candidates on the objects of `world`'s scene. Slot `i`
/// has its own random stream, so the result does not depend on the thread count; a slot that
/// finds nothing in `max_attempts` draws is dropped, so fewer may come back.
pub fn sample_candidates(
    world: &GraspWorld,
    surfaces: &ObjectSurfaces,
    params: &CandidateParams,
    count: usize,
    seed: u64,
) -> Result<Vec<Candidate>, GraspError> {
    params.validate()?;
    let max_width = world.gripper().manifest.max_width;
    let finger_depth = world.gripper().finger_depth();
    if surfaces.is_empty() {
        return Ok(Vec::new());
    }
    Ok((0..count)
        .into_par_iter()
        .filter_map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(candidate_seed(seed, i));
            let kind = params.samplers[i % params.samplers.len()];
            // Objects cycle slowest, so that with several samplers each object gets each of them.
            let object = params.per_object.then(|| (i / params.samplers.len()) % surfaces.len());
            (0..params.max_attempts).find_map(|_| {
                let p = match object {
                    Some(o) => surfaces.sample_on(o, &mut rng),
                    None => surfaces.sample(&mut rng),
                };
                match kind {
                    SamplerKind::Antipodal => antipodal(world, surfaces, params, max_width, p, &mut rng),
                    SamplerKind::Vgn => {
                        vgn_style(params, max_width, finger_depth, p, &mut rng).filter(|c| !world.collides(&c.grasp()))
                    }
                }
            })
        })
        .collect())
}

/// A contact pair inside each other's friction cones, with the first collision-free approach
/// (checked here, so the caller need not).
fn antipodal(
    world: &GraspWorld,
    surfaces: &ObjectSurfaces,
    params: &CandidateParams,
    max_width: Real,
    p1: SurfacePoint,
    rng: &mut ChaCha8Rng,
) -> Option<Candidate> {
    if p1.point.z < params.min_contact_height {
        return None;
    }
    let cos_cone = params.friction.atan().cos();
    let dir = in_cone(&-p1.normal, params.friction.atan(), rng);
    let p2 = surfaces.far_side(p1.object, &p1.point, &dir, max_width)?;
    let d = p2.point - p1.point;
    let width = d.norm();
    // The line of action must lie in both cones: against the inward normal at p1 and along the
    // outward normal at p2 (the second finger pushes back on it).
    if width < params.min_width
        || width > max_width
        || p2.point.z < params.min_contact_height
        || d.dot(&-p1.normal) < cos_cone * width
        || d.dot(&p2.normal) < cos_cone * width
    {
        return None;
    }
    let b = d / width;
    let (u, v) = perpendicular_basis(&b);
    let phase = rng.random::<Real>() * std::f64::consts::TAU;
    let n = params.approaches;
    (0..n).find_map(|k| {
        let theta = phase + std::f64::consts::TAU * k as Real / n as Real;
        let a = u * theta.cos() + v * theta.sin();
        let c = Candidate::from_contacts(p1.object, SamplerKind::Antipodal, p1.point, p2.point, a);
        (!world.collides(&c.grasp())).then_some(c)
    })
}

/// VGN's generator: a point whose normal is not pointing down, pushed along the normal by
/// U(−0.1, 1.1)·finger depth, approached along the anti-normal at one of `yaw_steps` yaws,
/// fully open.
fn vgn_style(
    params: &CandidateParams,
    max_width: Real,
    finger_depth: Real,
    p: SurfacePoint,
    rng: &mut ChaCha8Rng,
) -> Option<Candidate> {
    let SurfacePoint { object, point, normal } = p;
    if normal.z <= -0.1 || point.z < params.min_contact_height {
        return None;
    }
    // VGN's frame sits one finger depth behind the fingertips; ours is at them.
    let depth = finger_depth * rng.random_range(-0.1..1.1);
    let tcp = point - normal * depth;
    let z = -normal;
    let x0 = if z.x.abs() > 1.0 - 1e-4 { Vector3::y() } else { Vector3::x() };
    let y = z.cross(&x0).normalize();
    let x = y.cross(&z);
    let base = UnitQuaternion::from_basis_unchecked(&[x, y, z]);
    let yaw = std::f64::consts::PI * rng.random_range(0..params.yaw_steps) as Real / params.yaw_steps as Real;
    let rot = base * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let pose = Isometry3::from_parts(Translation3::from(tcp.coords), rot);
    Some(Candidate::from_pose(object, SamplerKind::Vgn, &pose, max_width))
}

/// A unit vector drawn uniformly from the cone of half-angle `half_angle` about `axis`.
fn in_cone(axis: &Vector3, half_angle: Real, rng: &mut ChaCha8Rng) -> Vector3 {
    let (u, v) = perpendicular_basis(axis);
    let cos_t = 1.0 - rng.random::<Real>() * (1.0 - half_angle.cos());
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = rng.random::<Real>() * std::f64::consts::TAU;
    (axis * cos_t + (u * phi.cos() + v * phi.sin()) * sin_t).normalize()
}

/// Two unit vectors that make a right-handed orthonormal frame with unit `w`.
fn perpendicular_basis(w: &Vector3) -> (Vector3, Vector3) {
    let helper = if w.z.abs() < 0.9 { Vector3::z() } else { Vector3::x() };
    let u = helper.cross(w).normalize();
    (u, w.cross(&u))
}
