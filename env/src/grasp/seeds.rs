//! Independent seeds for candidates and trials, derived from one run seed.

/// One SplitMix64 step: advance by the golden gamma, then scatter.
fn mix(z: u64) -> u64 {
    crate::seed::splitmix64(z.wrapping_add(0x9E37_79B9_7F4A_7C15))
}

/// The seed of stream `stream`, element `index`, of a run seeded with `seed`.
pub(crate) fn derive_seed(seed: u64, stream: u64, index: u64) -> u64 {
    mix(mix(mix(seed) ^ stream) ^ index)
}

/// The planner-noise seed of trial `trial` of candidate `candidate`.
pub fn trial_seed(seed: u64, candidate: usize, trial: usize) -> u64 {
    derive_seed(derive_seed(seed, 0x7472_6961_6c73, candidate as u64), 0, trial as u64)
}

/// The stream that draws candidate `candidate`.
pub(crate) fn candidate_seed(seed: u64, candidate: usize) -> u64 {
    derive_seed(seed, 0x6361_6e64, candidate as u64)
}
