//! Seed mixing shared by every stage that derives child seeds from a run seed.

/// SplitMix64's output function: a bijection on u64 that scatters nearby inputs, so seeds
/// `s`, `s + 1`, ... give unrelated streams. Callers fold their (seed, index) pair into `z`.
pub fn splitmix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
