//! libFuzzer entry of the `profile_toml` target (crates/fuzz/src/targets.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| exo_fuzz::targets::profile_toml(data));
