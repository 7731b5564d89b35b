//! A digital replica of an observed scene: the paper's Algorithm 1.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use super::{
    CloudCheckParams, CloudVerdict, MiseParams, ReconstructError, ShapeMethod, check_cloud, reconstruct_object_mesh,
};
use crate::math::{Isometry3, Point3, Real};
use crate::mesh::{DecompositionParams, TriMesh, convex_decompose, convex_decompose_cached, simplify};
use crate::objects::ObjectModel;
use crate::scene::{Scene, SceneObject, SceneSource};
use crate::sensing::{ObjectCloudParams, Observation};

/// Knobs of [`reconstruct_scene`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReconstructParams {
    /// Outlier removal and the bad-input rules.
    pub check: CloudCheckParams,
    /// MISE, for learned methods.
    pub mise: MiseParams,
    /// Convex decomposition of every reconstructed mesh.
    pub decomposition: DecompositionParams,
    /// Where decompositions are cached (default none: always computed).
    pub cache_dir: Option<PathBuf>,
    /// Triangles a reconstructed mesh is simplified to (default 20 000; 0 keeps all). The
    /// 128³ isosurface has 10⁵-6·10⁵; at 20 000 the simplified mesh scored IoU ≥ 0.996 against
    /// it on every test object, and replica files are ten times smaller.
    pub max_faces: usize,
    /// Accept a replica in which the method built no object, each having fallen back to its
    /// convex hull or been left out (default false: that is an error, [`ReconstructError::NothingBuilt`]).
    pub allow_fallback: bool,
}

impl Default for ReconstructParams {
    fn default() -> Self {
        ReconstructParams {
            check: CloudCheckParams::default(),
            mise: MiseParams::default(),
            decomposition: DecompositionParams::default(),
            cache_dir: None,
            max_faces: 20_000,
            allow_fallback: false,
        }
    }
}

/// The method name of a fallback: the convex hull of the object's cloud.
const HULL: &str = "hull";

/// What happened to each object, beside the replica.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplicaReport {
    /// Per source object: the points of its cloud (before filtering).
    pub cloud_points: Vec<usize>,
    /// Per source object: its index in the replica, or `None` if it was left out.
    pub replica_index: Vec<Option<usize>>,
    /// Per source object: the method that built its shape (the method asked for, or `hull`
    /// where it fell back), or `None` if it was left out.
    pub methods: Vec<Option<String>>,
    /// Warnings and fallbacks, also recorded in the replica's source.
    pub notes: Vec<String>,
    /// Occupancy queries made by MISE, over all objects.
    pub evaluated: usize,
    /// Wall-clock seconds of each stage, over all objects.
    pub seconds: StageSeconds,
}

/// Where a replica's time went, in seconds summed over objects.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageSeconds {
    /// Fusing the views into object clouds, outlier removal and the bad-input rules.
    pub clouds: f64,
    /// The method's mesh: for a learned one, encoding, MISE, the isosurface and placement.
    pub shape: f64,
    /// Convex decomposition (or reading it from the cache).
    pub decompose: f64,
}

/// Builds the replica of `scene` from its observation `obs` with `method`.
///
/// Per object: its fused cloud (instance masks are the segmentation) → outlier removal and the
/// bad-input rules of [`check_cloud`] → the method's world-frame mesh, [`simplify`]-ed to
/// `max_faces` → convex decomposition.
/// A reconstructed object's mesh is stored centred on `T_WO`'s translation with that pose, so
/// `pose · mesh = mesh_W`; its material (density, friction) is the source object's. A method
/// that fails on an object falls back to the cloud's convex hull, with a note.
pub fn reconstruct_scene(
    scene: &Scene,
    obs: &Observation,
    method: &mut ShapeMethod<'_>,
    params: &ReconstructParams,
) -> Result<(Scene, ReplicaReport), ReconstructError> {
    obs.check_depth()?;
    obs.check_scene(&scene.id, scene.objects.len())?;
    if let ShapeMethod::Learned { .. } = method {
        params.mise.validate()?;
    }
    let name = method.name().to_string();
    let mut report = ReplicaReport::default();
    // The method runs on this thread, one object at a time (it may hold a Python model);
    // simplification and decomposition are pure Rust and run on a second one, so object i is
    // decomposed while object i + 1 is reconstructed. Each object's result depends on its mesh
    // alone, so the replica is the same bytes as a sequential run.
    let finished = std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel::<Shaped>();
        let worker = s.spawn(move || rx.into_iter().map(|shaped| finish_object(shaped, params)).collect::<Vec<_>>());
        let shaped = shape_objects(scene, obs, method, params, &mut report, &tx);
        drop(tx);
        let finished = worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        shaped.map(|()| finished)
    })?;
    let built = report.methods.iter().flatten().filter(|m| **m == name).count();
    if built == 0 && !scene.objects.is_empty() && !params.allow_fallback {
        return Err(ReconstructError::NothingBuilt {
            method: name,
            objects: scene.objects.len(),
            first: report.notes.first().cloned().unwrap_or_default(),
        });
    }
    let mut finished = finished.into_iter();
    let mut objects = Vec::new();
    for ((src, slot), made_by) in scene.objects.iter().zip(report.replica_index.iter_mut()).zip(&report.methods) {
        if slot.is_none() {
            continue;
        }
        *slot = Some(objects.len());
        if let ShapeMethod::GroundTruth = method {
            objects.push(src.clone());
            continue;
        }
        let done = finished.next().expect("one finished object per shaped one")?;
        report.seconds.shape += done.simplify_seconds;
        report.seconds.decompose += done.decompose_seconds;
        let mesh = done.mesh;
        let density = src.model.mass / src.model.mesh.volume().max(1e-12);
        let hash = mesh.content_hash();
        let model = ObjectModel {
            // Named after the method that built it: a fallback's id says `hull`.
            id: format!("{}_{}_{}", src.model.id, made_by.as_deref().unwrap_or(&name), &hash[..8.min(hash.len())]),
            category: src.category(),
            mass: (density * mesh.volume()).max(1e-4),
            friction: src.model.friction,
            mesh,
            parts: done.parts,
        };
        let c = done.center;
        objects.push(SceneObject { pose: Isometry3::translation(c.x, c.y, c.z), model: Arc::new(model) });
    }
    let replica = Scene {
        id: format!("{}_{name}", scene.id),
        source: SceneSource::Replica { scene: scene.id.clone(), method: name, notes: report.notes.clone() },
        seed: scene.seed,
        table: scene.table.clone(),
        objects,
    };
    Ok((replica, report))
}

/// One object's world-frame mesh from its method, and the centre to store it around (`T_WO`'s
/// translation for a learned method; `None`: its box's centre).
struct Shaped {
    mesh_w: TriMesh,
    center: Option<Point3>,
}

/// The first half of Algorithm 1 for every object: its cloud, the bad-input rules and the
/// method's mesh, sent to `tx` in object order. Fills the report's clouds, notes, replica slots
/// (`Some` for every object kept, renumbered by the caller), queries and clouds/shape seconds.
fn shape_objects(
    scene: &Scene,
    obs: &Observation,
    method: &mut ShapeMethod<'_>,
    params: &ReconstructParams,
    report: &mut ReplicaReport,
    tx: &std::sync::mpsc::Sender<Shaped>,
) -> Result<(), ReconstructError> {
    let mut clock = Instant::now();
    let mut lap = move || {
        let now = Instant::now();
        let dt = (now - clock).as_secs_f64();
        clock = now;
        dt
    };
    let raw = ObjectCloudParams { voxel: 0.0, nb_neighbors: 0, std_ratio: 2.0 };
    let clouds = obs.object_clouds(scene.objects.len(), &raw)?;
    for (i, (src, cloud)) in scene.objects.iter().zip(&clouds).enumerate() {
        report.cloud_points.push(cloud.len());
        let mut note = |s: String| report.notes.push(format!("object {i} ({}): {s}", src.model.id));
        if let ShapeMethod::GroundTruth = method {
            report.replica_index.push(Some(i));
            report.methods.push(Some(method.name().to_string()));
            continue;
        }
        let verdict = check_cloud(&cloud.points, &params.check)?;
        report.seconds.clouds += lap();
        let points = match verdict {
            CloudVerdict::Skip(why) => {
                note(why);
                report.replica_index.push(None);
                report.methods.push(None);
                continue;
            }
            CloudVerdict::Use { points, note: n } => {
                if let Some(n) = n {
                    note(n);
                }
                points
            }
        };
        let asked = method.name().to_string();
        let (mesh_w, center, made_by) = match method {
            ShapeMethod::GroundTruth => unreachable!("handled above"),
            ShapeMethod::Hull => (convex_hull(&points)?, None, asked),
            ShapeMethod::Retrieval(db) => match db.fit(src.category(), &points) {
                Some((mesh, _, _)) => (mesh, None, asked),
                None => {
                    note(format!("no {} in the retrieval database: fell back to the convex hull", src.category()));
                    (convex_hull(&points)?, None, HULL.into())
                }
            },
            ShapeMethod::Learned { model, .. } => match reconstruct_object_mesh(&points, &mut **model, &params.mise) {
                Ok(r) => {
                    report.evaluated += r.evaluated;
                    (r.mesh, Some(r.normalization.center), asked)
                }
                Err(e) => {
                    note(format!("{e}: fell back to the convex hull"));
                    (convex_hull(&points)?, None, HULL.into())
                }
            },
        };
        report.methods.push(Some(made_by));
        report.seconds.shape += lap();
        report.replica_index.push(Some(i));
        // A closed channel means the worker panicked; the caller's join re-raises that.
        let _ = tx.send(Shaped { mesh_w, center });
    }
    Ok(())
}

/// One object's mesh after simplification and decomposition, centred on `center`.
struct FinishedObject {
    mesh: TriMesh,
    center: Point3,
    parts: Vec<TriMesh>,
    simplify_seconds: f64,
    decompose_seconds: f64,
}

/// Simplifies a world-frame mesh to the face budget, recentres it (on `center`, or its box's
/// centre) and convex-decomposes it.
fn finish_object(
    Shaped { mesh_w, center }: Shaped,
    params: &ReconstructParams,
) -> Result<FinishedObject, ReconstructError> {
    let t0 = Instant::now();
    let mesh_w = if params.max_faces > 0 && mesh_w.triangles.len() > params.max_faces {
        simplify(&mesh_w, params.max_faces)
    } else {
        mesh_w
    };
    let center = center.unwrap_or_else(|| {
        let (lo, hi) = mesh_w.aabb();
        nalgebra::center(&lo, &hi)
    });
    let mesh = TriMesh {
        vertices: mesh_w.vertices.iter().map(|p| Point3::from(p - center.coords)).collect(),
        triangles: mesh_w.triangles,
    };
    let simplify_seconds = t0.elapsed().as_secs_f64();
    let parts = match &params.cache_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| crate::mesh::MeshError::Io { path: dir.clone(), source: e })?;
            convex_decompose_cached(&mesh, &params.decomposition, dir)?.0
        }
        None => convex_decompose(&mesh, &params.decomposition),
    };
    let decompose_seconds = t0.elapsed().as_secs_f64() - simplify_seconds;
    Ok(FinishedObject { mesh, center, parts, simplify_seconds, decompose_seconds })
}

/// The outward convex hull of `points`, the geometric baseline.
pub(crate) fn convex_hull(points: &[Point3]) -> Result<TriMesh, ReconstructError> {
    let pts: Vec<_> = points.iter().map(crate::math::to_glam_point).collect();
    let (v, t) = rapier3d::parry::transformation::convex_hull(&pts);
    let vertices: Vec<Point3> = v.iter().map(|p| Point3::new(p.x as Real, p.y as Real, p.z as Real)).collect();
    let mut hull = TriMesh::new(vertices, t)?;
    if hull.volume() < 0.0 {
        hull.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    if hull.triangles.len() < 4 || hull.volume() <= 0.0 {
        return Err(ReconstructError::BadCloud { reason: format!("{} points span no volume", points.len()) });
    }
    Ok(hull)
}
