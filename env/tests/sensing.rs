//! Sensing against closed forms: rendered depth and masks, back-projection, fusion, noise
//! determinism, Open3D's outlier rule on the shared bench cloud, TSDF zero crossings, npz files.

use std::path::Path;
use std::sync::Arc;

use r2s2r_env::objects::{CanShape, Shape};
use r2s2r_env::prelude::*;
use r2s2r_env::scene::{SceneSource, Table};
use r2s2r_env::sensing::*;

const BENCH_INPUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/bench/sensing/input");

fn scene_of(objects: Vec<(TriMesh, Isometry3)>) -> Scene {
    let objects = objects
        .into_iter()
        .enumerate()
        .map(|(i, (mesh, pose))| SceneObject {
            pose,
            model: Arc::new(ObjectModel {
                id: format!("obj_{i}"),
                category: Category::Can,
                mesh,
                parts: Vec::new(),
                mass: 0.1,
                friction: 0.8,
            }),
        })
        .collect();
    Scene { id: "test".into(), source: SceneSource::GroundTruth, seed: 0, table: Table::default(), objects }
}

fn can(radius: f64, height: f64) -> TriMesh {
    let recipe = ObjectRecipe {
        id: "can".into(),
        shape: Shape::Can(CanShape { radius, height, bevel: 0.0 }),
        density: 500.0,
        friction: 0.8,
    };
    recipe.build().unwrap().mesh
}

/// A 4 cm × 6 cm × 10 cm box at (0.1, −0.05) and two cans (r 4 cm at (−0.1, 0.1), r 3 cm at (0, −0.15)).
fn test_scene() -> Scene {
    let bx = TriMesh::cuboid(Vector3::new(0.02, 0.03, 0.05)).transformed(&Isometry3::translation(0.0, 0.0, 0.05));
    scene_of(vec![
        (bx, Isometry3::translation(0.1, -0.05, 0.0)),
        (can(0.04, 0.12), Isometry3::translation(-0.1, 0.1, 0.0)),
        (can(0.03, 0.08), Isometry3::translation(0.0, -0.15, 0.0)),
    ])
}

fn ring() -> Vec<Camera> {
    CameraRig::default().cameras(Intrinsics::default()).unwrap()
}

/// Ray parameter (= z-depth for a z-normalised direction) of the first hit on an axis-aligned box.
fn ray_box(o: &Point3, d: &Vector3, lo: &Point3, hi: &Point3) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (ta, tb) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    (t0 <= t1).then_some(t0)
}

#[test]
fn rendered_plane_and_box_depth_match_closed_form() {
    let scene = test_scene();
    let renderer = Renderer::new(&scene).unwrap();
    let (lo, hi) = (Point3::new(0.08, -0.08, 0.0), Point3::new(0.12, -0.02, 0.1));
    let mut cams = ring();
    cams.push(
        Camera::look_at(Intrinsics::default(), Point3::new(0.1, -0.05, 0.6), Point3::new(0.1, -0.05, 0.0)).unwrap(),
    );
    for (ci, cam) in cams.iter().enumerate() {
        let view = renderer.render(cam).unwrap();
        let (mut table, mut boxed) = (0, 0);
        for v in 0..view.height {
            for u in 0..view.width {
                let i = v * view.width + u;
                let d = cam.extrinsics.rotation * cam.intrinsics.pixel_ray(u as f64, v as f64);
                let o = cam.position();
                let expect = match view.mask[i] {
                    TABLE_ID
                        if d.z < 0.0
                            && (o.z / -d.z * d.x + o.x).abs() < 0.39
                            && (o.z / -d.z * d.y + o.y).abs() < 0.39 =>
                    {
                        table += 1;
                        o.z / -d.z
                    }
                    1 => {
                        boxed += 1;
                        ray_box(&o, &d, &lo, &hi).expect("box pixel misses the box")
                    }
                    _ => continue,
                };
                let err = (view.depth[i] as f64 - expect).abs();
                assert!(
                    err < 1e-4,
                    "camera {ci} pixel ({u},{v}) id {}: depth {} vs {expect}",
                    view.mask[i],
                    view.depth[i]
                );
            }
        }
        assert!(table > 50_000 && boxed > 500, "camera {ci}: {table} table and {boxed} box pixels");
    }
}

#[test]
fn masks_give_each_can_its_id() {
    let scene = test_scene();
    let cam = Camera::look_at(Intrinsics::default(), Point3::new(0.0, 0.0, 0.8), Point3::origin()).unwrap();
    let view = Renderer::new(&scene).unwrap().render(&cam).unwrap();
    for (i, o) in scene.objects.iter().enumerate() {
        let top = o.pose * Point3::new(0.0, 0.0, o.model.mesh.aabb().1.z);
        let (u, v, z) = cam.project(&top).unwrap();
        let px = v.round() as usize * 640 + u.round() as usize;
        assert_eq!(view.mask[px], i as u16 + 1, "object {i} at pixel ({u:.0},{v:.0})");
        assert!((view.depth[px] as f64 - z).abs() < 1e-4, "object {i} top depth {} vs {z}", view.depth[px]);
    }
    let (u, v, _) = cam.project(&Point3::new(0.3, 0.0, 0.0)).unwrap();
    assert_eq!(view.mask[v.round() as usize * 640 + u.round() as usize], TABLE_ID);
    // Beyond the 0.8 m table at 0.8 m height the corners see nothing.
    let side = Camera::look_at(Intrinsics::default(), Point3::new(0.0, -1.5, 0.3), Point3::origin()).unwrap();
    let view = Renderer::new(&scene).unwrap().render(&side).unwrap();
    assert_eq!((view.mask[0], view.depth[0]), (BACKGROUND_ID, 0.0));
}

#[test]
fn fused_clouds_lie_on_the_surfaces() {
    let scene = test_scene();
    let obs = observe_scene(&scene, &ObserveParams::default()).unwrap();
    let (pts, ids) = obs.fused_cloud().unwrap();
    assert_eq!(pts.len(), ids.len());
    let cans = [(Point3::new(-0.1, 0.1, 0.0), 0.04, 0.12), (Point3::new(0.0, -0.15, 0.0), 0.03, 0.08)];
    let mut counts = [0usize; 4];
    for (p, &id) in pts.iter().zip(&ids) {
        match id {
            TABLE_ID => {
                let on_top = p.z.abs() < 1e-4;
                let on_side = p.z < 0.0 && (p.x.abs().max(p.y.abs()) - 0.4).abs() < 1e-4;
                assert!(on_top || on_side, "table point {p:?}");
                counts[0] += 1;
            }
            1 => {
                let q = p - Vector3::new(0.1, -0.05, 0.05);
                let inside = Vector3::new(0.02 - q.x.abs(), 0.03 - q.y.abs(), 0.05 - q.z.abs());
                assert!(
                    inside.min() > -1e-4 && inside.min() < 1e-4,
                    "box point {p:?} off its surface by {}",
                    inside.min()
                );
                counts[1] += 1;
            }
            2 | 3 => {
                let (c, r, h) = cans[id as usize - 2];
                let radial = ((p.x - c.x).powi(2) + (p.y - c.y).powi(2)).sqrt();
                // The 40-gon can lies within r·(1 − cos(π/40)) ≈ 0.1 mm of the cylinder.
                let on_side = (radial - r).abs() < 1e-3 && p.z > -1e-4 && p.z < h + 1e-4;
                let on_top = (p.z - h).abs() < 1e-4 && radial < r + 1e-4;
                assert!(on_side || on_top, "can {id} point {p:?}: radial {radial}");
                counts[id as usize] += 1;
            }
            other => panic!("unexpected id {other} at {p:?}"),
        }
    }
    assert!(counts.iter().all(|&c| c > 1000), "points per id {counts:?}");
    let clouds = obs.object_clouds(3, &ObjectCloudParams::default()).unwrap();
    for (i, (c, _, _)) in cans.iter().enumerate() {
        let centroid = clouds[i + 1].centroid().unwrap();
        let off = ((centroid.x - c.x).powi(2) + (centroid.y - c.y).powi(2)).sqrt();
        assert!(off < 0.005, "can {i}: fused centroid {centroid:?} is {off} m off its axis");
    }
    let mut empty = obs.clone();
    empty.masks.iter_mut().for_each(|m| m.iter_mut().for_each(|id| *id = TABLE_ID));
    assert!(empty.object_clouds(3, &ObjectCloudParams::default()).unwrap().iter().all(|c| c.is_empty()));
}

#[test]
fn bad_cameras_get_clear_errors() {
    let scene = test_scene();
    let inside = Camera::look_at(Intrinsics::default(), Point3::new(-0.1, 0.1, 0.06), Point3::origin()).unwrap();
    let params = ObserveParams { cameras: vec![inside], ..Default::default() };
    let e = observe_scene(&scene, &params).unwrap_err();
    assert!(matches!(e, SensingError::CameraInsideObject { object: 1, instance: 2, .. }), "{e}");
    let away = Camera::look_at(Intrinsics::default(), Point3::new(0.0, 0.0, 0.5), Point3::new(0.0, 0.0, 1.0)).unwrap();
    let params = ObserveParams { cameras: vec![away], ..Default::default() };
    assert!(matches!(observe_scene(&scene, &params).unwrap_err(), SensingError::LookingAway { camera: 0, .. }));
    // The renderer itself gives a well-defined empty image.
    let view = Renderer::new(&scene).unwrap().render(&away).unwrap();
    assert!(view.depth.iter().all(|&d| d == 0.0) && view.mask.iter().all(|&m| m == BACKGROUND_ID));
    let bad = Camera { intrinsics: Intrinsics { fy: -1.0, ..Default::default() }, ..away };
    assert!(Renderer::new(&scene).unwrap().render(&bad).unwrap_err().to_string().contains("fy = -1"));
    // NaN depth counts as no measurement everywhere.
    let nan = vec![f32::NAN; 640 * 480];
    assert!(back_project(&nan, &[], &ring()[0]).unwrap().0.is_empty());
    let mut tsdf = Tsdf::new(TsdfParams::default()).unwrap();
    tsdf.integrate(&nan, &ring()[0]).unwrap();
    assert_eq!(tsdf.observed_voxels(), 0);
}

fn noisy(obs_depth: &[f32], model: &NoiseModel, level: f64, seed: u64) -> Vec<f32> {
    apply_noise(obs_depth, 640, 480, model, level, seed).unwrap()
}

#[test]
fn noise_is_seeded_and_thread_count_independent() {
    let scene = test_scene();
    let view = Renderer::new(&scene).unwrap().render(&ring()[0]).unwrap();
    let models = [
        NoiseModel::Kinect(KinectParams::default()),
        NoiseModel::Gamma(GammaParams { rate: 1.0, ..Default::default() }),
    ];
    for model in &models {
        assert_eq!(noisy(&view.depth, model, 0.0, 5), view.depth, "{model:?}: level 0 must be identity");
        let a = noisy(&view.depth, model, 1.0, 5);
        assert_eq!(a, noisy(&view.depth, model, 1.0, 5), "{model:?}: same seed, different output");
        assert_ne!(a, noisy(&view.depth, model, 1.0, 6), "{model:?}: another seed, same output");
        let in_pool = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| noisy(&view.depth, model, 1.0, 5))
        };
        assert_eq!(in_pool(1), in_pool(2), "{model:?}: output depends on the thread count");
        // Plausible magnitudes: Kinect keeps 90 % of pixels within 2 cm; the Gamma multiplier has a
        // 3 % deviation, so at about 0.8 m 99 % stay within 12 cm. Kinect leaves some holes.
        let (tol, share) = if matches!(model, NoiseModel::Kinect(_)) { (0.02, 0.9) } else { (0.12, 0.99) };
        let (mut close, mut valid, mut holes) = (0, 0, 0);
        for (z, n) in view.depth.iter().zip(&a) {
            if *z > 0.0 {
                valid += 1;
                holes += (*n == 0.0) as usize;
                close += ((z - n).abs() < tol) as usize;
            }
        }
        assert!(close as f64 > share * valid as f64, "{model:?}: only {close}/{valid} pixels within {tol} m");
        if matches!(model, NoiseModel::Kinect(_)) {
            assert!(holes > 0 && (holes as f64) < 0.2 * valid as f64, "kinect holes {holes}/{valid}");
        }
    }
    assert_eq!(noisy(&view.depth, &NoiseModel::None, 1.0, 5), view.depth);
    assert!(
        apply_noise(&view.depth, 640, 480, &models[0], -1.0, 0).unwrap_err().to_string().contains("noise.level = -1")
    );
}

/// Depth of a sphere by ray casting the closed form, per pixel.
fn sphere_depth(cam: &Camera, c: &Point3, r: f64) -> Vec<f32> {
    let k = cam.intrinsics;
    let o = cam.position();
    let mut out = vec![0f32; k.pixels()];
    for v in 0..k.height {
        for u in 0..k.width {
            let d = cam.extrinsics.rotation * k.pixel_ray(u as f64, v as f64);
            let oc = o - c;
            let (a, b, cc) = (d.dot(&d), 2.0 * d.dot(&oc), oc.dot(&oc) - r * r);
            let disc = b * b - 4.0 * a * cc;
            if disc >= 0.0 {
                out[v * k.width + u] = ((-b - disc.sqrt()) / (2.0 * a)) as f32;
            }
        }
    }
    out
}

#[test]
fn tsdf_zero_crossing_is_on_the_surface() {
    let params = TsdfParams::default();
    let half = 0.5 * params.size / params.resolution as f64;
    // A plane: the empty table from the ring.
    let obs = observe_scene(&scene_of(vec![]), &ObserveParams::default()).unwrap();
    let tsdf = obs.tsdf(&params).unwrap();
    let surf = tsdf.surface_points();
    assert!(surf.len() > 1000, "{} plane surface points", surf.len());
    for p in &surf.points {
        assert!(p.z.abs() < half, "plane surface point {p:?} off by more than half a voxel");
    }
    // VGN encoding: surface at 0.5, free space above it.
    let grid = tsdf.vgn_grid();
    let (x, y) = (20, 20);
    let column: Vec<f32> = (0..40).map(|z| grid[tsdf.index(x, y, z)]).collect();
    let above = (0..40).find(|&z| tsdf.voxel_centre(x, y, z).z > 0.0).unwrap();
    assert!(column[above] > 0.5 && column[above - 1] < 0.5, "column {column:?}");
    // A sphere, r 6 cm at 10 cm height, from 6 analytic depth images, in VGN's 40³ layout and at
    // 64³ over 20 cm. Neighbouring voxels average the projective distances of different subsets
    // of views, which bends the crossing: 95 % of it lies within half a voxel, the worst point
    // within 0.65 voxel, and the mean within 0.15 voxel.
    let (c, r) = (Point3::new(0.0, 0.0, 0.1), 0.06);
    for params in [TsdfParams::centred(c, 0.3, 40), TsdfParams::centred(c, 0.2, 64)] {
        let mut tsdf = Tsdf::new(params).unwrap();
        for cam in ring() {
            tsdf.integrate(&sphere_depth(&cam, &c, r), &cam).unwrap();
        }
        let s = tsdf.voxel_size();
        let surf = tsdf.surface_points();
        assert!(surf.len() > 300, "{} sphere surface points", surf.len());
        let mut errs: Vec<f64> = surf.points.iter().map(|p| ((p - c).norm() - r).abs()).collect();
        errs.sort_by(f64::total_cmp);
        let (p95, worst) = (errs[errs.len() * 95 / 100], errs[errs.len() - 1]);
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        eprintln!("voxel {s}: sphere crossing mean {mean:.5} m, p95 {p95:.5} m, worst {worst:.5} m");
        assert!(
            p95 < 0.5 * s && worst < 0.65 * s && mean < 0.15 * s,
            "voxel {s}: mean {mean}, p95 {p95}, worst {worst}"
        );
        let outward = surf.points.iter().zip(&surf.normals).filter(|(p, n)| n.dot(&(*p - c)) > 0.0).count();
        assert!(outward as f64 > 0.95 * surf.len() as f64, "normals point outward for {outward}/{}", surf.len());
    }
}

#[test]
fn tsdf_of_a_can_has_the_bench_layout() {
    let obs = observe_scene(&test_scene(), &ObserveParams::default()).unwrap();
    let tsdf = obs.tsdf(&TsdfParams::default()).unwrap();
    assert_eq!((tsdf.tsdf.len(), tsdf.voxel_size()), (64_000, 0.0075));
    let grid = tsdf.vgn_grid();
    assert!(grid.iter().all(|&g| g == 0.0 || (0.01..=0.99).contains(&g)));
    let arrays = parse_npz(&tsdf.to_npz_bytes().unwrap()).unwrap();
    let vgn = &arrays.iter().find(|(n, _)| n == "vgn_grid").unwrap().1;
    assert_eq!((vgn.shape.clone(), vgn.to_f32().unwrap()), (vec![40, 40, 40], grid));
    assert_eq!(tsdf.to_npz_bytes().unwrap(), tsdf.to_npz_bytes().unwrap());
}

#[test]
fn npz_round_trip_and_same_bytes() {
    let scene = test_scene();
    let params = ObserveParams { noise: NoiseModel::Kinect(KinectParams::default()), seed: 3, ..Default::default() };
    let obs = observe_scene(&scene, &params).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("obs.npz");
    obs.write_npz(&path).unwrap();
    let back = Observation::read_npz(&path).unwrap();
    assert_eq!(back.depth, obs.depth);
    assert_eq!(back.masks, obs.masks);
    for (a, b) in back.cameras.iter().zip(&obs.cameras) {
        assert_eq!(a.intrinsics, b.intrinsics);
        assert!((a.extrinsics.to_homogeneous() - b.extrinsics.to_homogeneous()).abs().max() < 1e-12);
    }
    let again = observe_scene(&scene, &params).unwrap();
    let path2 = dir.path().join("again.npz");
    again.write_npz(&path2).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&path2).unwrap(), "same input, different bytes");
    let names: Vec<String> = parse_npz(&std::fs::read(&path).unwrap()).unwrap().into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["format_version", "depth", "masks", "intrinsics", "extrinsics", "scene"]);
    assert_eq!(back.scene.as_deref(), Some(scene.id.as_str()));
    std::fs::write(&path, b"not a zip").unwrap();
    assert!(Observation::read_npz(&path).unwrap_err().to_string().contains("obs.npz"));
}

fn read_npy(path: &Path) -> Option<NpyArray> {
    Some(NpyArray::from_npy(&std::fs::read(path).ok()?).unwrap())
}

/// The shared bench's cloud: 49 000 surface points and 1 000 planted outliers. Open3D keeps
/// 48 995 with all planted points removed (bench/sensing README).
#[test]
fn statistical_outliers_match_open3d_on_the_bench_cloud() {
    let Some(cloud) = read_npy(&Path::new(BENCH_INPUT).join("pointcloud.npy")) else {
        eprintln!("bench input not found; skipped");
        return;
    };
    let flags = read_npy(&Path::new(BENCH_INPUT).join("pointcloud_is_outlier.npy")).unwrap();
    assert_eq!(flags.descr, "|b1");
    let xyz = cloud.to_f32().unwrap();
    let pts: Vec<Point3> = xyz.chunks_exact(3).map(|c| Point3::new(c[0] as f64, c[1] as f64, c[2] as f64)).collect();
    let kept = remove_statistical_outliers(&pts, 20, 2.0).unwrap();
    assert_eq!(kept.len(), 48_995, "Open3D keeps 48 995");
    assert!(kept.iter().all(|&i| flags.data[i] == 0), "a planted outlier was kept");
    let down = PointCloud::from_points(pts).voxel_down_sample(0.005).unwrap();
    assert_eq!(down.len(), 28_453, "Open3D's voxel_down_sample(0.005) gives 28 453 points");
}

/// Our depth of the bench's cam0 against Open3D's Embree depth of the same rays.
#[test]
fn depth_matches_open3d_on_the_bench_scene() {
    let Some(reference) = read_npy(&Path::new(BENCH_INPUT).join("depth.npy")) else {
        eprintln!("bench input not found; skipped");
        return;
    };
    let reference = reference.to_f32().unwrap();
    let meshes = (0..10).map(|i| {
        let m = r2s2r_env::mesh::read_ply(&Path::new(BENCH_INPUT).join(format!("obj_{i:02}.ply"))).unwrap();
        (m, Isometry3::identity())
    });
    let mut scene = scene_of(meshes.collect());
    scene.table.half_extents = [0.5, 0.5];
    let cam = Camera::look_at(Intrinsics::default(), Point3::new(0.6, 0.0, 0.5), Point3::origin()).unwrap();
    let view = Renderer::new(&scene).unwrap().render(&cam).unwrap();
    let (mut worst, mut disagree) = (0f32, 0usize);
    for (a, b) in view.depth.iter().zip(&reference[..640 * 480]) {
        if (*a > 0.0) != (*b > 0.0) {
            disagree += 1;
        } else if *a > 0.0 {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst < 1e-4, "max |Δz| {worst} m against Open3D");
    assert!(disagree <= 3, "{disagree} pixels disagree on hit/miss");
}

/// A sphere mesh: an icosahedron subdivided `levels` times, vertices pushed onto the sphere.
fn icosphere(centre: Point3, r: f64, levels: usize) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vector3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::new(p[0], p[1], p[2]).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut split = |a: u32, b: u32, v: &mut Vec<Vector3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push((v[a as usize] + v[b as usize]).normalize());
                v.len() as u32 - 1
            })
        };
        f = f
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (split(a, b, &mut v), split(b, c, &mut v), split(c, a, &mut v));
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    TriMesh::new(v.iter().map(|d| centre + d * r).collect(), f).unwrap()
}

/// Closed-form sphere depth against the rendered icosphere (20 480 faces, vertices on the
/// sphere, faces at most 9 µm inside it): within 0.1 mm wherever the ray meets the sphere at
/// less than 75° incidence, and the silhouette agrees up to the faceting.
#[test]
fn rendered_sphere_depth_matches_closed_form() {
    let (c, r) = (Point3::new(0.05, -0.02, 0.08), 0.06);
    let scene = scene_of(vec![(icosphere(c, r, 5), Isometry3::identity())]);
    let renderer = Renderer::new(&scene).unwrap();
    let mut cams = ring();
    cams.push(Camera::look_at(Intrinsics::default(), Point3::new(0.05, -0.02, 0.5), c).unwrap());
    for (ci, cam) in cams.iter().enumerate() {
        let view = renderer.render(cam).unwrap();
        let exact = sphere_depth(cam, &c, r);
        let (mut checked, mut worst) = (0, 0f64);
        for v in 0..view.height {
            for u in 0..view.width {
                let i = v * view.width + u;
                if exact[i] == 0.0 {
                    continue;
                }
                let d = (cam.extrinsics.rotation * cam.intrinsics.pixel_ray(u as f64, v as f64)).normalize();
                let hit = cam.back_project(u as f64, v as f64, exact[i] as f64);
                let cos = ((hit - c) / r).dot(&-d);
                if cos < 0.26 {
                    continue;
                }
                assert_eq!(view.mask[i], 1, "camera {ci} pixel ({u},{v}) should see the sphere");
                let err = (view.depth[i] as f64 - exact[i] as f64).abs();
                worst = worst.max(err);
                checked += 1;
            }
        }
        assert!(worst < 1e-4, "camera {ci}: worst |Δz| {worst} m over {checked} pixels");
        assert!(checked > 5000, "camera {ci}: only {checked} sphere pixels");
    }
}

/// A plane of 2 × 80 × 60 triangles whose edges project exactly through pixel centres: every
/// pixel inside it is covered (no cracks along shared edges) and sees the plane's depth.
#[test]
fn shared_edges_through_pixel_centres_leave_no_cracks() {
    let k = Intrinsics::default();
    let h = 0.58; // 1 mm on the table is 1 pixel
    let cam = Camera::look_at(k, Point3::new(0.0, 0.0, h), Point3::origin()).unwrap();
    let (n_u, n_v, step) = (80, 60, 8usize);
    // Grid corner (i, j) projects to pixel (8i, 8j), so the grid lines and the diagonals all
    // pass through pixel centres.
    let mut verts = Vec::new();
    for j in 0..=n_v {
        for i in 0..=n_u {
            verts.push(cam.back_project((i * step) as f64, (j * step) as f64, h));
        }
    }
    let at = |i: usize, j: usize| (j * (n_u + 1) + i) as u32;
    let mut tris = Vec::new();
    for j in 0..n_v {
        for i in 0..n_u {
            tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    let plane = TriMesh::new(verts, tris).unwrap();
    let renderer = Renderer::from_meshes(vec![(plane, 1)]).unwrap();
    let view = renderer.render(&cam).unwrap();
    // Pixels on the plane's outer border (row 0, column 0) may fall either side of it.
    let holes: Vec<usize> =
        (0..view.depth.len()).filter(|&i| i % 640 > 0 && i / 640 > 0 && view.mask[i] != 1).collect();
    assert!(
        holes.is_empty(),
        "{} uncovered pixels, first at {:?}",
        holes.len(),
        holes.first().map(|i| (i % 640, i / 640))
    );
    let worst = view.depth.iter().filter(|&&z| z > 0.0).map(|&z| (z as f64 - h).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "plane depth off by {worst}");
}

/// A camera 5 cm above the table looking along it: table triangles reach behind the camera,
/// and their pixels must still get the plane's closed-form depth.
#[test]
fn triangles_behind_the_camera_are_clipped_exactly() {
    let scene = scene_of(vec![]);
    let cam = Camera::look_at(Intrinsics::default(), Point3::new(0.0, 0.0, 0.05), Point3::new(0.3, 0.05, 0.0)).unwrap();
    let view = Renderer::new(&scene).unwrap().render(&cam).unwrap();
    let o = cam.position();
    let (mut seen, half) = (0, scene.table.half_extents[0]);
    for v in 0..480 {
        for u in 0..640 {
            let i = v * 640 + u;
            let d = cam.extrinsics.rotation * cam.intrinsics.pixel_ray(u as f64, v as f64);
            if d.z >= 0.0 {
                continue;
            }
            let t = o.z / -d.z;
            let (x, y) = (o.x + t * d.x, o.y + t * d.y);
            if x.abs() > half - 1e-3 || y.abs() > half - 1e-3 {
                continue;
            }
            assert_eq!(view.mask[i], TABLE_ID, "pixel ({u},{v}) should see the table at ({x:.3},{y:.3})");
            assert!((view.depth[i] as f64 - t).abs() < 1e-4 * t.max(1.0), "pixel ({u},{v}): {} vs {t}", view.depth[i]);
            seen += 1;
        }
    }
    assert!(seen > 100_000, "{seen} table pixels");
}

#[test]
fn rendering_does_not_depend_on_the_thread_count() {
    let scene = test_scene();
    let renderer = Renderer::new(&scene).unwrap();
    let in_pool = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| ring().iter().map(|c| renderer.render(c).unwrap()).collect::<Vec<_>>())
    };
    assert_eq!(in_pool(1), in_pool(3));
}

#[test]
fn fusing_views_at_once_equals_fusing_them_in_turn() {
    let obs = observe_scene(&test_scene(), &ObserveParams::default()).unwrap();
    let params = TsdfParams::centred(Point3::new(0.0, 0.0, 0.05), 0.32, 48);
    let mut one_by_one = Tsdf::new(params.clone()).unwrap();
    for (d, c) in obs.depth.iter().zip(&obs.cameras) {
        one_by_one.integrate(d, c).unwrap();
    }
    assert_eq!(obs.tsdf(&params).unwrap(), one_by_one);
    assert!(one_by_one.observed_voxels() > 10_000);
    let short = vec![0f32; 10];
    let e = Tsdf::new(params).unwrap().integrate_views(&[&short], &obs.cameras[..1]).unwrap_err();
    assert!(e.to_string().contains("depth image 0"), "{e}");
}

#[test]
fn cameras_from_matrices_must_be_rigid() {
    let cam = ring()[2];
    let (k, t) = (cam.intrinsics.matrix(), cam.extrinsic_matrix());
    let back = Camera::from_matrices(640, 480, &k, &t, 0).unwrap();
    assert!((back.extrinsics.to_homogeneous() - cam.extrinsics.to_homogeneous()).abs().max() < 1e-12);
    let mut scaled = t;
    scaled[0][0] *= 2.0;
    let e = Camera::from_matrices(640, 480, &k, &scaled, 4).unwrap_err();
    assert!(matches!(e, SensingError::Extrinsics { camera: 4, .. }), "{e}");
    let mut bad_k = k;
    bad_k[1][1] = 0.0;
    assert!(Camera::from_matrices(640, 480, &bad_k, &t, 0).unwrap_err().to_string().contains("fy = 0"));
}
