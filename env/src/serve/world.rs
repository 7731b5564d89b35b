//! One dm_env_rpc world: a [`GraspEnv`] with the protocol's episode states, its action and
//! observation specs, and the conversion of its observations, reward and info into tensors.

use std::collections::HashMap;

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::ServeError;
use super::access::DataAccess;
use super::proto::{ActionObservationSpecs, DataType, EnvironmentStateType, StepResponse, Tensor, TensorSpec};
use super::tensor::{self, Bound};
use crate::env::{
    ACTION_LEN, DEFAULT_RENDER_SIZE, EnvInfo, EnvObservation, EnvSettings, GraspEnv, ObsMode, PROTOCOL_VERSION,
    ResetOptions, SceneSet, StepResult,
};
use crate::gripper::{GripperModel, gripper_files};
use crate::sensing::{MAX_DEPTH, PICTURE_EDGE_RANGE, TABLE_ID};
use crate::sim::GraspConfig;

/// The env ids a world can be created as (`id` setting), as registered in Gymnasium.
pub const ENV_IDS: [&str; 2] = ["R2S2RGrasp", "R2S2RClutterRemoval"];

/// The one action: the env's normalized grasp (x y z, qx qy qz qw, width), each in [−1, 1].
pub const ACTION_NAME: &str = "grasp";

/// Settings of a world besides the env's own ([`EnvSettings`]).
const WORLD_SETTINGS: [&str; 4] = ["id", "seed", "grasp_config", "render_size"];

/// Settings of a reset.
const RESET_SETTINGS: [&str; 5] = ["seed", "scene_index", "scene_id", "variant", "target"];

/// What an observation uid holds.
#[derive(Clone, Copy, Debug)]
enum Field {
    Depth,
    Segmentation,
    Intrinsics,
    Extrinsics,
    Points,
    Tsdf,
    Target,
    Reward,
    Spec,
    RenderRgb,
    RenderDepth,
    Info(InfoField),
    Outcome(OutcomeField),
}

/// `info.*`: the episode, present after a reset and after each step.
#[derive(Clone, Copy, Debug)]
enum InfoField {
    SceneId,
    SceneIndex,
    Split,
    Variant,
    EpisodeSeed,
    TargetId,
    ObjectsLeft,
    Attempts,
    ProtocolVersion,
}

/// `outcome.*`: the last attempt, meaningful after a step (zeros and "" at an episode's start).
#[derive(Clone, Copy, Debug)]
enum OutcomeField {
    IsSuccess,
    FailureReason,
    GraspedObjectId,
    JudgedObjectId,
    NeighboursDisturbed,
    GraspWidth,
    TargetHeight,
    MaxNeighbourTilt,
    MaxNeighbourShift,
    PathLength,
}

const INFO: [(&str, InfoField, DataType); 9] = [
    ("scene_id", InfoField::SceneId, DataType::String),
    ("scene_index", InfoField::SceneIndex, DataType::Int64),
    ("split", InfoField::Split, DataType::String),
    ("variant", InfoField::Variant, DataType::String),
    ("episode_seed", InfoField::EpisodeSeed, DataType::Uint64),
    ("target_id", InfoField::TargetId, DataType::Int64),
    ("objects_left", InfoField::ObjectsLeft, DataType::Int64),
    ("attempts", InfoField::Attempts, DataType::Int64),
    ("protocol_version", InfoField::ProtocolVersion, DataType::Int64),
];

const OUTCOME: [(&str, OutcomeField, DataType); 10] = [
    ("is_success", OutcomeField::IsSuccess, DataType::Bool),
    ("failure_reason", OutcomeField::FailureReason, DataType::String),
    ("grasped_object_id", OutcomeField::GraspedObjectId, DataType::Int64),
    ("judged_object_id", OutcomeField::JudgedObjectId, DataType::Int64),
    ("neighbours_disturbed", OutcomeField::NeighboursDisturbed, DataType::Bool),
    ("grasp_width", OutcomeField::GraspWidth, DataType::Double),
    ("target_height", OutcomeField::TargetHeight, DataType::Double),
    ("max_neighbour_tilt", OutcomeField::MaxNeighbourTilt, DataType::Double),
    ("max_neighbour_shift", OutcomeField::MaxNeighbourShift, DataType::Double),
    ("path_length", OutcomeField::PathLength, DataType::Double),
];

/// Where a world's episode stands, in the protocol's terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// No episode: the next step starts one with the world's next seed (its actions ignored).
    Fresh,
    /// Reset: the next step returns the reset's observation (its actions ignored).
    Ready,
    /// Mid-episode: the next step executes its action.
    Running,
    /// The episode ended: the next step starts a new one with the world's next seed.
    Ended,
}

/// What the last step (or reset) left to observe.
struct Frame {
    obs: EnvObservation,
    info: EnvInfo,
    result: Option<StepResult>,
}

/// A world: the env, its protocol state and its specs.
pub struct World {
    env: GraspEnv,
    fields: Vec<Field>,
    specs: ActionObservationSpecs,
    phase: Phase,
    frame: Option<Frame>,
    /// Seeds episodes that start without a seed of their own (after a join, after an end).
    seed: u64,
    auto_episodes: u64,
    /// Cameras' matrices, the same for every observation.
    cameras: (Vec<f32>, Vec<f32>),
    /// The env's [`crate::env::EnvSpec`] as JSON, the `spec` observation.
    spec_json: String,
    /// Width and height of each view of the `render_rgb` observation.
    render_size: [usize; 2],
}

/// Envs already built, by their settings: a world with the settings of an earlier one is its
/// sibling ([`GraspEnv::sibling`]), sharing scenes, gripper and the per-scene caches (worlds,
/// clean views), so that many clients of one configuration load and render each scene once.
#[derive(Default)]
pub struct EnvCache {
    envs: std::sync::Mutex<Vec<(String, GraspEnv)>>,
}

/// Configurations kept; the oldest goes first.
const ENV_CACHE: usize = 8;

impl EnvCache {
    /// A fresh env of the configuration `key`, built by `build` unless one is cached. Building
    /// holds the lock, so that racing clients of one configuration build it once.
    pub fn sibling(
        &self,
        key: &str,
        build: impl FnOnce() -> Result<GraspEnv, ServeError>,
    ) -> Result<GraspEnv, ServeError> {
        let mut envs = self.envs.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, env)) = envs.iter().find(|(k, _)| k == key) {
            return Ok(env.sibling());
        }
        let env = build()?;
        if envs.len() == ENV_CACHE {
            envs.remove(0);
        }
        let out = env.sibling();
        envs.push((key.to_string(), env));
        Ok(out)
    }
}

/// A setting's value as JSON, for the error messages and for serde.
fn settings_json(
    settings: &HashMap<String, Tensor>,
    allowed: &[&str],
) -> Result<serde_json::Map<String, serde_json::Value>, ServeError> {
    let mut out = serde_json::Map::new();
    let mut names: Vec<&String> = settings.keys().collect();
    names.sort();
    for name in names {
        if !allowed.contains(&name.as_str()) {
            return Err(ServeError::argument(
                name.as_str(),
                "given",
                format!("unknown setting; known: {}", allowed.join(", ")),
            ));
        }
        out.insert(name.clone(), tensor::to_json(&settings[name], name)?);
    }
    Ok(out)
}

fn seed_of(v: &serde_json::Value, field: &str) -> Result<u64, ServeError> {
    v.as_u64().ok_or_else(|| ServeError::argument(field, v, "a seed is an integer in 0-2^64-1"))
}

impl World {
    /// A world from create-world `settings`: `id` (required, one of [`ENV_IDS`]), `seed` (of
    /// the episodes that start without one; default 0), `grasp_config` (a JSON object of
    /// [`GraspConfig`] fields) and any of the env's settings ([`EnvSettings`]).
    ///
    /// A world whose full observation would not fit in `max_bytes` (the server's message limit)
    /// is refused before anything is built: a step could not be answered, and the limit bounds
    /// what one client can make the server render.
    pub fn create(
        settings: &HashMap<String, Tensor>,
        access: &DataAccess,
        cache: &EnvCache,
        max_bytes: usize,
    ) -> Result<World, ServeError> {
        let names = env_setting_names();
        let known: Vec<&str> = WORLD_SETTINGS.iter().copied().chain(names.iter().map(String::as_str)).collect();
        let mut json = settings_json(settings, &known)?;
        let id = json.remove("id").ok_or_else(|| {
            ServeError::argument("id", "missing", format!("a world needs an env id: one of {}", ENV_IDS.join(", ")))
        })?;
        let id = id
            .as_str()
            .filter(|s| ENV_IDS.contains(s))
            .ok_or_else(|| ServeError::argument("id", &id, format!("expected one of {}", ENV_IDS.join(", "))))?;
        let seed = json.remove("seed").map(|v| seed_of(&v, "seed")).transpose()?.unwrap_or(0);
        let render_size = match json.remove("render_size") {
            None => DEFAULT_RENDER_SIZE,
            Some(v) => match serde_json::from_value::<[usize; 2]>(v.clone()) {
                Ok(s) if s.iter().all(|e| PICTURE_EDGE_RANGE.contains(e)) => s,
                _ => {
                    let range = format!("{}-{}", PICTURE_EDGE_RANGE.start(), PICTURE_EDGE_RANGE.end());
                    return Err(ServeError::argument("render_size", v, format!("width and height in {range}")));
                }
            },
        };
        let grasp = match json.remove("grasp_config") {
            None => GraspConfig::default(),
            Some(serde_json::Value::String(s)) => serde_json::from_str(&s)
                .map_err(|e| ServeError::argument("grasp_config", format!("{s:?}"), e.to_string()))?,
            Some(v) => return Err(ServeError::argument("grasp_config", v, "a JSON object in a string")),
        };
        if id == "R2S2RClutterRemoval" && !json.contains_key("clutter") {
            json.insert("clutter".into(), true.into());
        }
        // Field by field, so that an error names the setting.
        for (k, v) in &json {
            let one = serde_json::Value::Object([(k.clone(), v.clone())].into_iter().collect());
            serde_json::from_value::<EnvSettings>(one)
                .map_err(|e| ServeError::argument(k.as_str(), v, e.to_string()))?;
        }
        let s: EnvSettings = serde_json::from_value(serde_json::Value::Object(json))
            .map_err(|e| ServeError::argument("settings", "given", e.to_string()))?;
        let key = serde_json::to_string(&(&s, &grasp)).unwrap_or_default();
        let params = s.params(grasp)?;
        let o = &params.obs;
        // Depth or TSDF values and their labels, 4 bytes each, or 16 bytes a point; every view
        // the rig could have.
        let worst = match o.mode {
            ObsMode::Depth => {
                let pixels = o.intrinsics.width.saturating_mul(o.intrinsics.height);
                pixels.saturating_mul(s.num_cameras.max(1)).saturating_mul(8)
            }
            ObsMode::Tsdf => o.tsdf_resolution.saturating_pow(3).saturating_mul(8),
            ObsMode::Pointcloud => o.points.saturating_mul(16),
        };
        if worst > max_bytes {
            return Err(ServeError::argument(
                "settings",
                format!("an observation of {worst} bytes"),
                format!("more than the server's message limit of {max_bytes} bytes (--max-message-bytes)"),
            ));
        }
        let env = cache.sibling(&key, || {
            let scenes = access.scenes(&s.scenes)?;
            let replica = s.replica.as_deref().map(|r| access.path("replica", r)).transpose()?;
            let gripper_path = access.gripper(&s.gripper)?;
            let (urdf, manifest) = gripper_files(&gripper_path).map_err(crate::env::EnvError::from)?;
            let root = urdf.parent().map(|p| p.to_path_buf());
            let model = GripperModel::load(&urdf, &manifest, root.as_deref()).map_err(crate::env::EnvError::from)?;
            let set = SceneSet::load(&scenes, &s.split, replica.as_deref())?;
            Ok(GraspEnv::new(set, model, params)?)
        })?;
        let (fields, specs) = specs_of(&env, render_size);
        let cameras = env.camera_matrices();
        let spec_json = serde_json::to_string(&env.spec()).unwrap_or_default();
        Ok(World {
            env,
            fields,
            specs,
            phase: Phase::Fresh,
            frame: None,
            seed,
            auto_episodes: 0,
            cameras,
            spec_json,
            render_size,
        })
    }

    /// The action and observation specs (the same at every join and reset).
    pub fn specs(&self) -> ActionObservationSpecs {
        self.specs.clone()
    }

    /// Resets the episode with reset `settings` (`seed`, `scene_index`, `scene_id`, `variant`,
    /// `target`; without a seed, the world's next one): the next step returns its observation.
    pub fn reset(&mut self, settings: &HashMap<String, Tensor>) -> Result<(), ServeError> {
        let json = settings_json(settings, &RESET_SETTINGS)?;
        let seed = match json.get("seed") {
            Some(v) => seed_of(v, "seed")?,
            None => self.next_seed(),
        };
        let text = |k: &str| {
            json.get(k)
                .map(|v| v.as_str().map(str::to_string).ok_or_else(|| ServeError::argument(k, v, "expected a string")))
        };
        let options = ResetOptions {
            scene_index: json
                .get("scene_index")
                .map(|v| {
                    v.as_u64()
                        .map(|i| i as usize)
                        .ok_or_else(|| ServeError::argument("scene_index", v, "expected an index"))
                })
                .transpose()?,
            scene_id: text("scene_id").transpose()?,
            variant: text("variant").transpose()?.map(|v| v.parse()).transpose()?,
            target: text("target").transpose()?.map(|v| v.parse()).transpose()?,
        };
        let (obs, info) = self.env.reset(seed, &options)?;
        self.frame = Some(Frame { obs, info, result: None });
        self.phase = Phase::Ready;
        Ok(())
    }

    /// Forgets the episode; `settings` may give a new `seed` for the episodes to come.
    pub fn reset_world(&mut self, settings: &HashMap<String, Tensor>) -> Result<(), ServeError> {
        let json = settings_json(settings, &["seed"])?;
        if let Some(v) = json.get("seed") {
            self.seed = seed_of(v, "seed")?;
            self.auto_episodes = 0;
        }
        self.phase = Phase::Fresh;
        self.frame = None;
        Ok(())
    }

    /// Checks `requested` observation uids before anything runs.
    pub fn check_requested(&self, requested: &[u64]) -> Result<(), ServeError> {
        match requested.iter().find(|&&u| u == 0 || u as usize > self.fields.len()) {
            Some(u) => Err(ServeError::argument(
                "requested_observations",
                u,
                format!("no observation with uid {u}; the world's are 1-{}", self.fields.len()),
            )),
            None => Ok(()),
        }
    }

    /// One step of the protocol: starts an episode (actions ignored) or executes the `grasp`
    /// action, and returns the `requested` observations.
    pub fn step(&mut self, actions: &HashMap<u64, Tensor>, requested: &[u64]) -> Result<StepResponse, ServeError> {
        self.check_requested(requested)?;
        let state = match self.phase {
            Phase::Fresh | Phase::Ended => {
                let seed = self.next_seed();
                let (obs, info) = self.env.reset(seed, &ResetOptions::default())?;
                self.frame = Some(Frame { obs, info, result: None });
                self.phase = Phase::Running;
                EnvironmentStateType::Running
            }
            Phase::Ready => {
                self.phase = Phase::Running;
                EnvironmentStateType::Running
            }
            Phase::Running => {
                let action = read_action(actions)?;
                let r = self.env.step(&action)?;
                let state = if r.terminated {
                    EnvironmentStateType::Terminated
                } else if r.truncated {
                    EnvironmentStateType::Interrupted
                } else {
                    EnvironmentStateType::Running
                };
                if state != EnvironmentStateType::Running {
                    self.phase = Phase::Ended;
                }
                self.frame = Some(Frame { obs: r.observation.clone(), info: r.info.clone(), result: Some(r) });
                state
            }
        };
        let mut observations = HashMap::new();
        let frame = self.frame.as_ref().expect("a step leaves a frame");
        for &uid in requested {
            observations.entry(uid).or_insert_with(|| self.tensor(self.fields[uid as usize - 1], frame));
        }
        Ok(StepResponse { state: state as i32, observations })
    }

    fn next_seed(&mut self) -> u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(self.auto_episodes);
        self.auto_episodes += 1;
        // Below 2^63, as the Python env's own episode seeds are.
        rng.next_u64() >> 1
    }

    fn tensor(&self, field: Field, f: &Frame) -> Tensor {
        let p = &self.env.params().obs;
        let views = self.env.cameras().len();
        let (w, h) = (p.intrinsics.width, p.intrinsics.height);
        let seg = |shape: &[usize]| tensor::uint32s(shape, f.obs.segmentation.iter().map(|&s| s as u32).collect());
        match field {
            Field::Depth => tensor::floats(&[views, h, w], f.obs.depth.clone()),
            Field::Segmentation => match p.mode {
                ObsMode::Depth => seg(&[views, h, w]),
                ObsMode::Pointcloud => seg(&[p.points]),
                ObsMode::Tsdf => seg(&[p.tsdf_resolution; 3]),
            },
            Field::Intrinsics => tensor::floats(&[views, 3, 3], self.cameras.0.clone()),
            Field::Extrinsics => tensor::floats(&[views, 4, 4], self.cameras.1.clone()),
            Field::Points => tensor::floats(&[p.points, 3], f.obs.points.clone()),
            Field::Tsdf => tensor::floats(&[p.tsdf_resolution; 3], f.obs.tsdf.clone()),
            Field::Target => tensor::int32s(&[1], vec![f.obs.target as i32]),
            Field::Reward => tensor::double(f.result.as_ref().map_or(0.0, |r| r.reward)),
            Field::Spec => tensor::string(&self.spec_json),
            Field::RenderRgb => {
                let [rw, rh] = self.render_size;
                // The size was checked at creation and an episode exists: rendering cannot fail.
                let img = self.env.render_rgb(rw, rh).unwrap_or(crate::sensing::RgbImage {
                    width: 2 * rw,
                    height: rh,
                    data: vec![0; 6 * rw * rh],
                });
                tensor::uint8s(&[img.height, img.width, 3], img.data)
            }
            Field::RenderDepth => tensor::floats(&[h, w], self.env.render_depth().unwrap_or_else(|_| vec![0.0; w * h])),
            Field::Info(i) => info_tensor(i, &f.info),
            Field::Outcome(o) => outcome_tensor(o, f.result.as_ref()),
        }
    }
}

/// The names of [`EnvSettings`]' fields, read off its serialized defaults.
fn env_setting_names() -> Vec<String> {
    match serde_json::to_value(EnvSettings::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// The `grasp` action of a step: required, doubles in [−1, 1], finite.
fn read_action(actions: &HashMap<u64, Tensor>) -> Result<Vec<f64>, ServeError> {
    if let Some(uid) = actions.keys().find(|&&u| u != 1) {
        return Err(ServeError::argument(
            "actions",
            uid,
            format!("no action with uid {uid}; the world's one action is uid 1 ({ACTION_NAME})"),
        ));
    }
    let t = actions.get(&1).ok_or_else(|| {
        ServeError::argument(ACTION_NAME, "missing", "a step mid-episode needs the grasp action (uid 1)")
    })?;
    let a = tensor::read_doubles(t, ACTION_NAME, ACTION_LEN)?;
    if let Some((i, v)) = a.iter().enumerate().find(|(_, v)| !(-1.0..=1.0).contains(*v)) {
        let reason = if v.is_finite() {
            "outside the action's bounds [-1, 1]"
        } else {
            "must be finite (NaN and ±inf are refused)"
        };
        return Err(ServeError::argument(format!("{ACTION_NAME}[{i}]"), v, reason));
    }
    Ok(a)
}

fn info_tensor(i: InfoField, info: &EnvInfo) -> Tensor {
    match i {
        InfoField::SceneId => tensor::string(&info.scene_id),
        InfoField::SceneIndex => tensor::int64(info.scene_index as i64),
        InfoField::Split => tensor::string(&info.split),
        InfoField::Variant => tensor::string(info.variant.name()),
        InfoField::EpisodeSeed => tensor::uint64(info.episode_seed),
        InfoField::TargetId => tensor::int64(info.target as i64),
        InfoField::ObjectsLeft => tensor::int64(info.objects_left as i64),
        InfoField::Attempts => tensor::int64(info.attempts as i64),
        InfoField::ProtocolVersion => tensor::int64(PROTOCOL_VERSION as i64),
    }
}

fn outcome_tensor(o: OutcomeField, r: Option<&StepResult>) -> Tensor {
    let out = r.map(|r| &r.outcome);
    let num = |f: fn(&crate::sim::Outcome) -> f64| tensor::double(out.map_or(0.0, f));
    match o {
        OutcomeField::IsSuccess => tensor::boolean(out.is_some_and(|o| o.is_success)),
        OutcomeField::FailureReason => tensor::string(out.and_then(|o| o.failure_reason).map_or("", |f| f.name())),
        OutcomeField::GraspedObjectId => tensor::int64(r.map_or(0, |r| r.grasped_object_id as i64)),
        OutcomeField::JudgedObjectId => tensor::int64(r.map_or(0, |r| r.judged_object_id as i64)),
        OutcomeField::NeighboursDisturbed => tensor::boolean(r.is_some_and(|r| r.neighbours_disturbed)),
        OutcomeField::GraspWidth => num(|o| o.width),
        OutcomeField::TargetHeight => num(|o| o.target_height),
        OutcomeField::MaxNeighbourTilt => num(|o| o.max_neighbour_tilt),
        OutcomeField::MaxNeighbourShift => num(|o| o.max_neighbour_shift),
        OutcomeField::PathLength => num(|o| o.path_length),
    }
}

/// The observation fields of `env` (uid = index + 1) and the specs.
fn specs_of(env: &GraspEnv, render_size: [usize; 2]) -> (Vec<Field>, ActionObservationSpecs) {
    let p = &env.params().obs;
    let views = env.cameras().len();
    let (w, h) = (p.intrinsics.width, p.intrinsics.height);
    let f32s = |lo: f32, hi: f32| Some((Bound::Floats(vec![lo]), Bound::Floats(vec![hi])));
    let ids = Some((Bound::Uint32s(vec![0]), Bound::Uint32s(vec![TABLE_ID as u32])));
    let mut list: Vec<(Field, TensorSpec)> = Vec::new();
    match p.mode {
        ObsMode::Depth => {
            list.push((Field::Depth, tensor::spec("depth", DataType::Float, &[views, h, w], f32s(0.0, MAX_DEPTH))));
            list.push((Field::Segmentation, tensor::spec("segmentation", DataType::Uint32, &[views, h, w], ids)));
            list.push((
                Field::Intrinsics,
                tensor::spec("intrinsics", DataType::Float, &[views, 3, 3], f32s(-1e6, 1e6)),
            ));
            list.push((
                Field::Extrinsics,
                tensor::spec("extrinsics", DataType::Float, &[views, 4, 4], f32s(-1e6, 1e6)),
            ));
        }
        ObsMode::Pointcloud => {
            let ws = &env.params().workspace;
            let tile = |c: &[f64; 3]| Bound::Floats((0..p.points).flat_map(|_| c.iter().map(|&v| v as f32)).collect());
            let bounds = Some((tile(&ws.min), tile(&ws.max)));
            list.push((Field::Points, tensor::spec("points", DataType::Float, &[p.points, 3], bounds)));
            list.push((Field::Segmentation, tensor::spec("segmentation", DataType::Uint32, &[p.points], ids)));
        }
        ObsMode::Tsdf => {
            let r = p.tsdf_resolution;
            list.push((Field::Tsdf, tensor::spec("tsdf", DataType::Float, &[r, r, r], f32s(0.0, 1.0))));
            list.push((Field::Segmentation, tensor::spec("segmentation", DataType::Uint32, &[r, r, r], ids)));
        }
    }
    let most = env.scene_set().max_objects() as i32;
    let target = Some((Bound::Int32s(vec![0]), Bound::Int32s(vec![most])));
    list.push((Field::Target, tensor::spec("target", DataType::Int32, &[1], target)));
    let unit = Some((Bound::Doubles(vec![0.0]), Bound::Doubles(vec![1.0])));
    list.push((Field::Reward, tensor::spec("reward", DataType::Double, &[], unit)));
    list.push((Field::Spec, tensor::spec("spec", DataType::String, &[], None)));
    let [rw, rh] = render_size;
    let bytes = Some((Bound::Uint8s(vec![0]), Bound::Uint8s(vec![255])));
    list.push((Field::RenderRgb, tensor::spec("render_rgb", DataType::Uint8, &[rh, 2 * rw, 3], bytes)));
    list.push((Field::RenderDepth, tensor::spec("render_depth", DataType::Float, &[h, w], f32s(0.0, MAX_DEPTH))));
    for (name, f, t) in INFO {
        list.push((Field::Info(f), tensor::spec(&format!("info.{name}"), t, &[], None)));
    }
    for (name, f, t) in OUTCOME {
        list.push((Field::Outcome(f), tensor::spec(&format!("outcome.{name}"), t, &[], None)));
    }
    let action_bounds = Some((Bound::Doubles(vec![-1.0]), Bound::Doubles(vec![1.0])));
    let actions =
        [(1u64, tensor::spec(ACTION_NAME, DataType::Double, &[ACTION_LEN], action_bounds))].into_iter().collect();
    let observations = list.iter().enumerate().map(|(i, (_, s))| (i as u64 + 1, s.clone())).collect();
    (list.into_iter().map(|(f, _)| f).collect(), ActionObservationSpecs { actions, observations })
}
