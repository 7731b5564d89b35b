//! Labels from repeated noisy trials: a candidate is positive when its mean success over K
//! trials reaches the threshold (the paper's 0.7; one trial is its ablation).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Candidate, GraspError, trial_seed};
use crate::math::Real;
use crate::sim::{FailureReason, GraspWorld, Outcome};

/// Trial outcome names by code, as stored in label files: 0 is success, then the failure
/// reasons in [`FailureReason`] order.
pub const REASON_NAMES: [&str; 6] =
    ["success", "collision_on_approach", "planning_failure", "empty", "slip", "neighbour_disturbed"];

/// The code of a trial outcome in [`REASON_NAMES`].
pub fn reason_code(outcome: &Outcome) -> u8 {
    match outcome.failure_reason {
        None if outcome.is_success => 0,
        Some(FailureReason::CollisionOnApproach) => 1,
        Some(FailureReason::PlanningFailure) => 2,
        None | Some(FailureReason::Empty) => 3,
        Some(FailureReason::Slip) => 4,
        Some(FailureReason::NeighbourDisturbed) => 5,
    }
}

/// How candidates are labelled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabelParams {
    /// Noisy trials per candidate, K (default 5, range 1-1000). 1 is the one-trial ablation.
    pub trials: usize,
    /// A candidate is positive when its mean success is at least this (default 0.7, range 0-1).
    pub threshold: Real,
}

impl Default for LabelParams {
    fn default() -> Self {
        LabelParams { trials: 5, threshold: 0.7 }
    }
}

impl LabelParams {
    /// Checks both knobs.
    pub fn validate(&self) -> Result<(), GraspError> {
        if !(1..=1000).contains(&self.trials) {
            return Err(GraspError::parameter("trials", self.trials, "must be in 1-1000"));
        }
        if !(self.threshold.is_finite() && (0.0..=1.0).contains(&self.threshold)) {
            return Err(GraspError::parameter("threshold", self.threshold, "must be in 0-1"));
        }
        Ok(())
    }

    /// The label of a candidate with `successes` of `trials` trials: mean ≥ threshold, decided in
    /// integers so that 7 of 10 meets 0.7 exactly.
    pub fn is_positive(&self, successes: usize) -> bool {
        successes as Real + 1e-9 >= self.threshold * self.trials as Real
    }
}

/// Every trial of every candidate, and the labels they give.
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    /// The labelling knobs.
    pub params: LabelParams,
    /// Per candidate and trial (row-major, N × K): the [`REASON_NAMES`] code, 0 = success.
    pub reasons: Vec<u8>,
    /// Per candidate: successes / K.
    pub mean_success: Vec<f32>,
    /// Per candidate: 1 when positive.
    pub labels: Vec<u8>,
}

impl Labels {
    /// Labels from the trials' reason codes (N × K, row-major).
    pub fn from_reasons(params: &LabelParams, reasons: Vec<u8>) -> Labels {
        let k = params.trials;
        let (mut mean_success, mut labels) = (Vec::new(), Vec::new());
        for row in reasons.chunks(k) {
            let s = row.iter().filter(|&&r| r == 0).count();
            mean_success.push(s as f32 / k as f32);
            labels.push(params.is_positive(s) as u8);
        }
        Labels { params: params.clone(), reasons, mean_success, labels }
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Per candidate and trial: 1 for a success.
    pub fn trial_success(&self) -> Vec<u8> {
        self.reasons.iter().map(|&r| (r == 0) as u8).collect()
    }
}

/// Runs the K trials of candidates `first..first + candidates.len()` (their indices in the
/// run, which seed the trials) in parallel, and returns their reason codes, N × K row-major.
pub fn label_candidates(
    world: &GraspWorld,
    candidates: &[Candidate],
    first: usize,
    params: &LabelParams,
    seed: u64,
) -> Result<Vec<u8>, GraspError> {
    params.validate()?;
    let k = params.trials;
    (0..candidates.len() * k)
        .into_par_iter()
        .map(|t| {
            let (i, trial) = (t / k, t % k);
            let c = &candidates[i];
            let outcome = world.run(&c.grasp(), c.object, trial_seed(seed, first + i, trial))?;
            Ok(reason_code(&outcome))
        })
        .collect()
}
