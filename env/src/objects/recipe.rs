use rand::Rng;
use serde::{Deserialize, Serialize};

use super::shapes::Build;
use super::{BottleShape, BowlShape, CanShape, Category, MugShape, ObjectError, ObjectModel};
use crate::math::Real;

/// The parameters of one procedural shape, tagged by category.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "category", rename_all = "lowercase")]
pub enum Shape {
    /// A bottle.
    Bottle(BottleShape),
    /// A bowl.
    Bowl(BowlShape),
    /// A can.
    Can(CanShape),
    /// A mug.
    Mug(MugShape),
}

impl Shape {
    /// Samples a shape of `category` from the ranges of real household objects.
    pub fn sample(category: Category, rng: &mut impl Rng) -> Shape {
        match category {
            Category::Bottle => Shape::Bottle(BottleShape::sample(rng)),
            Category::Bowl => Shape::Bowl(BowlShape::sample(rng)),
            Category::Can => Shape::Can(CanShape::sample(rng)),
            Category::Mug => Shape::Mug(MugShape::sample(rng)),
        }
    }

    /// The category of this shape.
    pub fn category(&self) -> Category {
        match self {
            Shape::Bottle(_) => Category::Bottle,
            Shape::Bowl(_) => Category::Bowl,
            Shape::Can(_) => Category::Can,
            Shape::Mug(_) => Category::Mug,
        }
    }

    fn builder(&self) -> &dyn Build {
        match self {
            Shape::Bottle(s) => s,
            Shape::Bowl(s) => s,
            Shape::Can(s) => s,
            Shape::Mug(s) => s,
        }
    }
}

/// How to make one object: its shape and its material. Stored instead of the mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecipe {
    /// Unique id within the set, `{category}_{index:04}`.
    pub id: String,
    /// The shape and its parameters.
    pub shape: Shape,
    /// Density of the solid, kg/m³ (range 100-3000).
    pub density: Real,
    /// Coulomb friction coefficient (range 0.2-1.5).
    pub friction: Real,
}

impl ObjectRecipe {
    /// The category of the object.
    pub fn category(&self) -> Category {
        self.shape.category()
    }

    /// Builds the mesh and convex pieces, and checks that the mesh bounds a solid.
    pub fn build(&self) -> Result<ObjectModel, ObjectError> {
        let bad = |field: &str, value: Real, reason: &str| ObjectError::BadParameter {
            id: self.id.clone(),
            field: field.into(),
            value,
            reason: reason.into(),
        };
        if !(100.0..=3000.0).contains(&self.density) {
            return Err(bad("density", self.density, "is outside 100-3000 kg/m³"));
        }
        if !(0.2..=1.5).contains(&self.friction) {
            return Err(bad("friction", self.friction, "is outside 0.2-1.5"));
        }
        let (mesh, parts) = self.shape.builder().build();
        let topo = mesh.topology();
        if !topo.is_watertight() {
            return Err(ObjectError::NotWatertight { id: self.id.clone(), reason: format!("{topo:?}") });
        }
        let mass = mesh.volume() * self.density;
        Ok(ObjectModel { id: self.id.clone(), category: self.category(), mesh, parts, mass, friction: self.friction })
    }
}
