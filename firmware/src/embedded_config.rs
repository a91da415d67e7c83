//! The controller configuration compiled into the image.
//!
//! `build.rs` reads the subject profile (`EXO_PROFILE`, default `profiles/default.toml`) with
//! the host's profile reader, checks it, and writes it as postcard bytes; they are decoded once
//! at boot. postcard keeps every `f32` as its IEEE bits, so this `Config` equals the host's bit
//! for bit (`cargo xtask qemu` compares the re-encoded bytes the image reports).

use exo_control::Config;

/// The postcard encoding of the profile, as produced by `build.rs`.
pub static CONFIG_BYTES: &[u8] = CONFIG;
const CONFIG: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/config.postcard"));

/// Decodes a profile: the compiled-in [`CONFIG_BYTES`] (already validated by `build.rs`) or
/// one uploaded over the link (processor-in-the-loop); `Controller::new` checks it again. One
/// call site, so the decoder is in the image once.
pub fn decode(bytes: &[u8]) -> Result<Config, postcard::Error> {
    postcard::from_bytes(bytes)
}
