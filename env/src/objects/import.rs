//! Importing a real object's mesh (a scan or a CAD export) into the canonical object frame.

use std::path::{Path, PathBuf};

use super::{Category, ObjectError, ObjectModel};
use crate::math::{Real, Vector3};
use crate::mesh::{
    DecompositionParams, RepairParams, RepairReport, TriMesh, convex_decompose, convex_decompose_cached, read_mesh,
    repair_mesh,
};

/// Which file axis points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    /// y is up (many scanners, glTF, Blender OBJ exports); rotated so that y becomes z.
    Y,
    /// z is up, as in the canonical frame.
    #[default]
    Z,
}

/// An up axis by name: `y` or `z`, either case.
impl std::str::FromStr for UpAxis {
    type Err = ObjectError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "z" | "Z" => Ok(UpAxis::Z),
            "y" | "Y" => Ok(UpAxis::Y),
            other => Err(ObjectError::UnknownUpAxis(other.to_string())),
        }
    }
}

/// How to read one object file: its identity, units, orientation and material.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportParams {
    /// Id of the object within its set.
    pub id: String,
    /// The category.
    pub category: Category,
    /// Multiplies file coordinates into metres (default 1; 0.01 for centimetres, 0.001 for millimetres; > 0).
    pub scale: Real,
    /// The file's up axis (default z).
    pub up: UpAxis,
    /// Density of the solid, kg/m³ (default 500, range 100-3000).
    pub density: Real,
    /// Coulomb friction coefficient (default 0.8, range 0.2-1.5).
    pub friction: Real,
    /// Mesh repair tolerances.
    pub repair: RepairParams,
    /// Convex decomposition knobs.
    pub decomposition: DecompositionParams,
    /// Where decompositions are cached (default none: always decompose).
    pub cache_dir: Option<PathBuf>,
}

impl ImportParams {
    /// Defaults for an object `id` of `category`: metres, z up, density 500, friction 0.8.
    pub fn new(id: impl Into<String>, category: Category) -> Self {
        ImportParams {
            id: id.into(),
            category,
            scale: 1.0,
            up: UpAxis::Z,
            density: 500.0,
            friction: 0.8,
            repair: RepairParams::default(),
            decomposition: DecompositionParams::default(),
            cache_dir: None,
        }
    }
}

/// What importing did, for the log.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportReport {
    /// The file read.
    pub path: PathBuf,
    /// Vertices and triangles as read.
    pub input_size: (usize, usize),
    /// What repair changed.
    pub repair: RepairReport,
    /// Size of the canonical mesh's bounding box, m.
    pub extent: Vector3,
    /// Enclosed volume, m³.
    pub volume: Real,
    /// Number of convex pieces.
    pub hulls: usize,
    /// Whether the convex pieces came from the cache.
    pub cached_decomposition: bool,
}

/// Smallest and largest extent of a household object, m.
const SIZE_RANGE: (Real, Real) = (0.01, 1.0);

/// Least enclosed volume of an imported object as a fraction of its bounding box. The shipped
/// objects fill 0.08 (bowls) to 0.78 (cans) of theirs; a cup with 0.5 mm walls fills about 0.02.
/// 300 random triangles, repaired, enclosed 4e-19 m³ (an object of 2e-16 kg).
pub const MIN_VOLUME_FRACTION: Real = 1e-3;

/// Least enclosed volume of an imported object, m³ (10 mm³: a 1 cm coin 1 mm thick is 80 mm³).
pub const MIN_VOLUME: Real = 1e-8;

/// Reads, scales, turns z-up, repairs, recentres and decomposes an object mesh.
///
/// The result is in the canonical frame: metres, z up, centred in x and y on its bounding box,
/// resting on z = 0. Its mass is volume × density. A mesh that is not between 1 cm and 1 m in its
/// largest extent is refused, with a suggested `scale` when it looks like millimetres or centimetres.
pub fn import_object(path: &Path, params: &ImportParams) -> Result<(ObjectModel, ImportReport), ObjectError> {
    let bad = |field: &str, value: Real, reason: &str| ObjectError::BadParameter {
        id: params.id.clone(),
        field: field.into(),
        value,
        reason: reason.into(),
    };
    if !(params.scale.is_finite() && params.scale > 0.0) {
        return Err(bad("scale", params.scale, "must be a positive number"));
    }
    if !(100.0..=3000.0).contains(&params.density) {
        return Err(bad("density", params.density, "is outside 100-3000 kg/m³"));
    }
    if !(0.2..=1.5).contains(&params.friction) {
        return Err(bad("friction", params.friction, "is outside 0.2-1.5"));
    }
    let name = path.display().to_string();
    let raw = read_mesh(path)?;
    let input_size = (raw.vertices.len(), raw.triangles.len());
    let mut mesh = raw.scaled(params.scale);
    if params.up == UpAxis::Y {
        // A +90° turn about x: y goes to z and z to -y; a rotation keeps the winding outward.
        for p in &mut mesh.vertices {
            *p = crate::math::Point3::new(p.x, -p.z, p.y);
        }
    }
    let (mesh, repair) = repair_mesh(&mesh, &params.repair).map_err(|e| e.named(&name))?;
    let mesh = canonical(mesh);
    let (lo, hi) = mesh.aabb();
    let extent = hi - lo;
    check_size(path, extent.max(), params.scale)?;
    check_volume(path, mesh.volume(), extent)?;

    let (parts, cached) = match &params.cache_dir {
        Some(dir) => convex_decompose_cached(&mesh, &params.decomposition, dir)?,
        None => (convex_decompose(&mesh, &params.decomposition), false),
    };
    let volume = mesh.volume();
    let report = ImportReport {
        path: path.to_path_buf(),
        input_size,
        repair,
        extent,
        volume,
        hulls: parts.len(),
        cached_decomposition: cached,
    };
    let model = ObjectModel {
        id: params.id.clone(),
        category: params.category,
        mesh,
        parts,
        mass: volume * params.density,
        friction: params.friction,
    };
    Ok((model, report))
}

/// Moves the mesh so its bounding box is centred in x and y and its lowest point is at z = 0.
fn canonical(mesh: TriMesh) -> TriMesh {
    let (lo, hi) = mesh.aabb();
    let shift = Vector3::new(-(lo.x + hi.x) / 2.0, -(lo.y + hi.y) / 2.0, -lo.z);
    TriMesh { vertices: mesh.vertices.iter().map(|p| p + shift).collect(), triangles: mesh.triangles }
}

fn check_volume(path: &Path, volume: Real, extent: Vector3) -> Result<(), ObjectError> {
    let box_volume = extent.x * extent.y * extent.z;
    let fraction = volume / box_volume;
    // Written so that a NaN volume or a flat box (fraction NaN or infinite) is refused too.
    if volume >= MIN_VOLUME && (MIN_VOLUME_FRACTION..=1.0 + 1e-9).contains(&fraction) {
        return Ok(());
    }
    Err(ObjectError::DegenerateVolume {
        path: path.to_path_buf(),
        volume,
        box_volume,
        fraction,
        min_fraction: MIN_VOLUME_FRACTION,
        min_volume: MIN_VOLUME,
    })
}

fn check_size(path: &Path, largest: Real, scale: Real) -> Result<(), ObjectError> {
    let (min, max) = SIZE_RANGE;
    if (min..=max).contains(&largest) {
        return Ok(());
    }
    // Of the usual unit mistakes, suggest the one that makes the object closest to 10 cm.
    let mistakes = [(0.001, "millimetres"), (0.01, "centimetres"), (100.0, "metres scaled twice")];
    let hint = mistakes
        .iter()
        .filter(|(f, _)| (min..=max).contains(&(largest * f)))
        .min_by(|a, b| (largest * a.0 / 0.1).ln().abs().total_cmp(&(largest * b.0 / 0.1).ln().abs()))
        .map(|(f, unit)| format!("; it looks like {unit}: try --scale {}", scale * f))
        .unwrap_or_default();
    Err(ObjectError::BadSize { path: path.to_path_buf(), largest, hint })
}

#[cfg(test)]
mod test {
    use super::*;
    use crate::math::Point3;
    use rand::{Rng, SeedableRng};

    fn import_mesh(mesh: &TriMesh) -> Result<ObjectModel, ObjectError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("soup.obj");
        crate::mesh::write_obj(&path, mesh).unwrap();
        import_object(&path, &ImportParams::new("soup", Category::Can)).map(|(m, _)| m)
    }

    #[test]
    fn regress_random_triangles_are_not_imported_as_a_weightless_can() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut soup = TriMesh::default();
        for i in 0..300u32 {
            for _ in 0..3 {
                soup.vertices.push(Point3::new(rng.random::<Real>(), rng.random(), rng.random()) * 0.1);
            }
            soup.triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let e = import_mesh(&soup).unwrap_err().to_string();
        assert!(e.contains("soup.obj") && (e.contains("degenerate") || e.contains("watertight")), "{e}");
        // A closed tetrahedron 1 µm high over a 10 cm triangle encloses 1.7e-9 m³.
        let p = |x, y, z| Point3::new(x, y, z);
        let flat = TriMesh {
            vertices: vec![p(0.0, 0.0, 0.0), p(0.1, 0.0, 0.0), p(0.0, 0.1, 0.0), p(0.03, 0.03, 1e-6)],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        };
        let e = import_mesh(&flat).unwrap_err().to_string();
        assert!(e.contains("soup.obj") && e.contains("enclosed volume 1.667e-9 m³ is degenerate"), "{e}");
        assert!(import_mesh(&TriMesh::cuboid(Vector3::new(0.1, 0.1, 0.1))).is_ok());
        let x = Path::new("x.ply");
        let e = check_volume(x, 1e-7, Vector3::new(0.5, 0.5, 0.5)).unwrap_err().to_string();
        assert!(e.contains("x.ply") && e.contains("8.00e-7 of its 1.250e-1 m³ bounding box"), "{e}");
        assert!(check_volume(x, Real::NAN, Vector3::new(0.5, 0.5, 0.5)).is_err());
        assert!(check_volume(x, 1e-6, Vector3::new(0.5, 0.5, 0.0)).is_err());
    }
}
