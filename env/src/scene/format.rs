//! The scene file: JSON with a format version, referencing binary PLY meshes beside it.
//!
//! ```text
//! DIR/test_0000.json            the scene
//! DIR/meshes/can_0123.ply       the object's surface, canonical frame, metres
//! DIR/meshes/can_0123.parts.ply its convex pieces, one connected component each
//! ```

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{Scene, SceneError, SceneObject, SceneSource, Table};
use crate::io::{check_name, resolve_inside};
use crate::math::{Isometry3, Real, Translation3, UnitQuaternion};
use crate::mesh::{read_parts_ply, read_ply, write_parts_ply, write_ply};
use crate::objects::{Category, ObjectModel};

/// The `format` field of every scene file.
pub const SCENE_FORMAT: &str = "r2s2r-scene";
/// The version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// Largest scene file read, bytes. The shipped scenes take about 450 bytes an object (4.8 kB
/// for 10 objects); 16 MiB is over 30,000 objects, far past any table.
pub const MAX_SCENE_BYTES: u64 = 16 << 20;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    format: String,
    version: u32,
    id: String,
    source: SceneSource,
    seed: u64,
    table: Table,
    objects: Vec<ObjectEntry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    object: String,
    category: Category,
    mesh: String,
    parts: String,
    mass: Real,
    friction: Real,
    pose: PoseEntry,
}

/// A pose as it appears in files: position in metres, quaternion as `[x, y, z, w]`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseEntry {
    position: [Real; 3],
    quaternion: [Real; 4],
}

impl From<&Isometry3> for PoseEntry {
    fn from(p: &Isometry3) -> Self {
        let t = p.translation.vector;
        let q = p.rotation.quaternion();
        PoseEntry { position: [t.x, t.y, t.z], quaternion: [q.i, q.j, q.k, q.w] }
    }
}

/// Writes `scene` as `dir/{id}.json` with its meshes under `dir/meshes/`. Each file is
/// written atomically; meshes already present under the same name are kept.
pub fn save_scene(scene: &Scene, dir: &Path) -> Result<PathBuf, SceneError> {
    // Ids become file names: checked here too, for scenes that were not read from a file.
    let name = |field: &str, id: &str| {
        check_name(id).map_err(|reason| SceneError::BadParameter { field: field.into(), value: id.into(), reason })
    };
    name("id", &scene.id)?;
    for (i, o) in scene.objects.iter().enumerate() {
        name(&format!("objects[{i}].object"), &o.model.id)?;
    }
    let mesh_dir = dir.join("meshes");
    std::fs::create_dir_all(&mesh_dir).map_err(|e| SceneError::Io { path: mesh_dir.clone(), source: e })?;
    let mut objects = Vec::with_capacity(scene.objects.len());
    for obj in &scene.objects {
        let m = &obj.model;
        let mesh = format!("meshes/{}.ply", m.id);
        let parts = format!("meshes/{}.parts.ply", m.id);
        if !dir.join(&mesh).exists() {
            write_ply(&dir.join(&mesh), &m.mesh)?;
        }
        if !dir.join(&parts).exists() {
            write_parts_ply(&dir.join(&parts), &m.parts)?;
        }
        objects.push(ObjectEntry {
            object: m.id.clone(),
            category: m.category,
            mesh,
            parts,
            mass: m.mass,
            friction: m.friction,
            pose: (&obj.pose).into(),
        });
    }
    let file = SceneFile {
        format: SCENE_FORMAT.into(),
        version: SCENE_VERSION,
        id: scene.id.clone(),
        source: scene.source.clone(),
        seed: scene.seed,
        table: scene.table.clone(),
        objects,
    };
    let path = dir.join(format!("{}.json", scene.id));
    let mut bytes = serde_json::to_vec_pretty(&file).expect("scene serialises");
    bytes.push(b'\n');
    crate::io::write_atomic(&path, &bytes).map_err(|e| SceneError::Io { path: path.clone(), source: e })?;
    Ok(path)
}

/// Reads a scene file (a regular file of at most [`MAX_SCENE_BYTES`]) and the meshes it references.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    load_scene_cached(path, &mut HashMap::new())
}

/// Parses scene JSON `bytes` as if read from `path` (which names them in errors; meshes are
/// read beside it), as [`load_scene`].
pub fn parse_scene(path: &Path, bytes: &[u8]) -> Result<Scene, SceneError> {
    parse_scene_cached(path, bytes, &mut HashMap::new())
}

/// Reads every `*.json` scene in `dir`, in file-name order, sharing meshes between scenes.
pub fn load_scene_dir(dir: &Path) -> Result<Vec<Scene>, SceneError> {
    let rd = std::fs::read_dir(dir).map_err(|e| SceneError::Io { path: dir.to_path_buf(), source: e })?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        // Hidden files are not scenes: the output marker, editors' and runs' temporaries.
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter(|p| !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(SceneError::Format {
            path: dir.to_path_buf(),
            field: "(directory)".into(),
            reason: "holds no scene .json files".into(),
        });
    }
    let mut cache = HashMap::new();
    files.iter().map(|f| load_scene_cached(f, &mut cache)).collect()
}

fn load_scene_cached(path: &Path, cache: &mut HashMap<ModelKey, Arc<ObjectModel>>) -> Result<Scene, SceneError> {
    let bytes = crate::io::read_regular(path, MAX_SCENE_BYTES)
        .map_err(|e| SceneError::Io { path: path.to_path_buf(), source: e })?;
    parse_scene_cached(path, &bytes, cache)
}

fn parse_scene_cached(
    path: &Path,
    bytes: &[u8],
    cache: &mut HashMap<ModelKey, Arc<ObjectModel>>,
) -> Result<Scene, SceneError> {
    let fmt =
        |field: &str, reason: String| SceneError::Format { path: path.to_path_buf(), field: field.into(), reason };
    // Check the header first so that a file of another format or version gets that message,
    // not a complaint about some field deep inside. serde_json refuses nesting past 128 levels.
    let header: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| fmt("(json)", e.to_string()))?;
    match header.get("format").and_then(|f| f.as_str()) {
        Some(SCENE_FORMAT) => {}
        other => {
            let found = other.map_or("none".to_string(), crate::io::quote_short);
            return Err(fmt("format", format!("expected {SCENE_FORMAT:?}, found {found}")));
        }
    }
    match header.get("version").and_then(|v| v.as_u64()) {
        Some(v) if v == SCENE_VERSION as u64 => {}
        other => return Err(fmt("version", format!("this build reads version {SCENE_VERSION}, found {other:?}"))),
    }
    let file: SceneFile = serde_json::from_value(header).map_err(|e| fmt("(schema)", e.to_string()))?;
    check_name(&file.id).map_err(|reason| fmt("id", reason))?;
    // The count first, so that a 10,000-object file is refused before its poses are read.
    super::validate::check_table(path, &file.table, file.objects.len())?;
    // Validate every field before touching any mesh, so a bad value is reported as itself
    // rather than as a missing file further down.
    let mut poses = Vec::with_capacity(file.objects.len());
    for (i, e) in file.objects.iter().enumerate() {
        let field = |f: &str| format!("objects[{i}].{f}");
        check_name(&e.object).map_err(|reason| fmt(&field("object"), reason))?;
        super::validate::check_material(path, i, e.mass, e.friction)?;
        let [x, y, z] = e.pose.position;
        let [qx, qy, qz, qw] = e.pose.quaternion;
        let qn = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
        if (qn - 1.0).abs() >= 1e-3 || ![x, y, z].iter().all(|c| c.is_finite()) {
            return Err(fmt(
                &field("pose"),
                format!("position {:?}, quaternion {:?} (norm {qn})", [x, y, z], [qx, qy, qz, qw]),
            ));
        }
        let q = nalgebra::Quaternion::new(qw, qx, qy, qz);
        // Files hold rounded unit quaternions; keep them bit-exact rather than renormalising.
        let rotation =
            if (qn - 1.0).abs() < 1e-6 { UnitQuaternion::new_unchecked(q) } else { UnitQuaternion::from_quaternion(q) };
        poses.push(Isometry3::from_parts(Translation3::new(x, y, z), rotation));
    }
    let mut objects = Vec::with_capacity(file.objects.len());
    for (i, (e, pose)) in file.objects.into_iter().zip(poses).enumerate() {
        let field = |f: &str| format!("objects[{i}].{f}");
        let mesh_path = resolve_inside(path, &e.mesh).map_err(|reason| fmt(&field("mesh"), reason))?;
        let parts_path = resolve_inside(path, &e.parts).map_err(|reason| fmt(&field("parts"), reason))?;
        // Keyed by the files and every property of the entry: two objects that share a mesh
        // file but not a mass (or id, category, friction) each keep their own.
        let key = ModelKey {
            mesh: mesh_path,
            parts: parts_path,
            object: e.object.clone(),
            category: e.category,
            mass: e.mass.to_bits(),
            friction: e.friction.to_bits(),
        };
        let model = match cache.get(&key) {
            Some(m) => m.clone(),
            None => {
                let mesh = read_ply(&key.mesh).map_err(|err| fmt(&field("mesh"), err.to_string()))?;
                let parts = read_parts_ply(&key.parts).map_err(|err| fmt(&field("parts"), err.to_string()))?;
                let m = Arc::new(ObjectModel {
                    id: e.object.clone(),
                    category: e.category,
                    mesh,
                    parts,
                    mass: e.mass,
                    friction: e.friction,
                });
                cache.insert(key, m.clone());
                m
            }
        };
        objects.push(SceneObject { pose, model });
    }
    let scene = Scene { id: file.id, source: file.source, seed: file.seed, table: file.table, objects };
    super::validate::validate_scene(&scene, path)?;
    Ok(scene)
}

/// What makes two scene entries the same object model: its files and its properties.
#[derive(Clone, PartialEq, Eq, Hash)]
struct ModelKey {
    mesh: PathBuf,
    parts: PathBuf,
    object: String,
    category: Category,
    mass: u64,
    friction: u64,
}

#[cfg(test)]
mod test {
    use std::sync::Arc;

    use super::*;
    use crate::scene::validate::test::scene;

    #[test]
    fn regress_objects_sharing_a_mesh_keep_their_own_mass() {
        // The mesh cache was keyed by the mesh path: the second object got the first's mass.
        let t = |x| Isometry3::translation(x, 0.0, 0.0);
        let mut s = scene(&[t(-0.1), t(0.1)]);
        let mut heavy = (*s.objects[0].model).clone();
        heavy.mass = 0.7;
        heavy.friction = 0.3;
        s.objects[1].model = Arc::new(heavy);
        s.objects[0].model =
            Arc::new(ObjectModel { id: s.objects[1].model.id.clone(), ..(*s.objects[0].model).clone() });
        let dir = tempfile::tempdir().unwrap();
        let path = save_scene(&s, dir.path()).unwrap();
        let back = load_scene(&path).unwrap();
        let got: Vec<_> = back.objects.iter().map(|o| (o.model.id.as_str(), o.model.mass, o.model.friction)).collect();
        assert_eq!(got, [("cube_0", 0.1, 0.5), ("cube_0", 0.7, 0.3)]);
    }

    #[test]
    fn regress_scene_file_is_bounded_and_regular() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.json");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_SCENE_BYTES + 1).unwrap();
        let e = load_scene(&big).unwrap_err().to_string();
        assert!(e.contains("big.json") && e.contains("file size 16777217 bytes"), "{e}");
        let e = load_scene(dir.path()).unwrap_err().to_string();
        assert!(e.contains("a directory, not a regular file"), "{e}");
        let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        let e = parse_scene(&dir.path().join("deep.json"), deep.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("deep.json") && e.contains("recursion limit"), "{e}");
    }
}
