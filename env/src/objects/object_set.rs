use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Category, ObjectError, ObjectModel, ObjectRecipe, Shape};

/// Which half of the object set: objects of the two splits never overlap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Objects for training scenes (ConvONet training, the 80 train scenes).
    Train,
    /// Objects for the test scenes (the 30 evaluation scenes).
    Test,
}

impl std::str::FromStr for Split {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "train" => Ok(Split::Train),
            "test" => Ok(Split::Test),
            other => Err(format!("split: unknown value {other:?} (expected train or test)")),
        }
    }
}

/// How to draw an object set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSetParams {
    /// Seed of the whole set (default 0).
    pub seed: u64,
    /// Instances per category, in the order bottle, bowl, can, mug (default 546 in all, the paper's number).
    pub counts: [usize; 4],
    /// Fraction of each category held out as test objects (default 0.2, range 0-1).
    pub test_fraction: f64,
}

impl Default for ObjectSetParams {
    fn default() -> Self {
        ObjectSetParams { seed: 0, counts: [150, 120, 126, 150], test_fraction: 0.2 }
    }
}

/// A set of object recipes, each assigned to one split.
///
/// # Example
/// ```
/// # use r2s2r_env::prelude::*;
/// let set = ObjectSet::generate(&ObjectSetParams::default());
/// assert_eq!(set.recipes.len(), 546);
/// let can = set.split(Split::Test).find(|r| r.category() == Category::Can).unwrap();
/// assert!(can.build().unwrap().mesh.topology().is_watertight());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSet {
    /// The parameters the set was drawn with.
    pub params: ObjectSetParams,
    /// Every recipe, grouped by category.
    pub recipes: Vec<ObjectRecipe>,
    /// The split of each recipe, parallel to `recipes`.
    pub splits: Vec<Split>,
}

impl ObjectSet {
    /// Draws the recipes. Each recipe has its own random stream derived from the set seed,
    /// the category and the index, so one recipe never depends on how many others there are.
    pub fn generate(params: &ObjectSetParams) -> ObjectSet {
        let mut recipes = Vec::new();
        let mut splits = Vec::new();
        for (ci, (&category, &count)) in Category::ALL.iter().zip(&params.counts).enumerate() {
            let n_test = (count as f64 * params.test_fraction.clamp(0.0, 1.0)).round() as usize;
            for i in 0..count {
                let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
                rng.set_stream(((ci as u64) << 32) | i as u64);
                let shape = Shape::sample(category, &mut rng);
                let (lo, hi) = density_range(category);
                let density = rng.random_range(lo..hi);
                let friction = rng.random_range(0.5..1.0);
                recipes.push(ObjectRecipe { id: format!("{category}_{i:04}"), shape, density, friction });
                // The last `n_test` of each category are test objects.
                splits.push(if i >= count - n_test { Split::Test } else { Split::Train });
            }
        }
        ObjectSet { params: params.clone(), recipes, splits }
    }

    /// The recipes of one split.
    pub fn split(&self, split: Split) -> impl Iterator<Item = &ObjectRecipe> {
        self.recipes.iter().zip(&self.splits).filter(move |(_, s)| **s == split).map(|(r, _)| r)
    }

    /// Looks a recipe up by id.
    pub fn get(&self, id: &str) -> Option<&ObjectRecipe> {
        self.recipes.iter().find(|r| r.id == id)
    }

    /// Builds every object in parallel.
    pub fn build_all(&self) -> Result<Vec<ObjectModel>, ObjectError> {
        self.recipes.par_iter().map(|r| r.build()).collect()
    }
}

/// Effective density of each category's closed solid, kg/m³. Bowls and mugs are ceramic;
/// cans and bottles are thin shells around partly filled volumes, so their solid's density is
/// that of the contents (a full 33 cl can weighs about 350 g).
fn density_range(category: Category) -> (f64, f64) {
    match category {
        Category::Bottle => (300.0, 900.0),
        Category::Bowl => (1800.0, 2500.0),
        Category::Can => (500.0, 1100.0),
        Category::Mug => (1800.0, 2500.0),
    }
}
