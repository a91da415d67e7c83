//! libFuzzer entry of the `identify_csv` target (crates/fuzz/src/targets.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| exo_fuzz::targets::identify_csv(data));
