use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::sample::{SceneParams, arrange};
use super::{Scene, SceneError, SceneSource};

/// The paper's rearranged setting: the same objects as `scene`, at newly sampled poses,
/// settled again. The new scene's id is `{id}_rearranged`.
pub fn rearrange_scene(scene: &Scene, seed: u64, params: &SceneParams) -> Result<Scene, SceneError> {
    let models = scene.objects.iter().map(|o| o.model.clone()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let source = SceneSource::Rearranged { scene: scene.id.clone() };
    let mut params = params.clone();
    params.table = scene.table.clone();
    arrange(&format!("{}_rearranged", scene.id), source, models, &mut rng, seed, &params)
}
