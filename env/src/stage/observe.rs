//! The observe stage: a scene file in, an observation `.npz` out.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::StageError;
use crate::scene::load_scene;
use crate::sensing::{ObserveParams, observe_scene};

/// What `observe` wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserveReport {
    /// The `.npz` written.
    pub out: String,
    /// The observed scene's id.
    pub scene: String,
    /// Number of views.
    pub views: usize,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Per view, the pixels with a depth measurement.
    pub valid_pixels: Vec<usize>,
}

/// Observes the scene file `scene` with `params` and writes the observation to `out`
/// atomically. The same seed gives the same bytes.
pub fn observe_file(scene: &Path, out: &Path, params: &ObserveParams) -> Result<ObserveReport, StageError> {
    crate::io::refuse_inputs(out, &[scene])?;
    let s = load_scene(scene)?;
    let obs = observe_scene(&s, params)?;
    obs.write_npz(out)?;
    let c = &obs.cameras[0].intrinsics;
    Ok(ObserveReport {
        out: out.display().to_string(),
        scene: s.id,
        views: obs.views(),
        width: c.width,
        height: c.height,
        valid_pixels: obs.depth.iter().map(|d| d.iter().filter(|z| **z > 0.0).count()).collect(),
    })
}
