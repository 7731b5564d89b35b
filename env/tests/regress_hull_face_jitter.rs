//! Regression: in rapier 0.36 / parry 0.31 a convex hull resting on a face of more than four
//! vertices rocks and walks: parry builds the face's contact patch from its first four
//! vertices only, so a 40-sided can is held up on one side. A can placed exactly touching the
//! table also got a wrong first contact normal and was driven 2 cm into the table. Object
//! pieces therefore go through `resting_hull` (quadrilateral faces) and are placed 1 mm up.

use r2s2r_env::sim::resting_hull;
use rapier3d::prelude::*;

/// Final angular speed (rad/s), tilt (rad) and sideways drift (m) after 1.25 s on the table.
fn rest(col: ColliderBuilder) -> (f32, f32, f32) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = 1.0 / 240.0;
    world.integration_parameters.contact_softness.natural_frequency = 120.0;
    let t = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.025)));
    world.insert_collider(ColliderBuilder::cuboid(0.4, 0.4, 0.025), Some(t));
    let b = world.insert_body(RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, 0.001)));
    world.insert_collider(col.mass(0.44).friction(0.8), Some(b));
    for _ in 0..300 {
        world.step();
    }
    let body = &world.bodies[b];
    let tilt = (body.rotation() * Vector::Z).z.clamp(-1.0, 1.0).acos();
    (body.angvel().length(), tilt, body.translation().truncate().length())
}

fn can(n: usize, phase: f32) -> Vec<Vector> {
    (0..n)
        .flat_map(|j| {
            let a = phase + std::f32::consts::TAU * j as f32 / n as f32;
            let (x, y) = (0.049 * a.cos(), 0.049 * a.sin());
            [Vector::new(x, y, 0.0), Vector::new(x, y, 0.103)]
        })
        .collect()
}

#[test]
fn round_cans_come_to_rest_upright_where_they_stand() {
    for n in [5usize, 10, 12, 14, 20, 40, 64] {
        for phase in [0.0, 0.1] {
            let (w, tilt, drift) = rest(ColliderBuilder::new(resting_hull(&can(n, phase)).unwrap()));
            assert!(
                w < 0.01 && tilt < 0.03 && drift < 0.002,
                "{n}-gon (phase {phase}): spin {w} rad/s, tilt {tilt} rad, drift {drift} m"
            );
        }
    }
}
