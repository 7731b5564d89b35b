//! One object's mesh from its cloud: the paper's Algorithm 2.

use super::{MiseParams, Normalization, OccupancyModel, ReconstructError, extract_isosurface, mise};
use crate::math::{Point3, Real};
use crate::mesh::{RepairParams, RepairReport, TriMesh, repair_mesh};

/// The result of [`reconstruct_object_mesh`].
#[derive(Clone, Debug)]
pub struct ObjectReconstruction {
    /// `mesh_W = T_WO · mesh_O`, world frame, watertight.
    pub mesh: TriMesh,
    /// The normalization; its inverse `T_WO` placed the mesh.
    pub normalization: Normalization,
    /// Points the occupancy model evaluated.
    pub evaluated: usize,
    /// What repair changed, if the isosurface needed it.
    pub repair: Option<RepairReport>,
    /// Pieces dropped as floaters (less than 1 % of the largest piece's volume).
    pub dropped_pieces: usize,
}

/// Algorithm 2: bounds of the (already outlier-filtered) world cloud → centre and scale →
/// normalized cloud → occupancy model and MISE → `mesh_O` → `mesh_W = T_WO · mesh_O`.
///
/// Small floating pieces of the isosurface are dropped; if what is left is not watertight
/// (it is by construction, so this is a safeguard), the mesh repair runs.
pub fn reconstruct_object_mesh(
    points: &[Point3],
    model: &mut dyn OccupancyModel,
    params: &MiseParams,
) -> Result<ObjectReconstruction, ReconstructError> {
    let normalization = Normalization::of_cloud(points)?;
    let cloud: Vec<[f32; 3]> = points
        .iter()
        .map(|p| {
            let q = normalization.normalize(p);
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    model.encode(&cloud, &normalization);
    let grid = mise(params, |q| model.decode(q))?;
    let surface = extract_isosurface(&grid)?;
    let (mesh_o, dropped_pieces) = drop_floaters(surface);
    let (mesh_o, repair) = if mesh_o.topology().is_watertight() {
        (mesh_o, None)
    } else {
        let (m, r) = repair_mesh(&mesh_o, &RepairParams::default())?;
        (m, Some(r))
    };
    Ok(ObjectReconstruction {
        mesh: normalization.mesh_to_world(&mesh_o),
        normalization,
        evaluated: grid.evaluated,
        repair,
        dropped_pieces,
    })
}

/// Keeps the pieces whose enclosed volume is at least 1 % of the largest's; inner shells
/// (negative volume, cavities) stay with their outer piece.
fn drop_floaters(mesh: TriMesh) -> (TriMesh, usize) {
    let pieces = mesh.components();
    if pieces.len() <= 1 {
        return (mesh, 0);
    }
    let volumes: Vec<Real> = pieces.iter().map(TriMesh::volume).collect();
    let largest = volumes.iter().cloned().fold(0.0, Real::max);
    let mut out = TriMesh::default();
    let mut dropped = 0;
    for (p, v) in pieces.iter().zip(&volumes) {
        if v.abs() >= 0.01 * largest {
            out.append(p);
        } else {
            dropped += 1;
        }
    }
    (out, dropped)
}
