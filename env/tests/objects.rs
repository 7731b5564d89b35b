//! The default object set: every object is a watertight solid in the canonical frame, within its
//! category's dimensions, with an honest convex decomposition; the set is seeded and split.

use std::sync::OnceLock;

use r2s2r_env::objects::Shape;
use r2s2r_env::prelude::*;

/// The default set and its built models, built once for all tests (it is the expensive part).
fn default_set() -> &'static (ObjectSet, Vec<ObjectModel>) {
    static SET: OnceLock<(ObjectSet, Vec<ObjectModel>)> = OnceLock::new();
    SET.get_or_init(|| {
        let set = ObjectSet::generate(&ObjectSetParams::default());
        let models = set.build_all().expect("the default set builds");
        (set, models)
    })
}

/// Distance along `dir` from `origin` to the nearest triangle of `mesh`, if any (Möller–Trumbore).
fn cast_ray(mesh: &TriMesh, origin: Point3, dir: Vector3) -> Option<f64> {
    (0..mesh.triangles.len())
        .filter_map(|i| {
            let [a, b, c] = mesh.triangle(i);
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(&e2);
            let det = e1.dot(&p);
            if det.abs() < 1e-18 {
                return None;
            }
            let s = origin - a;
            let u = s.dot(&p) / det;
            let q = s.cross(&e1);
            let v = dir.dot(&q) / det;
            let t = e2.dot(&q) / det;
            (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-9).then_some(t)
        })
        .min_by(|a, b| a.total_cmp(b))
}

#[test]
fn every_default_object_is_a_watertight_solid_resting_centred_on_the_table() {
    let (set, models) = default_set();
    assert_eq!(models.len(), 546);
    for (recipe, model) in set.recipes.iter().zip(models) {
        let topo = model.mesh.topology();
        assert!(topo.is_watertight(), "{}: {topo:?}", model.id);
        assert_eq!(topo.components, 1, "{}: {topo:?}", model.id);
        let genus_zero = if model.category == Category::Mug { 0 } else { 2 };
        assert_eq!(topo.euler_characteristic, genus_zero, "{}: {topo:?}", model.id);
        let (lo, hi) = model.mesh.aabb();
        assert!(lo.z.abs() < 1e-9, "{}: min z {}", model.id, lo.z);
        assert!(((lo.y + hi.y) / 2.0).abs() < 1e-3, "{}: y centre {}", model.id, (lo.y + hi.y) / 2.0);
        if let Shape::Mug(mug) = &recipe.shape {
            // The body's axis is at the origin and the handle sticks out along +x.
            assert!((lo.x + mug.radius).abs() < 1e-3, "{}: body min x {} vs radius {}", model.id, lo.x, mug.radius);
            assert!(hi.x > mug.radius + 0.025, "{}: handle reaches only x = {}", model.id, hi.x);
        } else {
            assert!(((lo.x + hi.x) / 2.0).abs() < 1e-3, "{}: x centre {}", model.id, (lo.x + hi.x) / 2.0);
        }
    }
}

#[test]
fn dimensions_stay_in_the_stated_ranges() {
    let (_, models) = default_set();
    for m in models {
        let (lo, hi) = m.mesh.aabb();
        let (across, tall) = (hi.y - lo.y, hi.z - lo.z);
        let (a, t) = match m.category {
            Category::Can => ((0.05, 0.10), (0.07, 0.15)),
            Category::Bottle => ((0.06, 0.10), (0.15, 0.30)),
            Category::Bowl => ((0.10, 0.22), (0.025, 0.20)),
            Category::Mug => ((0.07, 0.10), (0.08, 0.12)),
        };
        // `across` is measured along y, where a polygon's width falls short of its diameter by cos(π/n).
        assert!(across >= a.0 * 0.995 && across <= a.1, "{}: {across} m across, expected {a:?}", m.id);
        assert!(tall >= t.0 && tall <= t.1, "{}: {tall} m tall, expected {t:?}", m.id);
    }
}

#[test]
fn mug_handles_leave_room_for_a_finger() {
    let (set, models) = default_set();
    for (recipe, model) in set.recipes.iter().zip(models) {
        let Shape::Mug(mug) = &recipe.shape else { continue };
        let (lo_z, hi_z) = (mug.handle_centre - 0.0125, mug.handle_centre + 0.0125);
        // A 2 cm × 2.5 cm finger box against the wall, in the handle's plane, touches nothing.
        // Rays run just off y = 0, so they do not graze the tube's seam edges.
        for k in 0..=10 {
            let z = lo_z + (hi_z - lo_z) * k as f64 / 10.0;
            let origin = Point3::new(mug.radius + 1e-6, 1e-5, z);
            let hit = cast_ray(&model.mesh, origin, Vector3::x()).expect("the handle closes the hole");
            assert!(hit >= 0.02, "{}: at z = {z}, the handle is {hit} m from the wall", model.id);
        }
        for k in 0..=10 {
            let x = mug.radius + 0.0005 + 0.0195 * k as f64 / 10.0;
            let origin = Point3::new(x, 1e-5, mug.handle_centre);
            let up = cast_ray(&model.mesh, origin, Vector3::z()).expect("top arm");
            let down = cast_ray(&model.mesh, origin, -Vector3::z()).expect("bottom arm");
            assert!(up >= 0.0125 && down >= 0.0125, "{}: at x = {x}, vertical room {up} + {down}", model.id);
        }
    }
}

#[test]
fn bowls_are_concave_and_mug_cavities_are_open() {
    let (set, models) = default_set();
    for (recipe, model) in set.recipes.iter().zip(models) {
        let (_, hi) = model.mesh.aabb();
        let origin = Point3::new(1e-5, 7e-6, hi.z + 0.01);
        let depth = cast_ray(&model.mesh, origin, -Vector3::z()).expect("the axis ray hits the object");
        let floor = origin.z - depth;
        match &recipe.shape {
            Shape::Bowl(bowl) => {
                assert!((floor - bowl.inner_bottom()).abs() < 1e-6, "{}: floor {floor}", model.id);
                assert!(hi.z - floor >= 0.5 * hi.z, "{}: rim {} over floor {floor}", model.id, hi.z);
            }
            Shape::Mug(mug) => {
                assert!((floor - mug.bottom).abs() < 1e-6, "{}: the axis ray stopped at {floor}", model.id);
            }
            _ => assert!((floor - hi.z).abs() < 1e-6, "{}: a closed top at {}, hit {floor}", model.id, hi.z),
        }
    }
}

#[test]
fn convex_parts_are_closed_convex_and_add_up_to_the_mesh() {
    let (set, models) = default_set();
    // Per category: most parts, lowest and highest volume ratio.
    let mut stats = [(0usize, f64::MAX, f64::MIN); 4];
    for (i, m) in models.iter().enumerate() {
        let (lo, hi) = m.mesh.aabb();
        let mut sum = 0.0;
        for (k, part) in m.parts.iter().enumerate() {
            let topo = part.topology();
            assert!(topo.is_watertight() && topo.euler_characteristic == 2, "{} part {k}: {topo:?}", m.id);
            for i in 0..part.triangles.len() {
                let [a, b, c] = part.triangle(i);
                let n = (b - a).cross(&(c - a));
                let n = n / n.norm();
                let worst = part.vertices.iter().map(|p| (p - a).dot(&n)).fold(f64::MIN, f64::max);
                assert!(worst < 1e-5, "{} part {k}: vertex {worst} m outside face {i}", m.id);
            }
            let (plo, phi) = part.aabb();
            let inside = (0..3).all(|i| plo[i] >= lo[i] - 1e-3 && phi[i] <= hi[i] + 1e-3);
            assert!(inside, "{} part {k} spans {plo:?}-{phi:?}, outside {lo:?}-{hi:?}", m.id);
            sum += part.volume();
        }
        let filled = match &set.recipes[i].shape {
            Shape::Bowl(b) => b.filled_recess_volume(),
            _ => 0.0,
        };
        let ratio = (sum - filled) / m.mesh.volume();
        let (min, max) = match m.category {
            Category::Can | Category::Bottle => (0.99, 1.01),
            Category::Bowl | Category::Mug => (0.97, 1.08),
        };
        assert!(ratio >= min && ratio <= max, "{}: parts sum to {ratio} of the mesh volume", m.id);
        let s = &mut stats[m.category as usize];
        *s = (s.0.max(m.parts.len()), s.1.min(ratio), s.2.max(ratio));
    }
    for (c, s) in Category::ALL.iter().zip(stats) {
        eprintln!("{c}: at most {} parts, volume ratio {:.4}-{:.4}", s.0, s.1, s.2);
    }
    for (c, cap) in Category::ALL.iter().zip([20, 300, 10, 60]) {
        assert!(stats[*c as usize].0 <= cap, "{c}: {} parts, more than {cap}", stats[*c as usize].0);
    }
}

#[test]
fn mass_is_volume_times_density() {
    let (set, models) = default_set();
    for (recipe, model) in set.recipes.iter().zip(models) {
        let expected = model.mesh.volume() * recipe.density;
        assert!((model.mass - expected).abs() <= 1e-12 * expected, "{}: {} vs {expected}", model.id, model.mass);
        assert!(model.mass > 0.0);
    }
}

#[test]
fn the_same_seed_gives_the_same_objects_and_another_seed_others() {
    let params = ObjectSetParams::default();
    let (a, b) = (ObjectSet::generate(&params), ObjectSet::generate(&params));
    assert_eq!(a, b);
    let other = ObjectSet::generate(&ObjectSetParams { seed: 1, ..params.clone() });
    for i in (0..a.recipes.len()).step_by(37) {
        let (ma, mb) = (a.recipes[i].build().unwrap(), b.recipes[i].build().unwrap());
        assert_eq!(ma.mesh.content_hash(), mb.mesh.content_hash(), "{}", ma.id);
        assert_ne!(a.recipes[i], other.recipes[i], "{} is the same under seed 1", ma.id);
        assert_ne!(ma.mesh.content_hash(), other.recipes[i].build().unwrap().mesh.content_hash(), "{}", ma.id);
    }
}

#[test]
fn splits_are_disjoint_and_cover_every_category() {
    let (set, _) = default_set();
    let train: Vec<&str> = set.split(Split::Train).map(|r| r.id.as_str()).collect();
    let test: Vec<&str> = set.split(Split::Test).map(|r| r.id.as_str()).collect();
    assert_eq!(train.len() + test.len(), 546);
    assert!(train.iter().all(|id| !test.contains(id)));
    for c in Category::ALL {
        for split in [Split::Train, Split::Test] {
            assert!(set.split(split).any(|r| r.category() == c), "no {c} in {split:?}");
        }
    }
}
