use std::path::Path;
use std::time::Instant;

use r2s2r_env::scene::{Scene, load_scene};
use r2s2r_env::sim::{SceneWorld, WorldParams};

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let full = load_scene(&root.join("scenes/default/test_0000.json")).unwrap();
    for (i, o) in full.objects.iter().enumerate() {
        let mut s: Scene = full.clone();
        s.objects = vec![o.clone()];
        let mut w = SceneWorld::build(&s, &WorldParams::default()).unwrap();
        let t = Instant::now();
        for _ in 0..240 {
            w.world.step();
        }
        let on_table = t.elapsed().as_secs_f64() * 1e3 / 240.0;
        let b = w.bodies[0];
        let mut p = *w.world.bodies[b].position();
        p.translation.z += 2.0;
        w.world.bodies[b].set_position(p, true);
        let t = Instant::now();
        w.world.step();
        let first = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        for _ in 0..60 {
            w.world.step();
        }
        let air = t.elapsed().as_secs_f64() * 1e3 / 60.0;
        print!("first {first:.3} ms; ");
        println!(
            "{i} {} parts {} on-table {:.3} ms/step, falling {:.3} ms/step",
            o.model.id,
            o.model.parts.len(),
            on_table,
            air
        );
    }
}
