//! Everything a labelling run's result depends on, in one serializable record.

use serde::{Deserialize, Serialize};

use super::{CandidateParams, GraspError, LabelParams};
use crate::math::Real;
use crate::sensing::{KinectParams, NoiseModel, ObserveParams, TsdfParams};
use crate::sim::GraspConfig;

/// One labelling run: how many candidates, how they are drawn and labelled, how trials run,
/// and how the networks' training inputs are rendered from the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabelConfig {
    /// Candidate slots to fill (default 1000, range 1-1000000).
    pub candidates: usize,
    /// Candidate sampling.
    pub sampling: CandidateParams,
    /// Trials per candidate and the threshold.
    pub labels: LabelParams,
    /// The grasp trial, planner noise included.
    pub trial: GraspConfig,
    /// The camera rig and sensor noise of the training inputs; use the real observation's
    /// (default: the observe default rig of 6 cameras, SimKinect noise).
    pub observe: ObserveParams,
    /// The scene-level TSDF (default VGN's 40³ over 30 cm).
    pub tsdf: TsdfParams,
    /// Edge of the per-object TSDF cubes, centred on each object's bounding box, m (default 0.3).
    pub object_tsdf_size: Real,
    /// Voxels per edge of the per-object cubes (default 40; 0 skips them).
    pub object_tsdf_resolution: usize,
    /// Points kept of the fused cloud for Contact-GraspNet (default 20000; 0 keeps all).
    pub cloud_points: usize,
    /// Candidates per saved chunk of a resumable run (default 50, range 1-100000).
    pub chunk: usize,
}

impl Default for LabelConfig {
    fn default() -> Self {
        LabelConfig {
            candidates: 1000,
            sampling: CandidateParams::default(),
            labels: LabelParams::default(),
            trial: GraspConfig::default(),
            observe: ObserveParams { noise: NoiseModel::Kinect(KinectParams::default()), ..ObserveParams::default() },
            tsdf: TsdfParams::default(),
            object_tsdf_size: 0.3,
            object_tsdf_resolution: 40,
            cloud_points: 20_000,
            chunk: 50,
        }
    }
}

impl LabelConfig {
    /// Checks every knob against its documented range.
    pub fn validate(&self) -> Result<(), GraspError> {
        if !(1..=1_000_000).contains(&self.candidates) {
            return Err(GraspError::parameter("candidates", self.candidates, "must be in 1-1000000"));
        }
        if !(1..=100_000).contains(&self.chunk) {
            return Err(GraspError::parameter("chunk", self.chunk, "must be in 1-100000"));
        }
        if !(self.object_tsdf_size.is_finite() && self.object_tsdf_size > 0.0) {
            return Err(GraspError::parameter("object_tsdf_size", self.object_tsdf_size, "must be > 0"));
        }
        if self.object_tsdf_resolution > 1024 {
            return Err(GraspError::parameter(
                "object_tsdf_resolution",
                self.object_tsdf_resolution,
                "must be in 0-1024",
            ));
        }
        self.sampling.validate()?;
        self.labels.validate()?;
        self.trial.validate()?;
        // The training inputs are rendered after the last trial; their settings are checked
        // now, so that a bad one fails before the trials instead of leaving a `.partial` behind.
        self.observe.validate()?;
        self.tsdf.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn regress_training_input_settings_are_checked_before_any_trial() {
        // These were checked only when the inputs were rendered, after every trial had run,
        // leaving a `.partial` folder behind.
        let mut bad = Vec::new();
        let mut c = LabelConfig::default();
        c.observe.level = 20.0;
        bad.push(("noise.level", c));
        let mut c = LabelConfig::default();
        c.tsdf.size = -1.0;
        bad.push(("tsdf.size", c));
        let mut c = LabelConfig::default();
        c.observe.intrinsics.width = 0;
        bad.push(("width", c));
        let mut c = LabelConfig::default();
        c.object_tsdf_resolution = 5000;
        bad.push(("object_tsdf_resolution", c));
        if let NoiseModel::Kinect(p) = &mut bad[0].1.observe.noise {
            p.focal_length = f64::NAN;
            bad.push((
                "kinect.focal_length",
                LabelConfig {
                    observe: ObserveParams { level: 1.0, ..bad[0].1.observe.clone() },
                    ..LabelConfig::default()
                },
            ));
        }
        for (field, c) in &bad {
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
        LabelConfig::default().validate().unwrap();
    }
}
