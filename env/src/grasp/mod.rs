//! Grasp candidates and their labels, on any scene (ground truth or replica alike): antipodal
//! and VGN-style sampling on the objects' surfaces with a collision pre-filter, K noisy trials
//! per candidate, the paper's mean-success threshold, and one label dataset per scene.
//!
//! Trial `k` of candidate `i` is seeded by [`trial_seed`]`(seed, i, k)`, and candidate `i` is
//! drawn from its own stream, so results depend on neither the thread count nor the order in
//! which work is done: an interrupted run that resumes gives the same bytes.

pub use self::candidate::{Candidate, SamplerKind};
pub use self::config::LabelConfig;
pub use self::dataset::{LABELS_FORMAT_VERSION, LabelDataset, TrainingInputs};
pub use self::error::GraspError;
pub use self::label::{LabelParams, Labels, REASON_NAMES, label_candidates, reason_code};
pub use self::resume::RunControl;
pub use self::run::{ChunkTask, LabelRun, Progress, decode_candidates, encode_candidates, label_scene};
pub use self::sample::{CandidateParams, sample_candidates};
pub use self::seeds::trial_seed;
pub use self::surface::{ObjectSurfaces, SurfacePoint};

mod candidate;
mod config;
mod dataset;
mod error;
mod label;
mod resume;
mod run;
mod sample;
mod seeds;
mod surface;
