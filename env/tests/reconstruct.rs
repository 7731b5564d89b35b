//! Real2Sim: Algorithm 2 round trip, MISE accuracy, outlier robustness, and whole replicas.

use std::path::Path;

use r2s2r_env::math::{Isometry3, Point3, Real, Vector3};
use r2s2r_env::mesh::{ShapeMetrics, ShapeMetricsParams, TriMesh, sample_surface};
use r2s2r_env::reconstruct::{
    CloudCheckParams, CloudVerdict, MeshOccupancy, MiseParams, Normalization, OccupancyModel, ReconstructParams,
    ShapeMethod, check_cloud, reconstruct_object_mesh, reconstruct_scene,
};
use r2s2r_env::scene::{Scene, SceneSource, load_scene, save_scene};
use r2s2r_env::sensing::{NeighborGrid, ObserveParams, observe_scene};

fn default_scene() -> Scene {
    load_scene(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/default/test_0000.json")).unwrap()
}

fn world_mesh(scene: &Scene, i: usize) -> TriMesh {
    scene.objects[i].model.mesh.transformed(&scene.objects[i].pose)
}

/// Largest and mean distance from `mesh`'s vertices to the surface of `truth` (dense samples).
fn distances_to(mesh: &TriMesh, truth: &TriMesh) -> (Real, Real) {
    let (pts, _) = sample_surface(truth, 400_000, 3);
    let grid = NeighborGrid::new(&pts);
    let mut out = Vec::new();
    let d: Vec<Real> = mesh
        .vertices
        .iter()
        .map(|v| {
            grid.knn(v, 1, &mut out);
            out[0].0.sqrt()
        })
        .collect();
    (d.iter().cloned().fold(0.0, Real::max), d.iter().sum::<Real>() / d.len() as Real)
}

#[test]
fn algorithm_2_round_trip_with_ground_truth_occupancy_lands_within_2_mm() {
    let scene = default_scene();
    for i in [0, 1] {
        let truth = world_mesh(&scene, i);
        let (cloud, _) = sample_surface(&truth, 3000, 11);
        let mut occupancy = MeshOccupancy::new(&truth, 1e4).unwrap();
        let r = reconstruct_object_mesh(&cloud, &mut occupancy, &MiseParams::default()).unwrap();
        assert!(r.mesh.topology().is_watertight(), "{:?}", r.mesh.topology());
        let (max, mean) = distances_to(&r.mesh, &truth);
        assert!(max <= 2e-3 && mean <= 0.5e-3, "object {i}: max {max} mean {mean}");
        // The placement is the inverse normalization: the mesh's bounds are the cloud's.
        let (lo, hi) = r.mesh.aabb();
        let (tlo, thi) = truth.aabb();
        assert!((lo - tlo).norm() < 3e-3 && (hi - thi).norm() < 3e-3, "{lo} {tlo} {hi} {thi}");
    }
}

struct Sphere {
    center: Point3,
    radius: Real,
    normalization: Option<Normalization>,
}

impl OccupancyModel for Sphere {
    fn encode(&mut self, _cloud: &[[f32; 3]], n: &Normalization) {
        self.normalization = Some(*n);
    }
    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32> {
        let n = self.normalization.unwrap();
        points
            .iter()
            .map(|p| {
                let w = n.to_world(&Point3::new(p[0] as Real, p[1] as Real, p[2] as Real));
                (1e4 * (self.radius - (w - self.center).norm())) as f32
            })
            .collect()
    }
}

fn uv_sphere(center: Point3, r: Real, n: usize) -> TriMesh {
    let mut vertices = vec![center + Vector3::new(0.0, 0.0, r)];
    for i in 1..n {
        let th = std::f64::consts::PI * i as Real / n as Real;
        for j in 0..2 * n {
            let ph = std::f64::consts::PI * j as Real / n as Real;
            vertices.push(center + r * Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()));
        }
    }
    vertices.push(center - Vector3::new(0.0, 0.0, r));
    let ring = |i: usize, j: usize| (1 + (i - 1) * 2 * n + j % (2 * n)) as u32;
    let last = vertices.len() as u32 - 1;
    let mut triangles = Vec::new();
    for j in 0..2 * n {
        triangles.push([0, ring(1, j), ring(1, j + 1)]);
        triangles.push([last, ring(n - 1, j + 1), ring(n - 1, j)]);
        for i in 1..n - 1 {
            triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    TriMesh { vertices, triangles }
}

#[test]
fn mise_on_an_analytic_sphere_matches_it_within_1_mm_chamfer() {
    let center = Point3::new(0.1, -0.05, 0.05);
    let radius = 0.05;
    let truth = uv_sphere(center, radius, 200);
    assert!(truth.topology().is_watertight());
    let (cloud, _) = sample_surface(&truth, 3000, 1);
    let mut sphere = Sphere { center, radius, normalization: None };
    let r = reconstruct_object_mesh(&cloud, &mut sphere, &MiseParams::default()).unwrap();
    assert!(r.mesh.topology().is_watertight());
    let m = ShapeMetrics::compare(&r.mesh, &truth, &ShapeMetricsParams::default());
    let (lo, hi) = truth.aabb();
    let chamfer_m = m.chamfer_l1 * (hi - lo).max();
    assert!(chamfer_m <= 1e-3, "Chamfer-L1 {chamfer_m} m, {m:?}");
    assert!(m.iou > 0.97 && m.normal_consistency > 0.99, "{m:?}");
    // MISE refines only near the surface.
    assert!(r.evaluated < 129 * 129 * 129 / 4, "{}", r.evaluated);
}

#[test]
fn a_planted_far_outlier_moves_the_placed_bounds_by_at_most_5_mm() {
    let scene = default_scene();
    let truth = world_mesh(&scene, 2);
    let (mut cloud, _) = sample_surface(&truth, 3000, 5);
    let check = CloudCheckParams::default();
    let place = |points: &[Point3]| {
        let points = match check_cloud(points, &check).unwrap() {
            CloudVerdict::Use { points, .. } => points,
            v => panic!("{v:?}"),
        };
        let mut occupancy = MeshOccupancy::new(&truth, 1e4).unwrap();
        let r = reconstruct_object_mesh(&points, &mut occupancy, &MiseParams::default()).unwrap();
        r.mesh.aabb()
    };
    let (lo, hi) = place(&cloud);
    let far = cloud[0] + Vector3::new(0.0, 0.0, -0.3);
    cloud.push(far);
    // Without outlier removal the normalization would span the outlier (Fig. 4's big blob).
    assert!(Normalization::of_cloud(&cloud).unwrap().scale > 0.3);
    let (lo2, hi2) = place(&cloud);
    let moved = (lo2 - lo).abs().max().max((hi2 - hi).abs().max());
    assert!(moved <= 5e-3, "bounds moved by {moved} m");
}

#[test]
fn hull_replica_of_an_observed_scene_round_trips_through_the_scene_format() {
    let scene = default_scene();
    let obs = observe_scene(&scene, &ObserveParams::default()).unwrap();
    let params = ReconstructParams::default();
    let (replica, report) = reconstruct_scene(&scene, &obs, &mut ShapeMethod::Hull, &params).unwrap();
    assert_eq!(replica.objects.len(), scene.objects.len(), "{:?}", report.notes);
    match &replica.source {
        SceneSource::Replica { scene: s, method, .. } => {
            assert_eq!((s.as_str(), method.as_str()), ("test_0000", "hull"))
        }
        s => panic!("{s:?}"),
    }
    for (i, o) in replica.objects.iter().enumerate() {
        // Each hull covers only the seen part of its object, so it stays inside the true bounds.
        let placed = o.model.mesh.transformed(&o.pose);
        let (lo, hi) = placed.aabb();
        let (tlo, thi) = world_mesh(&scene, i).aabb();
        assert!(lo.x >= tlo.x - 5e-3 && hi.x <= thi.x + 5e-3 && hi.z <= thi.z + 5e-3, "object {i}");
        assert!(!o.model.parts.is_empty() && o.model.mass > 0.0);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = save_scene(&replica, dir.path()).unwrap();
    let back = load_scene(&path).unwrap();
    assert_eq!(back.source, replica.source);
    let dir2 = tempfile::tempdir().unwrap();
    let path2 = save_scene(&back, dir2.path()).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&path2).unwrap());
}

/// Ground-truth occupancy for every object of a scene: the field of the object whose bounds
/// hold the cloud's centre.
struct SceneOracle {
    fields: Vec<(TriMesh, MeshOccupancy)>,
    current: usize,
}

impl OccupancyModel for SceneOracle {
    fn encode(&mut self, cloud: &[[f32; 3]], n: &Normalization) {
        let _ = cloud;
        self.current = self
            .fields
            .iter()
            .position(|(m, _)| {
                let (lo, hi) = m.aabb();
                let c = n.center;
                (lo.x..=hi.x).contains(&c.x) && (lo.y..=hi.y).contains(&c.y)
            })
            .unwrap();
        self.fields[self.current].1.encode(cloud, n);
    }
    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32> {
        self.fields[self.current].1.decode(points)
    }
}

#[test]
fn algorithm_1_with_oracle_occupancy_places_every_object_where_it_stands() {
    let scene = default_scene();
    let obs = observe_scene(&scene, &ObserveParams::default()).unwrap();
    let fields = (0..scene.objects.len())
        .map(|i| {
            let m = world_mesh(&scene, i);
            let f = MeshOccupancy::new(&m, 1e4).unwrap();
            (m, f)
        })
        .collect();
    let mut oracle = SceneOracle { fields, current: 0 };
    let mut method = ShapeMethod::Learned { name: "oracle".into(), model: &mut oracle };
    let params =
        ReconstructParams { mise: MiseParams { upsampling_steps: 1, ..Default::default() }, ..Default::default() };
    let (replica, report) = reconstruct_scene(&scene, &obs, &mut method, &params).unwrap();
    assert!(report.notes.is_empty(), "{:?}", report.notes);
    for (i, o) in replica.objects.iter().enumerate() {
        let placed = o.model.mesh.transformed(&o.pose);
        let m = ShapeMetrics::compare(
            &placed,
            &world_mesh(&scene, i),
            &ShapeMetricsParams { surface_points: 20_000, volume_points: 20_000, ..Default::default() },
        );
        // The oracle's field is exact; what is lost is the unseen bottom that sets the bounds.
        assert!(m.iou > 0.8, "object {i}: {m:?}");
        assert_eq!(o.pose.rotation, Isometry3::identity().rotation);
        // Simplified to the face budget, still closed.
        let topo = o.model.mesh.topology();
        assert!(
            o.model.mesh.triangles.len() <= params.max_faces && topo.is_watertight(),
            "object {i}: {} faces, {topo:?}",
            o.model.mesh.triangles.len()
        );
    }
    let t = report.seconds;
    assert!(t.clouds > 0.0 && t.shape > 0.0 && t.decompose > 0.0, "{t:?}");
}

#[test]
fn bad_input_gets_a_note_and_a_fallback() {
    let scene = default_scene();
    let mut obs = observe_scene(&scene, &ObserveParams::default()).unwrap();
    // Hide object 0 from every view but a handful of pixels.
    for mask in &mut obs.masks {
        let mut kept = 0;
        for m in mask.iter_mut() {
            if *m == 1 {
                kept += 1;
                if kept > 3 {
                    *m = 0;
                }
            }
        }
    }
    let (replica, report) = reconstruct_scene(&scene, &obs, &mut ShapeMethod::Hull, &Default::default()).unwrap();
    assert_eq!(replica.objects.len(), scene.objects.len() - 1);
    assert_eq!(report.replica_index[0], None);
    assert!(report.notes[0].starts_with("object 0 (") && report.notes[0].contains("left out"), "{:?}", report.notes);
    match &replica.source {
        SceneSource::Replica { notes, .. } => assert_eq!(notes, &report.notes),
        s => panic!("{s:?}"),
    }
}

/// A model under which nothing is occupied: MISE finds no surface on any object.
struct Empty;

impl OccupancyModel for Empty {
    fn encode(&mut self, _cloud: &[[f32; 3]], _n: &Normalization) {}
    fn decode(&mut self, points: &[[f32; 3]]) -> Vec<f32> {
        vec![-100.0; points.len()]
    }
}

#[test]
fn regress_fallbacks_are_named_and_a_replica_of_fallbacks_only_is_an_error() {
    let scene = default_scene();
    let obs = observe_scene(&scene, &ObserveParams::default()).unwrap();
    let learned = |m: &mut Empty, params: &ReconstructParams| {
        reconstruct_scene(&scene, &obs, &mut ShapeMethod::Learned { name: "convonet".into(), model: m }, params)
    };
    // `reconstruct --threshold nan` replaced every object by its hull and called it ConvONet.
    let nan =
        ReconstructParams { mise: MiseParams { threshold: f64::NAN, ..Default::default() }, ..Default::default() };
    let e = learned(&mut Empty, &nan).unwrap_err().to_string();
    assert!(e.contains("threshold") && e.contains("NaN"), "{e}");
    let e = learned(&mut Empty, &ReconstructParams::default()).unwrap_err().to_string();
    let n = scene.objects.len();
    assert!(e.contains(&format!("convonet built none of the {n} objects")) && e.contains("--allow-fallback"), "{e}");
    let allow = ReconstructParams { allow_fallback: true, ..Default::default() };
    let (replica, report) = learned(&mut Empty, &allow).unwrap();
    assert!(report.methods.iter().all(|m| m.as_deref() == Some("hull")), "{:?}", report.methods);
    assert!(replica.objects.iter().all(|o| o.model.id.contains("_hull_")), "each fallback is named in its id");
    assert!(report.notes.iter().all(|n| n.contains("fell back to the convex hull")), "{:?}", report.notes);
}

#[test]
fn regress_replicas_pass_the_scene_validator() {
    // Replicas are loaded like any scene (label, evaluate): their placement from noisy clouds
    // must stay within the validator's tolerances.
    let scene = default_scene();
    let observe =
        ObserveParams { noise: r2s2r_env::sensing::NoiseModel::Kinect(Default::default()), ..ObserveParams::default() };
    let obs = observe_scene(&scene, &observe).unwrap();
    let (replica, _) = reconstruct_scene(&scene, &obs, &mut ShapeMethod::Hull, &Default::default()).unwrap();
    r2s2r_env::scene::validate_scene(&replica, Path::new("replica.json")).unwrap();
}
