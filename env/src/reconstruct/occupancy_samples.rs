//! Training samples for occupancy networks: what the network sees and what it should answer.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{CloudCheckParams, CloudVerdict, Normalization, ReconstructError, check_cloud};
use crate::math::{Point3, Real};
use crate::mesh::{InsideTest, sample_surface};
use crate::objects::Category;
use crate::scene::Scene;
use crate::sensing::{ObjectCloudParams, Observation};

/// Knobs of [`occupancy_samples`].
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancySampleParams {
    /// Points per cloud, drawn with replacement from the filtered cloud (default 3000, ≥ 1).
    pub cloud_points: usize,
    /// Labelled queries per object (default 4096, ≥ 2).
    pub query_points: usize,
    /// Fraction of the queries uniform in the padded cube; the rest lie near the surface
    /// (default 0.5, range 0-1).
    pub uniform_fraction: Real,
    /// Standard deviation of the near-surface offsets, normalized units (default 0.02).
    pub surface_sigma: Real,
    /// Padding of the cube, `[-(1+p)/2, (1+p)/2]³` (default 0.1, as MISE's).
    pub padding: Real,
    /// Outlier removal and bad-input rules, as at reconstruction time.
    pub check: CloudCheckParams,
}

impl Default for OccupancySampleParams {
    fn default() -> Self {
        OccupancySampleParams {
            cloud_points: 3000,
            query_points: 4096,
            uniform_fraction: 0.5,
            surface_sigma: 0.02,
            padding: 0.1,
            check: CloudCheckParams::default(),
        }
    }
}

/// One object's sample, all in its normalized frame (Algorithm 2 applied to its cloud).
#[derive(Clone, Debug)]
pub struct OccupancySample {
    /// Index of the object in its scene.
    pub object: usize,
    /// The object's category.
    pub category: Category,
    /// The observed cloud, `cloud_points` points.
    pub cloud: Vec<[f32; 3]>,
    /// Query points.
    pub points: Vec<[f32; 3]>,
    /// Whether each query lies inside the ground-truth mesh.
    pub occupancy: Vec<bool>,
}

/// Samples for every object of `scene` that `obs` saw well enough to reconstruct: the cloud
/// exactly as reconstruction would see it (same fusion, filter and normalization) and queries
/// labelled by the ground-truth mesh. Deterministic for a given `seed`.
pub fn occupancy_samples(
    scene: &Scene,
    obs: &Observation,
    params: &OccupancySampleParams,
    seed: u64,
) -> Result<Vec<OccupancySample>, ReconstructError> {
    if params.cloud_points == 0 || params.query_points < 2 {
        return Err(ReconstructError::parameter("query_points", params.query_points, "must be ≥ 2 (cloud_points ≥ 1)"));
    }
    let raw = ObjectCloudParams { voxel: 0.0, nb_neighbors: 0, std_ratio: 2.0 };
    let clouds = obs.object_clouds(scene.objects.len(), &raw)?;
    let mut out = Vec::new();
    for (i, (o, c)) in scene.objects.iter().zip(&clouds).enumerate() {
        let CloudVerdict::Use { points, .. } = check_cloud(&c.points, &params.check)? else {
            continue;
        };
        let n = Normalization::of_cloud(&points)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let f = |p: Point3| [p.x as f32, p.y as f32, p.z as f32];
        let cloud =
            (0..params.cloud_points).map(|_| f(n.normalize(&points[rng.random_range(0..points.len())]))).collect();
        let mesh = n.mesh_to_normalized(&o.model.mesh.transformed(&o.pose));
        let uniform = ((params.query_points as Real) * params.uniform_fraction.clamp(0.0, 1.0)) as usize;
        let half = 0.5 * (1.0 + params.padding);
        let mut qs: Vec<Point3> = (0..uniform)
            .map(|_| {
                Point3::new(rng.random_range(-half..half), rng.random_range(-half..half), rng.random_range(-half..half))
            })
            .collect();
        let (surface, _) = sample_surface(&mesh, params.query_points - uniform, rng.random());
        for p in surface {
            qs.push(p + params.surface_sigma * nalgebra::Vector3::from_fn(|_, _| gaussian(&mut rng)));
        }
        let occupancy = InsideTest::new(&mesh).contains_all(&qs);
        out.push(OccupancySample {
            object: i,
            category: o.category(),
            cloud,
            points: qs.into_iter().map(f).collect(),
            occupancy,
        });
    }
    Ok(out)
}

/// A standard normal draw (Box-Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> Real {
    let u: Real = 1.0 - rng.random::<Real>();
    let v: Real = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}
