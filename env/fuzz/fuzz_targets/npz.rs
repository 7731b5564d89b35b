//! Fuzzes the observation `.npz` reader (zip directory, npy headers, array shapes).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = r2s2r_env::sensing::Observation::from_npz_bytes(std::path::Path::new("fuzz.npz"), data);
});
