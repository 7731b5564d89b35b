use std::sync::{Arc, Mutex, OnceLock};

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::{Pose, SharedShape};
use rayon::prelude::*;

use super::env_observation::{Seen, observe_views};
use super::env_params::BATCH_RANGE;
use super::process_pool::in_process_pool;
use super::{
    ACTION_LEN, EnvError, EnvObservation, EnvParams, SceneSet, TargetRule, Variant, decode_action, encode_grasp,
};
use crate::gripper::GripperModel;
use crate::math::{Real, to_glam_pose};
use crate::scene::{Scene, SettleParams, rearrange_scene, settle_scene};
use crate::sensing::{Camera, DepthView, PICTURE_EDGE_RANGE, Renderer, RgbImage, check_camera, scene_picture};
use crate::sim::{Grasp, GraspWorld, Outcome};

/// Version of the benchmark protocol (scenes' success rule, action and observation meaning);
/// it is recorded in the env's metadata and `info` instead of in the env id.
pub const PROTOCOL_VERSION: u32 = 1;

/// Purposes of the streams drawn from an episode seed, so that no two steps share draws.
#[derive(Clone, Copy)]
enum Stream {
    Scene = 1,
    Rearrange = 2,
    Target = 3,
    Noise = 4,
    Planner = 5,
}

/// A u64 from the stream of (`seed`, `purpose`, `k`).
fn derive(seed: u64, purpose: Stream, k: usize) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((purpose as u64) << 32) | k as u64);
    rng.next_u64()
}

/// A scene ready for grasps: its rapier world and its objects' collision shapes, for finding
/// the object a grasp aims at.
struct Physics {
    world: GraspWorld,
    shapes: Vec<(Pose, SharedShape)>,
}

impl Physics {
    fn build(scene: &Scene, gripper: &GripperModel, params: &EnvParams) -> Result<Physics, EnvError> {
        let world = GraspWorld::new(scene, gripper, &params.grasp)?;
        let shapes = scene
            .objects
            .iter()
            .map(|o| Ok((to_glam_pose(&o.pose), crate::sim::world::compound_shape(&o.model)?)))
            .collect::<Result<_, EnvError>>()?;
        Ok(Physics { world, shapes })
    }

    /// The object nearest to `p` (distance 0 inside it; the first on ties).
    fn nearest(&self, p: &crate::math::Point3) -> usize {
        // Not parry's distance_to_point: its polyhedron point query is unreliable (sim::shape_query).
        let d = |i: usize| crate::sim::shape_query::distance(&self.shapes[i].1, &self.shapes[i].0, p);
        (0..self.shapes.len()).min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap_or(0)
    }
}

/// Whatever the env's copies share: scenes, gripper, cameras, and per-scene caches that are
/// filled once (the world of each original scene, its clean views).
struct Shared {
    set: SceneSet,
    gripper: Arc<GripperModel>,
    params: EnvParams,
    cameras: Vec<Camera>,
    physics: Vec<OnceLock<Arc<Physics>>>,
    views: Vec<OnceLock<Arc<Vec<DepthView>>>>,
    rearranged: Mutex<Vec<(RearrangedKey, Arc<Rearranged>)>>,
}

/// A rearranged episode's scene, world and clean views, which depend only on the scene and the
/// rearrangement seed: sub-envs that replay one episode (evaluation does) build them once.
struct Rearranged {
    scene: Scene,
    physics: Arc<Physics>,
    views: Arc<Vec<DepthView>>,
}

/// (scene index, rearrangement seed).
type RearrangedKey = (usize, u64);

/// Rearranged episodes kept: enough for a vector env's batch to share one.
const REARRANGED_CACHE: usize = 4;

impl Shared {
    /// The rearranged episode `key`, built (holding the lock, so racing sub-envs wait for it
    /// rather than build it again) unless it is among the last few.
    fn rearranged(&self, key: RearrangedKey) -> Result<Arc<Rearranged>, EnvError> {
        let mut cache = self.rearranged.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, r)) = cache.iter().find(|(k, _)| *k == key) {
            return Ok(r.clone());
        }
        let scene = rearrange_scene(&self.set.scenes[key.0], key.1, &self.params.rearrange)?;
        let physics = Arc::new(Physics::build(&scene, &self.gripper, &self.params)?);
        let views = Arc::new(render_views(&scene, &self.cameras)?);
        let r = Arc::new(Rearranged { scene, physics, views });
        if cache.len() == REARRANGED_CACHE {
            cache.remove(0);
        }
        cache.push((key, r.clone()));
        Ok(r)
    }
}

/// A cache slot filled by `build` unless filled already; two racing builders both succeed.
fn cached<T>(slot: &OnceLock<Arc<T>>, build: impl FnOnce() -> Result<T, EnvError>) -> Result<Arc<T>, EnvError> {
    if let Some(v) = slot.get() {
        return Ok(v.clone());
    }
    let v = Arc::new(build()?);
    Ok(slot.get_or_init(|| v).clone())
}

fn render_views(scene: &Scene, cameras: &[Camera]) -> Result<Vec<DepthView>, EnvError> {
    let renderer = Renderer::new(scene)?;
    cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            check_camera(&renderer, c, i)?;
            Ok(renderer.render(c)?)
        })
        .collect()
}

/// Choices a reset can override.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ResetOptions {
    /// Run this scene (index in the set) instead of a seeded draw.
    pub scene_index: Option<usize>,
    /// Run the scene with this id instead of a seeded draw.
    pub scene_id: Option<String>,
    /// This variant instead of the env's.
    pub variant: Option<Variant>,
    /// This target rule instead of the env's.
    pub target: Option<TargetRule>,
}

/// Everything that replays an episode: its seed, its reset options and the actions stepped so
/// far. [`GraspEnv::replay`] rebuilds the episode from it, byte for byte, in a fresh env with
/// the same settings: how a pickled env resumes mid-episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeLog {
    /// The seed the episode was reset with.
    pub seed: u64,
    /// The options it was reset with.
    pub options: ResetOptions,
    /// The actions of its steps, in order, as given (before clipping).
    pub actions: Vec<Vec<Real>>,
}

/// What identifies an episode and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvInfo {
    /// The episode's scene id (`{id}_rearranged` for the rearranged variant).
    pub scene_id: String,
    /// Index of the scene in the set.
    pub scene_index: usize,
    /// The split the set was loaded from.
    pub split: String,
    /// The variant.
    pub variant: Variant,
    /// The seed the episode was reset with: resetting with it replays the episode.
    pub episode_seed: u64,
    /// The target's instance id, 0 under the `any` rule.
    pub target: u16,
    /// Objects still on the table.
    pub objects_left: usize,
    /// Grasp attempts so far.
    pub attempts: usize,
}

/// What a client needs to build an env's spaces and read its actions: the observation's layout,
/// the gripper's opening, the workspace, the scene set. Constant over the env's life.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvSpec {
    /// `"depth"`, `"pointcloud"` or `"tsdf"`.
    pub obs_mode: String,
    /// Camera views.
    pub views: usize,
    /// View width, pixels.
    pub width: usize,
    /// View height, pixels.
    pub height: usize,
    /// Point-cloud size.
    pub points: usize,
    /// TSDF voxels per edge.
    pub tsdf_resolution: usize,
    /// Most objects in a scene of the set.
    pub max_objects: usize,
    /// The gripper's opening, m.
    pub max_width: Real,
    /// The workspace's minimum corner, m.
    pub workspace_min: [Real; 3],
    /// The workspace's maximum corner, m.
    pub workspace_max: [Real; 3],
    /// The ids of the set's scenes, by index.
    pub scene_ids: Vec<String>,
    /// The split the set was loaded from.
    pub split: String,
    /// The gripper's name.
    pub gripper: String,
    /// Whether episodes are clutter-removal rounds.
    pub clutter: bool,
    /// [`PROTOCOL_VERSION`].
    pub protocol_version: u32,
}

/// The result of one grasp attempt.
#[derive(Clone, Debug, PartialEq)]
pub struct StepResult {
    /// The trial's outcome.
    pub outcome: Outcome,
    /// The benchmark's reward ([`reward`]).
    pub reward: Real,
    /// Instance id of the object the attempt was judged on (the target, or the object nearest
    /// the TCP under the `any` rule).
    pub judged_object_id: u16,
    /// Instance id of the lifted object, 0 when the attempt failed.
    pub grasped_object_id: u16,
    /// Whether a neighbour tilted or moved beyond the config's limits.
    pub neighbours_disturbed: bool,
    /// The task ended: the grasp was executed (single grasp), or the scene was cleared or
    /// nothing visible is left (clutter removal).
    pub terminated: bool,
    /// Clutter removal stopped by its limits: consecutive failures or the attempt budget.
    pub truncated: bool,
    /// The observation after the attempt. A single-grasp episode ends at once, so it repeats
    /// the reset's observation instead of rendering again; clutter removal renders the scene
    /// without the removed object.
    pub observation: EnvObservation,
    /// The episode after the attempt.
    pub info: EnvInfo,
}

struct Episode {
    /// How the episode started and what it did: enough to replay it.
    log: EpisodeLog,
    scene_index: usize,
    variant: Variant,
    rule: TargetRule,
    /// What the cameras see, less the objects removed so far.
    scene: Scene,
    /// What the grasps run in: the scene itself, or its replica.
    physics_scene: Scene,
    physics: Arc<Physics>,
    /// Stable instance id of each current object.
    ids: Vec<u16>,
    target: Option<usize>,
    attempts: usize,
    failures_in_row: u32,
    max_attempts: usize,
    done: bool,
    seen: Seen,
}

/// The env's state machine: `reset` draws a scene and observes it, `step` executes a grasp
/// action in rapier. Python's Gymnasium classes only marshal to and from it.
///
/// # Example
/// ```no_run
/// # use r2s2r_env::env::{EnvParams, GraspEnv, ResetOptions, SceneSet};
/// # fn demo(set: SceneSet, gripper: r2s2r_env::gripper::GripperModel) -> Result<(), r2s2r_env::env::EnvError> {
/// let mut env = GraspEnv::new(set, gripper, EnvParams::default())?;
/// let (obs, info) = env.reset(7, &ResetOptions::default())?;
/// let step = env.step(&[0.0, 0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.5])?;
/// println!("{} {:?} {}", info.scene_id, step.outcome.failure_reason, obs.depth.len());
/// # Ok(()) }
/// ```
pub struct GraspEnv {
    shared: Arc<Shared>,
    episode: Option<Episode>,
}

impl GraspEnv {
    /// An env over `set` with `gripper`. Cameras are checked at the first observation.
    pub fn new(set: SceneSet, gripper: GripperModel, params: EnvParams) -> Result<GraspEnv, EnvError> {
        params.validate()?;
        if set.replicas.is_some() && params.variant == Variant::Rearranged {
            return Err(EnvError::parameter("variant", "rearranged", "a replica runs only the original variant"));
        }
        let cameras = params.obs.rig.cameras(params.obs.intrinsics)?;
        let n = set.len();
        let shared = Shared {
            set,
            gripper: Arc::new(gripper),
            params,
            cameras,
            physics: (0..n).map(|_| OnceLock::new()).collect(),
            views: (0..n).map(|_| OnceLock::new()).collect(),
            rearranged: Mutex::new(Vec::new()),
        };
        Ok(GraspEnv { shared: Arc::new(shared), episode: None })
    }

    /// A second env over the same scenes, gripper, settings and caches, with no episode.
    pub fn sibling(&self) -> GraspEnv {
        GraspEnv { shared: self.shared.clone(), episode: None }
    }

    /// `num_envs` envs over `set` with `gripper`, sharing scenes, gripper and caches: a vector
    /// env's batch ([`BATCH_RANGE`] envs).
    pub fn batch(
        set: SceneSet,
        gripper: GripperModel,
        params: EnvParams,
        num_envs: usize,
    ) -> Result<Vec<GraspEnv>, EnvError> {
        if !BATCH_RANGE.contains(&num_envs) {
            return Err(EnvError::parameter(
                "num_envs",
                num_envs,
                format!("must be in {}-{}", BATCH_RANGE.start(), BATCH_RANGE.end()),
            ));
        }
        let first = GraspEnv::new(set, gripper, params)?;
        let mut envs: Vec<GraspEnv> = (1..num_envs).map(|_| first.sibling()).collect();
        envs.insert(0, first);
        Ok(envs)
    }

    /// The settings.
    pub fn params(&self) -> &EnvParams {
        &self.shared.params
    }

    /// The cameras of every observation.
    pub fn cameras(&self) -> &[Camera] {
        &self.shared.cameras
    }

    /// Every camera's intrinsic matrix (row-major 3×3) and camera-to-world extrinsic matrix
    /// (row-major 4×4, OpenCV axes), as float32 for an observation.
    pub fn camera_matrices(&self) -> (Vec<f32>, Vec<f32>) {
        let cams = &self.shared.cameras;
        let k = cams.iter().flat_map(|c| c.intrinsics.matrix().into_iter().flatten().map(|x| x as f32)).collect();
        let e = cams.iter().flat_map(|c| c.extrinsic_matrix().into_iter().flatten().map(|x| x as f32)).collect();
        (k, e)
    }

    /// The env's [`EnvSpec`].
    pub fn spec(&self) -> EnvSpec {
        let p = &self.shared.params;
        EnvSpec {
            obs_mode: p.obs.mode.name().into(),
            views: self.shared.cameras.len(),
            width: p.obs.intrinsics.width,
            height: p.obs.intrinsics.height,
            points: p.obs.points,
            tsdf_resolution: p.obs.tsdf_resolution,
            max_objects: self.shared.set.max_objects(),
            max_width: self.shared.gripper.manifest.max_width,
            workspace_min: p.workspace.min,
            workspace_max: p.workspace.max,
            scene_ids: self.shared.set.scenes.iter().map(|s| s.id.clone()).collect(),
            split: self.shared.set.split.clone(),
            gripper: self.shared.gripper.manifest.name.clone(),
            clutter: p.clutter.is_some(),
            protocol_version: PROTOCOL_VERSION,
        }
    }

    /// The scene set.
    pub fn scene_set(&self) -> &SceneSet {
        &self.shared.set
    }

    /// The gripper.
    pub fn gripper(&self) -> &GripperModel {
        &self.shared.gripper
    }

    /// The normalized action of `grasp` in this env's workspace and gripper ([`encode_grasp`]).
    pub fn grasp_to_action(&self, grasp: &Grasp) -> [Real; ACTION_LEN] {
        encode_grasp(grasp, &self.shared.params.workspace, self.shared.gripper.manifest.max_width)
    }

    /// The current episode's log (None before the first reset): what [`GraspEnv::replay`]
    /// needs to rebuild it elsewhere.
    pub fn log(&self) -> Option<&EpisodeLog> {
        self.episode.as_ref().map(|ep| &ep.log)
    }

    /// Rebuilds the episode of `log` (from [`GraspEnv::log`] of an env with the same scenes,
    /// gripper and settings): resets with its seed and options and steps its actions again.
    /// Every draw is keyed by the seed and the attempt, so the episode, and every step and
    /// episode after it, comes out byte for byte as in the env it came from.
    pub fn replay(&mut self, log: &EpisodeLog) -> Result<(), EnvError> {
        self.reset(log.seed, &log.options)?;
        for action in &log.actions {
            self.step(action)?;
        }
        Ok(())
    }

    /// Starts an episode from `seed`: draws the scene (unless `options` names one), builds
    /// the variant, chooses the target and observes. The same seed gives the same bytes.
    pub fn reset(&mut self, seed: u64, options: &ResetOptions) -> Result<(EnvObservation, EnvInfo), EnvError> {
        let ep = in_process_pool(|| self.start(seed, options))?;
        let out = (ep.seen.obs.clone(), self.info_of(&ep));
        self.episode = Some(ep);
        Ok(out)
    }

    fn start(&self, seed: u64, options: &ResetOptions) -> Result<Episode, EnvError> {
        let sh = &*self.shared;
        let n = sh.set.len();
        let index = match (&options.scene_index, &options.scene_id) {
            (Some(i), _) if *i >= n => {
                return Err(EnvError::parameter("scene_index", i, format!("the set has {n} scenes")));
            }
            (Some(i), _) => *i,
            (None, Some(id)) => sh.set.scenes.iter().position(|s| s.id == *id).ok_or_else(|| {
                EnvError::parameter("scene_id", format!("{id:?}"), format!("not in the set at {}", sh.set.path))
            })?,
            (None, None) => ChaCha8Rng::seed_from_u64(derive(seed, Stream::Scene, 0)).random_range(0..n),
        };
        let variant = options.variant.unwrap_or(sh.params.variant);
        let rule = options.target.unwrap_or(sh.params.target);
        let original = &sh.set.scenes[index];
        let (scene, physics_scene, physics, views) = match variant {
            Variant::Original => {
                let physics_scene = sh.set.replicas.as_ref().map_or(original, |r| &r[index]);
                let physics = cached(&sh.physics[index], || Physics::build(physics_scene, &sh.gripper, &sh.params))?;
                let views = cached(&sh.views[index], || render_views(original, &sh.cameras))?;
                ((**original).clone(), (**physics_scene).clone(), physics, views)
            }
            Variant::Rearranged => {
                if sh.set.replicas.is_some() {
                    return Err(EnvError::parameter(
                        "variant",
                        "rearranged",
                        "a replica runs only the original variant",
                    ));
                }
                let r = sh.rearranged((index, derive(seed, Stream::Rearrange, 0)))?;
                (r.scene.clone(), r.scene.clone(), r.physics.clone(), r.views.clone())
            }
        };
        let ids: Vec<u16> = (1..=scene.objects.len() as u16).collect();
        let target = choose_target(rule, &scene, derive(seed, Stream::Target, 0));
        let mut seen = observe_views(
            &views,
            &sh.cameras,
            &ids,
            &sh.params.obs,
            &sh.params.workspace,
            derive(seed, Stream::Noise, 0),
        )?;
        seen.obs.target = target.map_or(0, |t| ids[t]);
        let max_attempts = match &sh.params.clutter {
            Some(c) if c.max_attempts > 0 => c.max_attempts,
            Some(_) => 2 * scene.objects.len(),
            None => 1,
        };
        Ok(Episode {
            log: EpisodeLog { seed, options: options.clone(), actions: Vec::new() },
            scene_index: index,
            variant,
            rule,
            scene,
            physics_scene,
            physics,
            ids,
            target,
            attempts: 0,
            failures_in_row: 0,
            max_attempts,
            done: false,
            seen,
        })
    }

    fn info_of(&self, ep: &Episode) -> EnvInfo {
        EnvInfo {
            scene_id: ep.scene.id.clone(),
            scene_index: ep.scene_index,
            split: self.shared.set.split.clone(),
            variant: ep.variant,
            episode_seed: ep.log.seed,
            target: ep.target.map_or(0, |t| ep.ids[t]),
            objects_left: ep.scene.objects.len(),
            attempts: ep.attempts,
        }
    }

    /// The grasp of `action`, if this env can take a step now.
    fn check_step(&self, action: &[Real]) -> Result<crate::sim::Grasp, EnvError> {
        let Some(ep) = self.episode.as_ref() else {
            return Err(EnvError::Order("step() before reset(): call reset() first"));
        };
        if ep.done {
            return Err(EnvError::Order("step() after the episode ended: call reset()"));
        }
        decode_action(action, &self.shared.params.workspace, self.shared.gripper.manifest.max_width)
    }

    /// Executes one grasp action ([`decode_action`]'s rules) and judges it.
    pub fn step(&mut self, action: &[Real]) -> Result<StepResult, EnvError> {
        let grasp = self.check_step(action)?;
        let shared = self.shared.clone();
        let ep = self.episode.as_mut().expect("checked above");
        let result = in_process_pool(|| attempt(&shared, ep, &grasp));
        let (outcome, judged) = result?;
        let cfg = &shared.params.grasp;
        let neighbours_disturbed = outcome.max_neighbour_tilt > cfg.max_neighbour_tilt
            || outcome.max_neighbour_shift > cfg.max_neighbour_shift;
        let grasped_object_id = if outcome.is_success { judged } else { 0 };
        let (terminated, truncated) = match &shared.params.clutter {
            None => (true, false),
            Some(c) => {
                let cleared = ep.scene.objects.is_empty() || !ep.seen.visible.iter().any(|v| *v);
                let limit = ep.failures_in_row >= c.max_consecutive_failures || ep.attempts >= ep.max_attempts;
                (cleared, !cleared && limit)
            }
        };
        ep.done = terminated || truncated;
        // Only steps that ran are logged: a refused action changed nothing to replay.
        ep.log.actions.push(action.to_vec());
        let ep = self.episode.as_ref().expect("episode is set");
        Ok(StepResult {
            reward: reward(&outcome),
            outcome,
            judged_object_id: judged,
            grasped_object_id,
            neighbours_disturbed,
            terminated,
            truncated,
            observation: ep.seen.obs.clone(),
            info: self.info_of(ep),
        })
    }

    /// A picture of the current scene from an oblique camera and from above, side by side
    /// (`2·width × height`), each object in its instance colour; width and height within
    /// [`PICTURE_EDGE_RANGE`].
    pub fn render_rgb(&self, width: usize, height: usize) -> Result<RgbImage, EnvError> {
        if !(PICTURE_EDGE_RANGE.contains(&width) && PICTURE_EDGE_RANGE.contains(&height)) {
            return Err(EnvError::parameter(
                "render_size",
                format!("({width}, {height})"),
                format!("width and height must be in {}-{}", PICTURE_EDGE_RANGE.start(), PICTURE_EDGE_RANGE.end()),
            ));
        }
        let ep = self.episode.as_ref().ok_or(EnvError::Order("render() before reset(): call reset() first"))?;
        in_process_pool(|| Ok(scene_picture(&ep.scene, width, height)?))
    }

    /// The first camera's depth in the last observation, (height, width), m.
    pub fn render_depth(&self) -> Result<Vec<f32>, EnvError> {
        let ep = self.episode.as_ref().ok_or(EnvError::Order("render() before reset(): call reset() first"))?;
        Ok(ep.seen.first_depth.clone())
    }
}

/// The benchmark's reward for one attempt: 1 when the grasp succeeded (held above the hold
/// height, no neighbour disturbed), else 0. Over a clutter-removal round it sums to the
/// objects cleared.
pub fn reward(outcome: &Outcome) -> Real {
    if outcome.is_success { 1.0 } else { 0.0 }
}

/// Picks the target among the scene's objects by `rule`.
fn choose_target(rule: TargetRule, scene: &Scene, seed: u64) -> Option<usize> {
    let n = scene.objects.len();
    match rule {
        TargetRule::Any => None,
        _ if n == 0 => None,
        TargetRule::Random => Some(ChaCha8Rng::seed_from_u64(seed).random_range(0..n)),
        TargetRule::NearestCentre => {
            let r = |i: usize| scene.objects[i].pose.translation.vector.xy().norm();
            (0..n).min_by(|&a, &b| r(a).total_cmp(&r(b)))
        }
    }
}

/// Runs the trial and the clutter-removal bookkeeping; returns the outcome and the instance id
/// of the judged object.
fn attempt(sh: &Shared, ep: &mut Episode, grasp: &crate::sim::Grasp) -> Result<(Outcome, u16), EnvError> {
    let t = ep.target.unwrap_or_else(|| ep.physics.nearest(&grasp.pose.translation.vector.into()));
    let outcome = ep.physics.world.run(grasp, t, derive(ep.log.seed, Stream::Planner, ep.attempts))?;
    ep.attempts += 1;
    let judged = ep.ids[t];
    if sh.params.clutter.is_none() {
        return Ok((outcome, judged));
    }
    if !outcome.is_success {
        ep.failures_in_row += 1;
        return Ok((outcome, judged));
    }
    ep.failures_in_row = 0;
    for s in [&mut ep.scene, &mut ep.physics_scene] {
        s.objects.remove(t);
    }
    ep.ids.remove(t);
    ep.target = None;
    if ep.scene.objects.is_empty() {
        ep.seen.visible.clear();
        return Ok((outcome, judged));
    }
    // Neighbours that leaned on the removed object come to rest before the next look. Their
    // poses are the pre-grasp ones (a success moved them less than the disturbance limits).
    // The outcome is not checked here, so neither is the undamped rest.
    let settle = SettleParams {
        max_time: 1.0,
        max_tilt: std::f64::consts::PI,
        undamped_rest_time: 0.0,
        ..SettleParams::default()
    };
    let replica = sh.set.replicas.is_some();
    // A settle that runs out of time still wrote back where the objects got to.
    let _ = settle_scene(&mut ep.scene, &settle);
    if replica {
        let _ = settle_scene(&mut ep.physics_scene, &settle);
    } else {
        ep.physics_scene = ep.scene.clone();
    }
    ep.physics = Arc::new(Physics::build(&ep.physics_scene, &sh.gripper, &sh.params)?);
    if ep.rule != TargetRule::Any {
        ep.target = choose_target(ep.rule, &ep.scene, derive(ep.log.seed, Stream::Target, ep.attempts));
    }
    let views = render_views(&ep.scene, &sh.cameras)?;
    let mut seen = observe_views(
        &views,
        &sh.cameras,
        &ep.ids,
        &sh.params.obs,
        &sh.params.workspace,
        derive(ep.log.seed, Stream::Noise, ep.attempts),
    )?;
    seen.obs.target = ep.target.map_or(0, |t| ep.ids[t]);
    ep.seen = seen;
    Ok((outcome, judged))
}

/// Resets several envs at once in parallel: `tasks[k] = (env index, seed)`, each index below
/// `envs.len()` and named once. Results come in env order; the first failure is returned.
pub fn reset_many(
    envs: &mut [GraspEnv],
    tasks: &[(usize, u64)],
    options: &ResetOptions,
) -> Result<Vec<(EnvObservation, EnvInfo)>, EnvError> {
    let n = envs.len();
    let mut seeds: Vec<Option<u64>> = vec![None; n];
    for &(i, s) in tasks {
        match seeds.get_mut(i) {
            None => return Err(EnvError::parameter("indices", i, format!("the batch has {n} envs"))),
            Some(Some(_)) => return Err(EnvError::parameter("indices", i, "named twice")),
            Some(slot) => *slot = Some(s),
        }
    }
    let selected: Vec<(&mut GraspEnv, u64)> =
        envs.iter_mut().zip(seeds).filter_map(|(env, s)| s.map(|s| (env, s))).collect();
    in_process_pool(|| selected.into_par_iter().map(|(env, seed)| env.reset(seed, options)).collect())
}

/// Replays one log per env in parallel ([`GraspEnv::replay`]); `None` leaves its env with no
/// episode, as before its first reset.
pub fn replay_many(envs: &mut [GraspEnv], logs: &[Option<EpisodeLog>]) -> Result<(), EnvError> {
    if logs.len() != envs.len() {
        return Err(EnvError::parameter("episodes", logs.len(), format!("one per env ({})", envs.len())));
    }
    in_process_pool(|| {
        envs.par_iter_mut().zip(logs).try_for_each(|(env, log)| match log {
            Some(log) => env.replay(log),
            None => {
                env.episode = None;
                Ok(())
            }
        })
    })
}

/// Steps every env with its action in parallel (one rapier world per env, on rayon): the
/// native vector env's batch step. Every env and action is checked first, so a refused action
/// steps no env at all.
pub fn step_many(envs: &mut [GraspEnv], actions: &[Vec<Real>]) -> Result<Vec<StepResult>, EnvError> {
    if actions.len() != envs.len() {
        return Err(EnvError::parameter("actions", actions.len(), format!("one per env ({})", envs.len())));
    }
    for (env, a) in envs.iter().zip(actions) {
        env.check_step(a)?;
    }
    in_process_pool(|| envs.par_iter_mut().zip(actions).map(|(env, a)| env.step(a)).collect())
}

#[cfg(test)]
mod test {
    use std::path::Path;

    use super::*;
    use crate::env::ClutterParams;

    fn env(params: EnvParams) -> GraspEnv {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let set = SceneSet::load(&root.join("scenes/default"), "test", None).unwrap();
        let d = root.join("scenes/grippers/panda");
        let gripper = GripperModel::load(&d.join("panda_hand.urdf"), &d.join("manifest.json"), Some(&d)).unwrap();
        GraspEnv::new(set, gripper, params).unwrap()
    }

    #[test]
    fn a_replayed_clutter_round_continues_byte_for_byte() {
        let params = EnvParams {
            target: TargetRule::NearestCentre,
            clutter: Some(ClutterParams { max_consecutive_failures: 5, ..ClutterParams::default() }),
            ..EnvParams::default()
        };
        let mut a = env(params);
        let options = ResetOptions { scene_index: Some(1), ..ResetOptions::default() };
        a.reset(4, &options).unwrap();
        let act = |k: usize| vec![0.1 * k as Real - 0.2, 0.05, -0.6, 0.0, 0.0, 0.0, 0.0, 0.7];
        let first = a.step(&act(0)).unwrap();
        assert_eq!(first.reward, reward(&first.outcome));
        assert!(a.step(&[f64::NAN; 8]).is_err(), "a refused action is not logged");
        let log = a.log().unwrap().clone();
        assert_eq!((log.seed, &log.options, log.actions.len()), (4, &options, 1));

        let mut batch = GraspEnv::batch(a.scene_set().clone(), a.gripper().clone(), a.params().clone(), 2).unwrap();
        replay_many(&mut batch, &[Some(log.clone()), None]).unwrap();
        assert_eq!(batch[0].log(), Some(&log));
        assert!(batch[1].log().is_none());
        assert_eq!(a.step(&act(1)).unwrap(), batch[0].step(&act(1)).unwrap());
        assert_eq!(a.reset(5, &options).unwrap(), batch[0].reset(5, &options).unwrap());
        assert!(matches!(
            GraspEnv::batch(a.scene_set().clone(), a.gripper().clone(), a.params().clone(), 0),
            Err(EnvError::BadParameter { field: "num_envs", .. })
        ));
        let e = reset_many(&mut batch, &[(1, 0), (1, 2)], &options).unwrap_err();
        assert!(e.to_string().contains("indices: value 1: named twice"), "{e}");
    }
}
