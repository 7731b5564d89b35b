use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use super::{ObjectError, ObjectModel, ObjectRecipe};

/// Builds each recipe at most once per process and shares the result.
///
/// Scene sampling touches a handful of objects per scene; building only those, once, is what
/// makes "store the recipe, not the mesh" cheap.
#[derive(Default)]
pub struct ModelCache {
    models: Mutex<HashMap<String, Arc<ObjectModel>>>,
    stable: Mutex<HashMap<String, bool>>,
}

impl ModelCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The built model of `recipe`, building it on first use.
    pub fn get(&self, recipe: &ObjectRecipe) -> Result<Arc<ObjectModel>, ObjectError> {
        if let Some(m) = self.models.lock().expect("cache lock").get(&recipe.id) {
            return Ok(m.clone());
        }
        // Build outside the lock so that parallel scenes build different objects at once.
        let model = Arc::new(recipe.build()?);
        Ok(self.models.lock().expect("cache lock").entry(recipe.id.clone()).or_insert(model).clone())
    }

    /// Whether object `id` passed the test `check` (run once per id and remembered).
    pub fn stable(&self, id: &str, check: impl FnOnce() -> bool) -> bool {
        if let Some(&s) = self.stable.lock().expect("cache lock").get(id) {
            return s;
        }
        let s = check();
        *self.stable.lock().expect("cache lock").entry(id.to_string()).or_insert(s)
    }
}
