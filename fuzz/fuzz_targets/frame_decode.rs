//! libFuzzer entry of the `frame_decode` target (crates/fuzz/src/targets.rs).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| exo_fuzz::targets::frame_decode(data));
