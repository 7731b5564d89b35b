//! Importing real meshes: the file formats, repair of scan defects, the canonical frame, refusals
//! and the decomposition cache.

use std::path::Path;
use std::time::Instant;

use r2s2r_env::mesh::{
    DecompositionParams, MeshError, RepairParams, convex_decompose_cached, read_mesh, repair_mesh, write_obj,
    write_ply, write_stl,
};
use r2s2r_env::objects::{ImportParams, ObjectError, UpAxis, import_object};
use r2s2r_env::prelude::*;

/// A closed bottle-like solid of revolution about z, metres: body radius 3.5 cm, height 20 cm.
fn bottle(around: usize, rings: usize) -> TriMesh {
    let height = 0.2;
    let radius = |z: f64| match z {
        z if z < 0.12 => 0.035,
        z if z < 0.16 => 0.035 + (0.012 - 0.035) * (z - 0.12) / 0.04,
        _ => 0.012,
    };
    let mut vertices = Vec::new();
    for k in 0..rings {
        let z = height * k as f64 / (rings - 1) as f64;
        for i in 0..around {
            let a = std::f64::consts::TAU * i as f64 / around as f64;
            vertices.push(Point3::new(radius(z) * a.cos(), radius(z) * a.sin(), z));
        }
    }
    let (bottom, top) = (vertices.len() as u32, vertices.len() as u32 + 1);
    vertices.push(Point3::new(0.0, 0.0, 0.0));
    vertices.push(Point3::new(0.0, 0.0, height));
    let id = |k: usize, i: usize| (k * around + i % around) as u32;
    let mut triangles = Vec::new();
    for k in 0..rings - 1 {
        for i in 0..around {
            let (a, b, c, d) = (id(k, i), id(k, i + 1), id(k + 1, i + 1), id(k + 1, i));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for i in 0..around {
        triangles.push([bottom, id(0, i + 1), id(0, i)]);
        triangles.push([top, id(rings - 1, i), id(rings - 1, i + 1)]);
    }
    TriMesh::new(vertices, triangles).unwrap()
}

/// Splits the edge a→b of triangle `t` and of its neighbour at a point `frac` of the way from a,
/// leaving two needle triangles whose short edge is a–m.
fn add_needles(mesh: &mut TriMesh, t: usize, frac: f64) {
    let [a, b, c] = mesh.triangles[t];
    let n = mesh.triangles.iter().position(|u| (0..3).any(|k| u[k] == b && u[(k + 1) % 3] == a)).unwrap();
    let k = (0..3).find(|&k| mesh.triangles[n][k] == b).unwrap();
    let d = mesh.triangles[n][(k + 2) % 3];
    let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
    let m = mesh.vertices.len() as u32;
    mesh.vertices.push(pa + (pb - pa) * frac);
    mesh.triangles[t] = [a, m, c];
    mesh.triangles[n] = [b, m, d];
    mesh.triangles.push([m, b, c]);
    mesh.triangles.push([m, a, d]);
}

/// Every triangle with its own three vertices, as STL stores it.
fn unwelded(mesh: &TriMesh) -> TriMesh {
    let vertices = (0..mesh.triangles.len()).flat_map(|i| mesh.triangle(i)).collect();
    let triangles = (0..mesh.triangles.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    TriMesh { vertices, triangles }
}

/// `clean` (z-up, metres) with the defects of a real scan, in y-up centimetres.
fn scanned(clean: &TriMesh, around: usize) -> TriMesh {
    let mut m = clean.clone();
    // A small hole: three side triangles of a middle ring.
    let first = 2 * around * 40 + 10; // even: the first triangle of a quad
    for t in [first + 3, first + 1, first] {
        m.triangles.remove(t);
    }
    for t in [500, 7000, 15000] {
        add_needles(&mut m, t, 1e-3);
    }
    for i in (0..m.triangles.len()).step_by(97) {
        m.triangles[i].swap(0, 1);
    }
    let fragment = TriMesh::cuboid(Vector3::new(5e-4, 5e-4, 5e-4));
    m.append(&fragment.transformed(&Isometry3::translation(0.08, 0.0, 0.05)));
    let mut soup = unwelded(&m);
    for p in &mut soup.vertices {
        *p = Point3::new(p.x, p.z, -p.y) * 100.0;
    }
    soup
}

fn assert_canonical_bottle(model: &ObjectModel, clean: &TriMesh, what: &str) {
    let m = &model.mesh;
    assert!(m.topology().is_watertight(), "{what}: {:?}", m.topology());
    let (lo, hi) = m.aabb();
    let (clo, chi) = clean.aabb();
    assert!(lo.z.abs() < 1e-12, "{what}: rests at z = {}", lo.z);
    assert!((lo.x + hi.x).abs() < 1e-12 && (lo.y + hi.y).abs() < 1e-12, "{what}: not centred: {lo} {hi}");
    for k in 0..3 {
        let (got, want) = (hi[k] - lo[k], chi[k] - clo[k]);
        assert!((got - want).abs() < 1e-3, "{what}: extent along axis {k} is {got} m, expected {want} m");
    }
    let rel = (m.volume() - clean.volume()).abs() / clean.volume();
    eprintln!("{what}: height {:.6} m (clean {:.6}), volume error {rel:.2e}", hi.z - lo.z, chi.z - clo.z);
    assert!(rel < 0.01, "{what}: volume {} vs clean {} ({rel:.2e})", m.volume(), clean.volume());
    assert!((model.mass - m.volume() * 500.0).abs() < 1e-12);
}

#[test]
fn a_scanned_centimetre_y_up_bottle_imports_upright_in_metres() {
    let around = 96;
    let clean = bottle(around, 121);
    assert!(clean.topology().is_watertight());
    let scan = scanned(&clean, around);
    assert!((10_000..50_000).contains(&scan.triangles.len()), "{}", scan.triangles.len());
    let dir = tempfile::tempdir().unwrap();
    let mut params = ImportParams::new("bottle_scan", Category::Bottle);
    params.scale = 0.01;
    params.up = UpAxis::Y;
    params.decomposition.resolution = 32;
    for name in ["scan.stl", "scan.obj"] {
        let path = dir.path().join(name);
        if name.ends_with("stl") { write_stl(&path, &scan) } else { write_obj(&path, &scan) }.unwrap();
        let t = Instant::now();
        let (model, report) = import_object(&path, &params).unwrap();
        eprintln!(
            "{name}: {} triangles imported in {:.3} s; {}",
            scan.triangles.len(),
            t.elapsed().as_secs_f64(),
            report.repair
        );
        assert_canonical_bottle(&model, &clean, name);
        let r = &report.repair;
        assert_eq!(r.dropped_components, 1, "{name}: {r}");
        assert_eq!(r.filled_holes, 1, "{name}: {r}");
        assert_eq!(r.collapsed_vertices, 3, "{name}: {r}");
        assert!(r.flipped_triangles > 200, "{name}: {r}");
        assert!(!model.parts.is_empty());
    }
}

#[test]
fn repair_of_fifty_thousand_triangles_is_fast() {
    let clean = bottle(160, 157);
    let soup = unwelded(&clean);
    assert!(soup.triangles.len() >= 50_000, "{}", soup.triangles.len());
    let t = Instant::now();
    let (fixed, report) = repair_mesh(&soup, &RepairParams::default()).unwrap();
    let secs = t.elapsed().as_secs_f64();
    eprintln!("repair of {} triangles: {secs:.3} s; {report}", soup.triangles.len());
    assert_eq!(fixed.triangles.len(), clean.triangles.len());
    // The crate itself is unoptimised in the dev profile; the 1 s goal is for optimised builds.
    let limit = if cfg!(debug_assertions) { 5.0 } else { 0.5 };
    assert!(secs < limit, "{secs} s");
}

fn ascii_stl(mesh: &TriMesh) -> String {
    let mut s = String::from("solid cube\n");
    for i in 0..mesh.triangles.len() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for p in mesh.triangle(i) {
            s.push_str(&format!("      vertex {} {} {}\n", p.x, p.y, p.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s + "endsolid cube\n"
}

#[test]
fn the_same_cube_in_every_format_has_the_same_volume() {
    let cube = TriMesh::cuboid(Vector3::new(0.05, 0.04, 0.03));
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    write_obj(&p("cube.obj"), &cube).unwrap();
    write_stl(&p("cube.stl"), &cube).unwrap();
    std::fs::write(p("ascii.STL"), ascii_stl(&cube)).unwrap();
    write_ply(&p("cube.ply"), &cube).unwrap();
    // Binary STL whose 80-byte header begins with "solid", as many exporters write it.
    let mut bytes = std::fs::read(p("cube.stl")).unwrap();
    bytes[..11].copy_from_slice(b"solid cube ");
    std::fs::write(p("solid_header.stl"), &bytes).unwrap();
    for name in ["cube.obj", "cube.stl", "ascii.STL", "cube.ply", "solid_header.stl"] {
        let m = read_mesh(&p(name)).unwrap();
        let (m, _) = repair_mesh(&m, &RepairParams::default()).unwrap();
        assert!(m.topology().is_watertight(), "{name}");
        assert!((m.volume() - cube.volume()).abs() < 1e-9, "{name}: {}", m.volume());
    }
}

fn import_err(dir: &Path, name: &str, mesh: &TriMesh) -> String {
    let path = dir.join(name);
    write_obj(&path, mesh).unwrap();
    let e = import_object(&path, &ImportParams::new("x", Category::Can)).unwrap_err().to_string();
    assert!(e.contains(name), "{e}");
    e
}

#[test]
fn large_holes_and_non_manifold_edges_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let mut open = TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05));
    open.triangles.truncate(10);
    let e = import_err(dir.path(), "open.obj", &open);
    assert!(e.contains("too large to fill") && e.contains("4 boundary edges"), "{e}");

    // Two boxes touching along one edge: four triangles on that edge.
    let a = TriMesh::cuboid(Vector3::new(0.05, 0.05, 0.05));
    let mut two = a.clone();
    two.append(&a.transformed(&Isometry3::translation(0.1, 0.1, 0.0)));
    let e = import_err(dir.path(), "pinched.obj", &two);
    assert!(e.contains("1 non-manifold edges") && e.contains("more than two triangles"), "{e}");
}

#[test]
fn garbage_unknown_extensions_and_wrong_units_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let params = ImportParams::new("x", Category::Mug);
    for name in ["garbage.stl", "garbage.obj", "garbage.ply"] {
        let path = dir.path().join(name);
        std::fs::write(&path, (0..200u8).map(|b| b.wrapping_mul(37)).collect::<Vec<_>>()).unwrap();
        let e = import_object(&path, &params).unwrap_err();
        assert!(matches!(e, ObjectError::Mesh(MeshError::Format { .. })), "{name}: {e:?}");
        assert!(e.to_string().contains(name), "{e}");
    }
    let e = import_object(&dir.path().join("mug.fbx"), &params).unwrap_err().to_string();
    assert!(e.contains("mug.fbx") && e.contains("unknown mesh file extension"), "{e}");
    let e = import_object(&dir.path().join("missing.obj"), &params).unwrap_err().to_string();
    assert!(e.contains("missing.obj"), "{e}");

    let e = import_err(dir.path(), "mm.obj", &TriMesh::cuboid(Vector3::new(40.0, 40.0, 60.0)));
    assert!(e.contains("millimetres") && e.contains("--scale 0.001"), "{e}");
    let e = import_err(dir.path(), "cm.obj", &TriMesh::cuboid(Vector3::new(4.0, 4.0, 6.0)));
    assert!(e.contains("centimetres") && e.contains("--scale 0.01"), "{e}");
}

fn assert_convex_and_closed(hull: &TriMesh) {
    assert!(hull.topology().is_watertight(), "{:?}", hull.topology());
    let scale = {
        let (lo, hi) = hull.aabb();
        (hi - lo).norm()
    };
    for i in 0..hull.triangles.len() {
        let [a, b, c] = hull.triangle(i);
        let cross = (b - a).cross(&(c - a));
        if cross.norm() == 0.0 {
            continue;
        }
        let n = cross.normalize();
        let worst = hull.vertices.iter().map(|p| n.dot(&(p - a))).fold(f64::MIN, f64::max);
        assert!(worst < 1e-6 * scale, "vertex {worst} m outside face {i}");
    }
}

#[test]
fn a_second_decomposition_comes_from_the_cache() {
    let mesh = bottle(32, 24);
    let dir = tempfile::tempdir().unwrap();
    let params = DecompositionParams::default();
    let t = Instant::now();
    let (first, hit) = convex_decompose_cached(&mesh, &params, dir.path()).unwrap();
    let cold = t.elapsed().as_secs_f64();
    assert!(!hit);
    let t = Instant::now();
    let (second, hit) = convex_decompose_cached(&mesh, &params, dir.path()).unwrap();
    let warm = t.elapsed().as_secs_f64();
    eprintln!("decomposition ({params}): {} hulls, cold {cold:.3} s, cached {warm:.4} s", first.len());
    assert!(hit);
    assert_eq!(first, second);
    assert!(warm < cold / 5.0, "cached {warm} s vs {cold} s");
    assert!(first.len() > 1, "a bottle with a neck is not one hull");
    first.iter().for_each(assert_convex_and_closed);
    let other = DecompositionParams { resolution: 32, ..params };
    assert!(!convex_decompose_cached(&mesh, &other, dir.path()).unwrap().1, "different knobs must miss");
}
