//! Contact manifolds between a compound and a convex shape, with the compound's pieces found
//! near the shape in the shape's own frame.
//!
//! parry finds them by the convex shape's bounding box in the compound's frame. For a 1 m table
//! and a mug tilted by 10° in the fingers that box is 9 cm tall, so every piece of a held mug or
//! bowl got a contact-less manifold with the table at every step: half of a trial's time in a
//! cluttered scene. Testing each candidate piece's box in the table's frame as well keeps only
//! the pieces that can touch it; the manifolds themselves are parry's.

use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::partitioning::BvhNode;
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, DefaultQueryDispatcher, NonlinearRigidMotion,
    PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit, ShapeCastOptions, Unsupported,
};
use rapier3d::parry::query::{ShapeDistance, ShapeIntersection};
use rapier3d::parry::shape::{CompositeShape, Shape, ShapeType};
use rapier3d::prelude::{Pose, Real, Vector};

/// Handles compound–convex contact manifolds and declines everything else, for use in front of
/// parry's default dispatcher in a [`QueryDispatcherChain`](rapier3d::parry::query::QueryDispatcherChain).
#[derive(Clone, Copy, Debug, Default)]
pub struct PieceDispatcher;

impl QueryDispatcher for PieceDispatcher {
    fn intersection_test(&self, _: &Pose, _: &dyn Shape, _: &dyn Shape) -> Result<ShapeIntersection, Unsupported> {
        Err(Unsupported)
    }

    fn distance(&self, _: &Pose, _: &dyn Shape, _: &dyn Shape) -> Result<ShapeDistance, Unsupported> {
        Err(Unsupported)
    }

    fn contact(&self, _: &Pose, _: &dyn Shape, _: &dyn Shape, _: Real) -> Result<Option<Contact>, Unsupported> {
        Err(Unsupported)
    }

    fn closest_points(&self, _: &Pose, _: &dyn Shape, _: &dyn Shape, _: Real) -> Result<ClosestPoints, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes(
        &self,
        _: &Pose,
        _: Vector,
        _: &dyn Shape,
        _: &dyn Shape,
        _: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }

    fn cast_shapes_nonlinear(
        &self,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: &NonlinearRigidMotion,
        _: &dyn Shape,
        _: Real,
        _: Real,
        _: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        Err(Unsupported)
    }
}

impl<M, C> PersistentQueryDispatcher<M, C> for PieceDispatcher
where
    M: Default + Clone + Send + Sync,
    C: Default + Copy + Send + Sync,
{
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold<M, C>>,
        _workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        match (compound(g1), compound(g2)) {
            (Some(c), None) if g2.is_convex() => compound_convex(pos12, c, g2, prediction, manifolds, false),
            (None, Some(c)) if g1.is_convex() => compound_convex(&pos12.inverse(), c, g1, prediction, manifolds, true),
            _ => return Err(Unsupported),
        }
        Ok(())
    }

    fn contact_manifold_convex_convex(
        &self,
        _: &Pose,
        _: &dyn Shape,
        _: &dyn Shape,
        _: Option<&dyn rapier3d::parry::query::details::NormalConstraints>,
        _: Option<&dyn rapier3d::parry::query::details::NormalConstraints>,
        _: Real,
        _: &mut ContactManifold<M, C>,
    ) -> Result<(), Unsupported> {
        Err(Unsupported)
    }
}

/// `g` as a composite shape if it is a compound of convex pieces (meshes keep parry's path).
fn compound(g: &dyn Shape) -> Option<&(dyn CompositeShape + Sync)> {
    if g.shape_type() == ShapeType::Compound { g.as_composite_shape() } else { None }
}

/// The manifolds between `compound` and `convex` (posed at `pos_cc` in the compound's frame),
/// one per piece that can touch it, in the compound's tree order. A piece keeps its manifold
/// from the last call, so contacts stay warm-started. `flipped`: the pair is (convex, compound).
fn compound_convex<M, C>(
    pos_cc: &Pose,
    compound: &dyn CompositeShape,
    convex: &dyn Shape,
    prediction: Real,
    manifolds: &mut Vec<ContactManifold<M, C>>,
    flipped: bool,
) where
    M: Default + Clone + Send + Sync,
    C: Default + Copy + Send + Sync,
{
    let to_convex = pos_cc.inverse();
    let near = convex.compute_aabb(pos_cc).loosened(prediction);
    let own = convex.compute_local_aabb().loosened(prediction);
    let mut old = std::mem::take(manifolds);
    // A tree node's box carried into the convex frame holds the boxes of all the pieces below
    // it there, so the test in both frames prunes whole subtrees: a bowl's rim and walls, far
    // above the table in the table's frame, though the table's box covers the whole bowl in
    // the bowl's.
    let in_both = |n: &BvhNode| n.aabb().intersects(&near) && n.aabb().transform_by(&to_convex).intersects(&own);
    for leaf in compound.bvh().leaves(in_both) {
        compound.map_part_at(leaf, &mut |part_pose, part, constraints| {
            let part_in_convex = part_pose.map_or(to_convex, |p| to_convex * *p);
            if !part.compute_aabb(&part_in_convex).intersects(&own) {
                return;
            }
            let kept = old.iter().position(|m| if flipped { m.subshape2 == leaf } else { m.subshape1 == leaf });
            let mut m = match kept {
                Some(i) => old.swap_remove(i),
                None if flipped => {
                    let mut m = ContactManifold::with_data(0, leaf, M::default());
                    m.set_subshape_pos2(part_pose.copied());
                    m
                }
                None => {
                    let mut m = ContactManifold::with_data(leaf, 0, M::default());
                    m.set_subshape_pos1(part_pose.copied());
                    m
                }
            };
            // Both calls are parry's own for the pair's two convex shapes, in the pair's order.
            let _ = if flipped {
                DefaultQueryDispatcher.contact_manifold_convex_convex(
                    &part_in_convex,
                    convex,
                    part,
                    None,
                    constraints,
                    prediction,
                    &mut m,
                )
            } else {
                DefaultQueryDispatcher.contact_manifold_convex_convex(
                    &part_in_convex.inverse(),
                    part,
                    convex,
                    constraints,
                    None,
                    prediction,
                    &mut m,
                )
            };
            manifolds.push(m);
        });
    }
}

#[cfg(test)]
mod test {
    use rapier3d::parry::query::{DefaultQueryDispatcher, PersistentQueryDispatcher, QueryDispatcher};
    use rapier3d::prelude::*;

    use super::PieceDispatcher;

    /// A stack of ten 1 cm cubes, the lowest resting on a 1 m slab, all tilted by 10°.
    fn stack_on_slab() -> (Pose, SharedShape, SharedShape) {
        let cubes = (0..10)
            .map(|k| {
                (
                    Pose::from_translation(Vector::new(0.0, 0.0, 0.005 + 0.01 * k as f32)),
                    SharedShape::cuboid(0.005, 0.005, 0.005),
                )
            })
            .collect();
        let stack = SharedShape::compound(cubes);
        let slab = SharedShape::cuboid(0.5, 0.5, 0.025);
        // The slab in the stack's frame: the stack stands tilted on the slab's top face.
        let tilt = Pose::from_rotation(Rotation::from_axis_angle(Vector::X, 10f32.to_radians()));
        let slab_in_stack = tilt.inverse() * Pose::from_translation(Vector::new(0.0, 0.0, -0.025 - 0.0005));
        (slab_in_stack, stack, slab)
    }

    fn manifolds(
        d: &dyn PersistentQueryDispatcher<(), ()>,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
    ) -> Vec<(u32, u32, usize)> {
        let (mut m, mut ws) = (Vec::new(), None);
        d.contact_manifolds(pos12, g1, g2, 0.003, &mut m, &mut ws).unwrap();
        m.iter().map(|m| (m.subshape1, m.subshape2, m.points.len())).collect()
    }

    #[test]
    fn a_tilted_compound_gets_manifolds_only_for_pieces_near_the_slab() {
        let (pos, stack, slab) = stack_on_slab();
        let ours = PieceDispatcher.chain(DefaultQueryDispatcher);
        let parry = manifolds(&DefaultQueryDispatcher, &pos, stack.as_ref(), slab.as_ref());
        let mine = manifolds(&ours, &pos, stack.as_ref(), slab.as_ref());
        // parry's box test: the slab's box reaches 8.7 cm up the tilted stack.
        assert!(parry.len() >= 8, "{parry:?}");
        assert!(mine.len() <= 2, "{mine:?}");
        // The manifolds that have contacts are the same ones, with the same points.
        let touching = |v: &[(u32, u32, usize)]| v.iter().filter(|m| m.2 > 0).copied().collect::<Vec<_>>();
        assert_eq!(touching(&mine), touching(&parry));
        assert!(!touching(&mine).is_empty());
        // The flipped pair gives the flipped manifolds.
        let flipped = manifolds(&ours, &pos.inverse(), slab.as_ref(), stack.as_ref());
        let flipped_parry = manifolds(&DefaultQueryDispatcher, &pos.inverse(), slab.as_ref(), stack.as_ref());
        assert_eq!(touching(&flipped), touching(&flipped_parry));
        assert_eq!(touching(&flipped), touching(&mine).iter().map(|&(a, b, n)| (b, a, n)).collect::<Vec<_>>());
    }
}
