//! The object set: procedural bottles, bowls, cans and mugs, and imported meshes.
//!
//! An object is stored as its recipe ([`ObjectRecipe`]: category, shape parameters, density,
//! friction) and built on demand into an [`ObjectModel`]: a watertight mesh in the canonical
//! frame (z up, resting on z = 0, centred in x and y) plus its exact convex decomposition.

pub use self::category::Category;
pub use self::error::ObjectError;
pub use self::import::{ImportParams, ImportReport, UpAxis, import_object};
pub use self::model::ObjectModel;
pub use self::model_cache::ModelCache;
pub use self::object_file::{MAX_OBJECT_FILE_BYTES, OBJECT_FORMAT, load_object, save_object};
pub use self::object_set::{ObjectSet, ObjectSetParams, Split};
pub use self::recipe::{ObjectRecipe, Shape};
pub use self::shapes::{BottleShape, BowlShape, CanShape, MugShape};

mod category;
mod error;
mod import;
mod model;
mod model_cache;
mod object_file;
mod object_set;
mod recipe;
mod revolve;
mod shapes;
mod tube;
