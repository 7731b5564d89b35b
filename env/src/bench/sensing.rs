//! `r2s2r bench sensing`: the sensing tasks of the shared peer harness (`shared/bench/sensing`)
//! on its input folder, timed the way its Python harnesses time them, one JSON line per task.
//!
//! The input: `scene.json` (mesh files and ids, TSDF and point-cloud parameters),
//! `cameras.json` (OpenCV pinholes with camera-to-world poses), binary PLY meshes in world
//! coordinates, `depth.npy` (the TSDF input, Open3D's depth of the six views) and
//! `pointcloud.npy` with `pointcloud_is_outlier.npy`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{Map, Value, json};

use super::{cpu_time_s, load1, median};
use crate::math::Point3;
use crate::mesh::TriMesh;
use crate::sensing::{
    BACKGROUND_ID, Camera, DepthView, NpyArray, ObjectCloudParams, Observation, PointCloud, Renderer, SensingError,
    TABLE_ID, Tsdf, TsdfParams, estimate_normals, remove_radius_outliers, remove_statistical_outliers,
};

/// Every task this bench knows, in the order it runs them. The first seven are the peers';
/// `object_clouds` (rendered views to filtered per-object clouds) and `pc_radius_outlier` are ours.
pub const SENSING_TASKS: [&str; 9] = [
    "raycast_build",
    "depth_seg",
    "tsdf_40",
    "tsdf_120",
    "pc_outlier",
    "pc_radius_outlier",
    "pc_voxel",
    "pc_normals",
    "object_clouds",
];

/// What to run and where the input is.
#[derive(Clone, Debug)]
pub struct SensingBenchParams {
    /// The shared input folder.
    pub input: PathBuf,
    /// Timed repetitions per task (≥ 1).
    pub reps: usize,
    /// Untimed repetitions first.
    pub warmup: usize,
    /// Rayon threads (≥ 1); the JSON lines report it.
    pub threads: usize,
    /// Tasks to run; empty = all of [`SENSING_TASKS`].
    pub tasks: Vec<String>,
    /// Where to write the `depth_seg` depth (V×H×W float32 `.npy`), if anywhere.
    pub save_depth: Option<PathBuf>,
    /// Where to write the `depth_seg` segmentation (V×H×W int16 `.npy`, mesh id, −1 = no hit).
    pub save_seg: Option<PathBuf>,
}

/// The shared input, loaded.
struct Input {
    /// Meshes with their mask ids: the table as [`TABLE_ID`], mesh id k as k.
    meshes: Vec<(TriMesh, u16)>,
    cameras: Vec<Camera>,
    depth: Vec<Vec<f32>>,
    tsdf: Value,
    cloud: Value,
    points: Vec<Point3>,
    planted: Vec<bool>,
}

fn bad(path: &Path, reason: impl Into<String>) -> SensingError {
    SensingError::BadFile { path: path.display().to_string(), reason: reason.into() }
}

fn read_json(path: &Path) -> Result<Value, SensingError> {
    let text = std::fs::read_to_string(path).map_err(|e| SensingError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| bad(path, e.to_string()))
}

fn read_npy(path: &Path) -> Result<NpyArray, SensingError> {
    let bytes = std::fs::read(path).map_err(|e| SensingError::io(path, e))?;
    NpyArray::from_npy(&bytes).map_err(|e| bad(path, e))
}

fn field<'a>(v: &'a Value, path: &Path, name: &str) -> Result<&'a Value, SensingError> {
    v.get(name).ok_or_else(|| bad(path, format!("no field '{name}'")))
}

fn number(v: &Value, path: &Path, name: &str) -> Result<f64, SensingError> {
    field(v, path, name)?.as_f64().ok_or_else(|| bad(path, format!("{name} = {} is not a number", v[name])))
}

fn load(dir: &Path) -> Result<Input, SensingError> {
    let scene_path = dir.join("scene.json");
    let scene = read_json(&scene_path)?;
    let mut meshes = Vec::new();
    for (k, m) in field(&scene, &scene_path, "meshes")?.as_array().into_iter().flatten().enumerate() {
        let file = m["file"].as_str().ok_or_else(|| bad(&scene_path, format!("meshes[{k}].file is not a string")))?;
        let id = m["id"]
            .as_u64()
            .filter(|&i| i < TABLE_ID as u64)
            .ok_or_else(|| bad(&scene_path, format!("meshes[{k}].id = {} is not an id in 0..65535", m["id"])))?;
        let path = dir.join(file);
        let mesh = crate::mesh::read_ply(&path).map_err(|e| bad(&path, e.to_string()))?;
        // Segmentation id 0 is the table there; here 0 means background.
        let mask = if m["kind"] == "table" { TABLE_ID } else { id as u16 };
        meshes.push((mesh, mask));
    }
    let cam_path = dir.join("cameras.json");
    let cams = read_json(&cam_path)?;
    let (w, h) = (number(&cams, &cam_path, "width")? as usize, number(&cams, &cam_path, "height")? as usize);
    let mut cameras = Vec::new();
    for c in field(&cams, &cam_path, "cameras")?.as_array().into_iter().flatten() {
        let num = |r: &Value| r.as_array().map(|r| r.iter().filter_map(Value::as_f64).collect::<Vec<_>>());
        let rows: Vec<Vec<f64>> =
            field(c, &cam_path, "T_world_camera")?.as_array().into_iter().flatten().filter_map(num).collect();
        if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
            return Err(bad(&cam_path, format!("cameras[{}].T_world_camera is not 4 × 4 numbers", cameras.len())));
        }
        let (fx, fy, cx, cy) = (
            number(c, &cam_path, "fx")?,
            number(c, &cam_path, "fy")?,
            number(c, &cam_path, "cx")?,
            number(c, &cam_path, "cy")?,
        );
        let k = [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]];
        let t: [[f64; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| rows[r][c]));
        let camera = Camera::from_matrices(w, h, &k, &t, cameras.len()).map_err(|e| bad(&cam_path, e.to_string()))?;
        camera.validate(cameras.len())?;
        cameras.push(camera);
    }
    let depth_path = dir.join(field(&scene, &scene_path, "depth")?.as_str().unwrap_or("depth.npy"));
    let depth = read_npy(&depth_path)?.to_f32().ok_or_else(|| bad(&depth_path, "not float32"))?;
    if depth.len() != cameras.len() * w * h {
        return Err(bad(&depth_path, format!("{} values, not views × H × W = {}", depth.len(), cameras.len() * w * h)));
    }
    let depth = depth.chunks_exact(w * h).map(<[f32]>::to_vec).collect();
    let cloud = field(&scene, &scene_path, "pointcloud")?.clone();
    let pc_path = dir.join(cloud["file"].as_str().unwrap_or("pointcloud.npy"));
    let xyz = read_npy(&pc_path)?.to_f32().ok_or_else(|| bad(&pc_path, "not float32"))?;
    let points = xyz.chunks_exact(3).map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    let flag_path = dir.join(cloud["outlier_mask"].as_str().unwrap_or("pointcloud_is_outlier.npy"));
    let planted = read_npy(&flag_path)?.data.iter().map(|&b| b != 0).collect();
    Ok(Input { meshes, cameras, depth, tsdf: field(&scene, &scene_path, "tsdf")?.clone(), cloud, points, planted })
}

/// Times `f` `reps` times after `warmup` untimed calls: the harness's median, min, max and CPU.
fn measure<T>(reps: usize, warmup: usize, mut f: impl FnMut() -> T) -> Map<String, Value> {
    for _ in 0..warmup {
        std::hint::black_box(f());
    }
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (t0, c0) = (Instant::now(), cpu_time_s());
        std::hint::black_box(f());
        let (c1, t1) = (cpu_time_s(), t0.elapsed().as_secs_f64());
        wall.push(t1 * 1e3);
        cpu.push((c1 - c0) * 1e3);
    }
    let round = |x: f64| (x * 1e3).round() / 1e3;
    let mut m = Map::new();
    m.insert("min_ms".into(), json!(round(wall.iter().cloned().fold(f64::INFINITY, f64::min))));
    m.insert("max_ms".into(), json!(round(wall.iter().cloned().fold(0.0, f64::max))));
    m.insert("median_ms".into(), json!(round(median(wall))));
    m.insert("cpu_ms".into(), json!(round(median(cpu))));
    m.insert("reps".into(), json!(reps));
    m
}

/// `cloud` down-sampled to `voxel` (m), or a copy when `voxel` is 0.
fn down_sampled(cloud: &PointCloud, voxel: f64) -> PointCloud {
    if voxel > 0.0 { cloud.voxel_down_sample(voxel).unwrap_or_default() } else { cloud.clone() }
}

/// Renders every view.
fn render_all(renderer: &Renderer, cameras: &[Camera]) -> Result<Vec<DepthView>, SensingError> {
    cameras.iter().map(|c| renderer.render(c)).collect()
}

fn tsdf_params(tsdf: &Value, resolution: usize) -> TsdfParams {
    let origin = tsdf["origin"].as_array().map(|o| std::array::from_fn(|i| o[i].as_f64().unwrap_or(0.0)));
    TsdfParams {
        origin: origin.unwrap_or([-0.15, -0.15, -0.05]),
        size: tsdf["length"].as_f64().unwrap_or(0.3),
        resolution,
        truncation_voxels: tsdf["trunc_voxels"].as_f64().unwrap_or(4.0),
        depth_trunc: tsdf["depth_trunc"].as_f64().unwrap_or(2.0),
    }
}

fn write_npy(path: &Path, a: &NpyArray) -> Result<(), SensingError> {
    crate::io::write_atomic(path, &a.to_npy()).map_err(|e| SensingError::io(path, e))
}

/// Runs the chosen tasks and returns their JSON lines (the fields of the harness's `emit`).
pub fn bench_sensing(params: &SensingBenchParams) -> Result<Vec<String>, SensingError> {
    if params.reps == 0 {
        return Err(SensingError::parameter("reps", 0, "must be ≥ 1"));
    }
    if params.threads == 0 {
        return Err(SensingError::parameter("threads", 0, "must be ≥ 1"));
    }
    if let Some(t) = params.tasks.iter().find(|t| !SENSING_TASKS.contains(&t.as_str())) {
        return Err(SensingError::parameter("tasks", t, "is not a sensing bench task"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(params.threads)
        .build()
        .map_err(|_| SensingError::parameter("threads", params.threads, "could not start that many threads"))?;
    let input = load(&params.input)?;
    pool.install(|| run_tasks(params, &input))
}

fn run_tasks(params: &SensingBenchParams, input: &Input) -> Result<Vec<String>, SensingError> {
    let wanted = |t: &str| params.tasks.is_empty() || params.tasks.iter().any(|x| x == t);
    let mut lines = Vec::new();
    let mut emit = |task: &str, mut m: Map<String, Value>, extra: Value| {
        m.insert("tool".into(), json!("r2s2r"));
        m.insert("task".into(), json!(task));
        m.insert("threads".into(), json!(params.threads));
        m.insert("version".into(), json!(env!("CARGO_PKG_VERSION")));
        m.insert("load1".into(), json!(load1()));
        if let Value::Object(e) = extra {
            m.extend(e);
        }
        lines.push(Value::Object(m).to_string());
    };
    let (reps, warmup) = (params.reps, params.warmup);
    let meshes: Vec<(&TriMesh, u16)> = input.meshes.iter().map(|(m, id)| (m, *id)).collect();
    let renderer = Renderer::from_meshes(meshes.iter().copied())?;
    if wanted("raycast_build") {
        let m = measure(reps, warmup, || Renderer::from_meshes(meshes.iter().copied()));
        emit("raycast_build", m, json!({ "triangles": renderer.triangles() }));
    }
    let views = render_all(&renderer, &input.cameras)?;
    if wanted("depth_seg") {
        let m = measure(reps, warmup, || render_all(&renderer, &input.cameras));
        let hits: usize = views.iter().map(|v| v.depth.iter().filter(|&&z| z > 0.0).count()).sum();
        emit("depth_seg", m, json!({ "views": views.len(), "hit_pixels": hits }));
    }
    if let (Some(path), Some(v)) = (&params.save_depth, views.first()) {
        let depth: Vec<f32> = views.iter().flat_map(|v| v.depth.iter().copied()).collect();
        write_npy(path, &NpyArray::from_f32(&[views.len(), v.height, v.width], &depth))?;
    }
    if let (Some(path), Some(v)) = (&params.save_seg, views.first()) {
        let seg: Vec<i16> = views
            .iter()
            .flat_map(|v| v.mask.iter())
            .map(|&id| match id {
                BACKGROUND_ID => -1,
                TABLE_ID => 0,
                id => id as i16,
            })
            .collect();
        write_npy(path, &NpyArray::from_i16(&[views.len(), v.height, v.width], &seg))?;
    }
    let depths: Vec<&[f32]> = input.depth.iter().map(Vec::as_slice).collect();
    for res in input.tsdf["resolutions"].as_array().into_iter().flatten().filter_map(Value::as_u64) {
        let task = format!("tsdf_{res}");
        if !wanted(&task) {
            continue;
        }
        let p = tsdf_params(&input.tsdf, res as usize);
        let fuse = || -> Result<Tsdf, SensingError> {
            let mut t = Tsdf::new(p.clone())?;
            t.integrate_views(&depths, &input.cameras)?;
            Ok(t)
        };
        let t = fuse()?;
        let m = measure(reps, warmup, fuse);
        let extra =
            json!({ "voxels": res.pow(3), "observed_voxels": t.observed_voxels(), "band_voxels": t.band_voxels() });
        emit(&task, m, extra);
    }
    let pts = &input.points;
    let sor = &input.cloud["outlier_filter"];
    let (k, ratio) = (sor["nb_neighbors"].as_u64().unwrap_or(20) as usize, sor["std_ratio"].as_f64().unwrap_or(2.0));
    if wanted("pc_outlier") {
        let kept = remove_statistical_outliers(pts, k, ratio)?;
        let mut removed = vec![true; pts.len()];
        kept.iter().for_each(|&i| removed[i] = false);
        let planted = (0..pts.len()).filter(|&i| removed[i] && input.planted[i]).count();
        let inliers = (0..pts.len()).filter(|&i| removed[i] && !input.planted[i]).count();
        let m = measure(reps, warmup, || remove_statistical_outliers(pts, k, ratio));
        let extra =
            json!({ "points": pts.len(), "kept": kept.len(), "planted_removed": planted, "inliers_removed": inliers });
        emit("pc_outlier", m, extra);
    }
    if wanted("pc_radius_outlier") {
        // 16 neighbours within 1 cm: the planted points are ≥ 5 cm from any surface.
        let kept = remove_radius_outliers(pts, 16, 0.01)?;
        let m = measure(reps, warmup, || remove_radius_outliers(pts, 16, 0.01));
        emit(
            "pc_radius_outlier",
            m,
            json!({ "points": pts.len(), "kept": kept.len(), "nb_points": 16, "radius": 0.01 }),
        );
    }
    let voxel = input.cloud["voxel_size"].as_f64().unwrap_or(0.005);
    let cloud = PointCloud::from_points(pts.clone());
    if wanted("pc_voxel") {
        let kept = cloud.voxel_down_sample(voxel)?.len();
        let m = measure(reps, warmup, || cloud.voxel_down_sample(voxel));
        emit("pc_voxel", m, json!({ "points": pts.len(), "kept": kept }));
    }
    if wanted("pc_normals") {
        let knn = input.cloud["normals_knn"].as_u64().unwrap_or(30) as usize;
        let m = measure(reps, warmup, || estimate_normals(pts, knn, None));
        emit("pc_normals", m, json!({ "points": pts.len() }));
    }
    if wanted("object_clouds") {
        let objects = input.meshes.iter().filter(|(_, id)| *id != TABLE_ID).map(|(_, id)| *id as usize).max();
        let obs = Observation {
            cameras: input.cameras.clone(),
            depth: views.iter().map(|v| v.depth.clone()).collect(),
            masks: views.iter().map(|v| v.mask.clone()).collect(),
            scene: None,
        };
        let objects = objects.unwrap_or(0);
        // As is (every pixel a point) and with a 3 mm down-sampling, which merges the views' overlap.
        for (task, voxel) in [("object_clouds", 0.0), ("object_clouds_voxel3mm", 0.003)] {
            let p = ObjectCloudParams { voxel, ..Default::default() };
            let clouds = obs.object_clouds(objects, &p)?;
            let m = measure(reps, warmup, || obs.object_clouds(objects, &p));
            let points = clouds.iter().map(PointCloud::len).sum::<usize>();
            let mut extra = json!({ "views": obs.views(), "objects": objects, "voxel": voxel, "points": points });
            // Where the time goes: the same three stages, each timed alone (medians, ms).
            let raw = ObjectCloudParams { voxel: 0.0, nb_neighbors: 0, ..p.clone() };
            let split = obs.object_clouds(objects, &raw)?;
            let down: Vec<PointCloud> = split.iter().map(|c| down_sampled(c, voxel)).collect();
            let stages = [
                ("fuse_split_ms", measure(reps, 0, || obs.object_clouds(objects, &raw))),
                (
                    "down_sample_ms",
                    measure(reps, 0, || split.iter().map(|c| down_sampled(c, voxel)).collect::<Vec<_>>()),
                ),
                (
                    "outliers_ms",
                    measure(reps, 0, || {
                        down.iter()
                            .map(|c| remove_statistical_outliers(&c.points, p.nb_neighbors, p.std_ratio))
                            .collect::<Vec<_>>()
                    }),
                ),
            ];
            for (name, m) in stages {
                extra[name] = m["median_ms"].clone();
            }
            emit(task, m, extra);
        }
    }
    Ok(lines)
}
