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

/// Decodes the compiled-in configuration (already validated by `build.rs`; checked again by
/// `Controller::new`).
pub fn load() -> Result<Config, postcard::Error> {
    postcard::from_bytes(CONFIG_BYTES)
}
