use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::parry::query;
use rapier3d::prelude::SharedShape;

use super::settle::{SettleParams, settle_scene};
use super::{Scene, SceneError, SceneObject, SceneSource, Table};
use crate::math::{Isometry3, Real, Vector3, to_glam_pose};
use crate::objects::{ModelCache, ObjectModel, ObjectRecipe};
use crate::sim::world::compound_shape;

/// How scenes are sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneParams {
    /// Fewest objects per scene (default 5, the paper's).
    pub min_objects: usize,
    /// Most objects per scene (default 10, the paper's).
    pub max_objects: usize,
    /// Half extents in x and y of the region that must contain every object's footprint, m
    /// (default 0.3 × 0.3: ten objects, bowls up to 22 cm across among them, must fit).
    pub region: [Real; 2],
    /// Smallest gap between two objects when placed, m (default 0.005).
    pub clearance: Real,
    /// Pose draws per object before the scene is redrawn (default 60).
    pub object_attempts: usize,
    /// Pose draws per set of objects before the objects are redrawn (default 8).
    pub scene_attempts: usize,
    /// The table.
    pub table: Table,
    /// How the physics settles the scene.
    pub settle: SettleParams,
}

impl Default for SceneParams {
    fn default() -> Self {
        SceneParams {
            min_objects: 5,
            max_objects: 10,
            region: [0.3, 0.3],
            clearance: 0.005,
            object_attempts: 60,
            scene_attempts: 8,
            table: Table::default(),
            settle: SettleParams::default(),
        }
    }
}

impl SceneParams {
    fn validate(&self) -> Result<(), SceneError> {
        let bad = |field: &str, value: String, reason: &str| {
            Err(SceneError::BadParameter { field: field.into(), value, reason: reason.into() })
        };
        if self.min_objects == 0 || self.min_objects > self.max_objects {
            return bad(
                "min_objects",
                self.min_objects.to_string(),
                &format!("must be at least 1 and at most max_objects ({})", self.max_objects),
            );
        }
        if self.region.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return bad("region", format!("{:?}", self.region), "must be positive half extents in metres");
        }
        if self.region[0] > self.table.half_extents[0] || self.region[1] > self.table.half_extents[1] {
            return bad("region", format!("{:?}", self.region), "must lie on the table");
        }
        Ok(())
    }
}

/// Derives the seed of scene `index` from a set seed, so scenes are independent of each other
/// and of the order (or thread) they are generated in.
pub fn scene_seed(seed: u64, index: u64) -> u64 {
    // SplitMix64 finaliser over the pair: cheap, well mixed, portable.
    crate::seed::splitmix64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0x632B_E59B_D9B4_E019))
}

/// Samples a scene: draws 5-10 distinct objects from `pool`, places them upright at random
/// yaws without collision (exact parry distance tests), and settles them with rapier.
/// Arrangements where anything tips over or keeps moving are redrawn.
pub fn sample_scene(
    id: &str,
    pool: &[ObjectRecipe],
    cache: &ModelCache,
    seed: u64,
    params: &SceneParams,
) -> Result<Scene, SceneError> {
    params.validate()?;
    if pool.len() < params.min_objects {
        return Err(SceneError::BadParameter {
            field: "objects".into(),
            value: pool.len().to_string(),
            reason: format!("objects in the pool, fewer than min_objects ({})", params.min_objects),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hi = params.max_objects.min(pool.len());
    // Rejection sampling over whole scenes: a draw of objects that cannot be arranged (three
    // wide bowls, say) is replaced by a fresh draw before giving up.
    let mut last = None;
    let mut draws = 0;
    let mut excluded = vec![false; pool.len()];
    while draws < OBJECT_DRAWS {
        let candidates: Vec<usize> = (0..pool.len()).filter(|&i| !excluded[i]).collect();
        if candidates.len() < params.min_objects {
            break;
        }
        let n = rng.random_range(params.min_objects..=hi.min(candidates.len()));
        // Partial Fisher-Yates: n distinct recipes.
        let mut order = candidates;
        for i in 0..n {
            let j = rng.random_range(i..order.len());
            order.swap(i, j);
        }
        let models: Vec<Arc<ObjectModel>> =
            order[..n].iter().map(|&i| cache.get(&pool[i])).collect::<Result<_, _>>()?;
        // An object that cannot stand alone on the table in the simulator would sink every
        // arrangement it is in; leave it out of this scene's draws (checked once per object).
        let unstable: Vec<usize> =
            (0..n).filter(|&k| !cache.stable(&models[k].id, || stands_alone(&models[k], params))).collect();
        if !unstable.is_empty() {
            unstable.iter().for_each(|&k| excluded[order[k]] = true);
            continue;
        }
        draws += 1;
        match arrange(id, SceneSource::GroundTruth, models, &mut rng, seed, params) {
            Ok(scene) => return Ok(scene),
            Err(e @ (SceneError::CannotPlace { .. } | SceneError::Unstable { .. })) => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| SceneError::BadParameter {
        field: "objects".into(),
        value: pool.len().to_string(),
        reason: format!("objects in the pool, too few stand upright alone for min_objects ({})", params.min_objects),
    }))
}

/// Whether `model` alone, dropped upright at the table centre, settles upright.
fn stands_alone(model: &Arc<ObjectModel>, params: &SceneParams) -> bool {
    let mut scene = Scene {
        id: model.id.clone(),
        source: SceneSource::GroundTruth,
        seed: 0,
        table: params.table.clone(),
        objects: vec![SceneObject { pose: Isometry3::identity(), model: model.clone() }],
    };
    settle_scene(&mut scene, &params.settle).is_ok()
}

/// Fresh draws of objects per scene before sampling reports failure.
const OBJECT_DRAWS: usize = 4;

/// Places `models` on the table and settles them, redrawing poses until the result is stable.
pub(crate) fn arrange(
    id: &str,
    source: SceneSource,
    models: Vec<Arc<ObjectModel>>,
    rng: &mut ChaCha8Rng,
    seed: u64,
    params: &SceneParams,
) -> Result<Scene, SceneError> {
    params.validate()?;
    let shapes: Vec<SharedShape> = models.iter().map(|m| compound_shape(m)).collect::<Result<_, _>>()?;
    let mut last_reason = String::new();
    for _attempt in 0..params.scene_attempts {
        let Some(poses) = place(&models, &shapes, rng, params) else {
            last_reason = "could not place every object".into();
            continue;
        };
        let objects = models.iter().zip(poses).map(|(m, pose)| SceneObject { pose, model: m.clone() }).collect();
        let mut scene =
            Scene { id: id.to_string(), source: source.clone(), seed, table: params.table.clone(), objects };
        match settle_scene(&mut scene, &params.settle) {
            Ok(()) => return Ok(scene),
            Err(reason) => last_reason = reason,
        }
    }
    if last_reason == "could not place every object" {
        // Name the object that is hardest to fit: the largest footprint.
        let big = models.iter().max_by(|a, b| footprint_radius(a).total_cmp(&footprint_radius(b))).unwrap();
        return Err(SceneError::CannotPlace {
            scene: id.to_string(),
            object: big.id.clone(),
            attempts: params.scene_attempts,
        });
    }
    Err(SceneError::Unstable { scene: id.to_string(), attempts: params.scene_attempts, reason: last_reason })
}

/// Radius of the object's footprint about its z axis.
fn footprint_radius(m: &ObjectModel) -> Real {
    m.mesh.vertices.iter().map(|p| p.x.hypot(p.y)).fold(0.0, Real::max)
}

/// Draws collision-free upright poses, largest objects first; `None` if one does not fit.
fn place(
    models: &[Arc<ObjectModel>],
    shapes: &[SharedShape],
    rng: &mut ChaCha8Rng,
    params: &SceneParams,
) -> Option<Vec<Isometry3>> {
    let radii: Vec<Real> = models.iter().map(|m| footprint_radius(m)).collect();
    let mut order: Vec<usize> = (0..models.len()).collect();
    order.sort_by(|&a, &b| radii[b].total_cmp(&radii[a]).then(a.cmp(&b)));
    let mut poses: Vec<Option<Isometry3>> = vec![None; models.len()];
    for &i in &order {
        let mut found = None;
        for _ in 0..params.object_attempts {
            let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let pose = Isometry3::new(Vector3::zeros(), Vector3::z() * yaw);
            // Keep the whole footprint (mug handles included) inside the region.
            let (lo, hi) = models[i].mesh.transformed(&pose).aabb();
            let (x0, x1) = (-params.region[0] - lo.x, params.region[0] - hi.x);
            let (y0, y1) = (-params.region[1] - lo.y, params.region[1] - hi.y);
            if x0 >= x1 || y0 >= y1 {
                return None;
            }
            let t = Vector3::new(rng.random_range(x0..x1), rng.random_range(y0..y1), 0.0);
            let pose = Isometry3::new(t, Vector3::z() * yaw);
            let clear = poses.iter().enumerate().all(|(j, other)| match other {
                None => true,
                Some(pj) => {
                    let d_axes = (pose.translation.vector - pj.translation.vector).xy().norm();
                    if d_axes > radii[i] + radii[j] + params.clearance {
                        return true;
                    }
                    // Bounded closest points prune far pieces of big compounds (a bowl has
                    // hundreds), where an exact distance would visit them all.
                    let cp = query::closest_points(
                        &to_glam_pose(&pose),
                        shapes[i].as_ref(),
                        &to_glam_pose(pj),
                        shapes[j].as_ref(),
                        params.clearance as f32,
                    );
                    matches!(cp, Ok(query::ClosestPoints::Disjoint))
                }
            });
            if clear {
                found = Some(pose);
                break;
            }
        }
        poses[i] = Some(found?);
    }
    Some(poses.into_iter().map(|p| p.expect("every object placed")).collect())
}
