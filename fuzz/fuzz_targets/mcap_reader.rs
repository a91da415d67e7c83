//! libFuzzer entry of the `mcap_reader` target (crates/fuzz/src/targets.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| exo_fuzz::targets::mcap_reader(data));
