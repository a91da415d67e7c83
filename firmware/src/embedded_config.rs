//! The controller configuration compiled into the image.
//!
//! `build.rs` reads the subject profile (`EXO_PROFILE`, default `profiles/default.toml`) with
//! the host's profile reader, checks it, and writes it twice: as a Rust constant ([`CONFIG`],
//! every `f32` by its IEEE bits, so it equals the host's value bit for bit) and as postcard bytes
//! ([`CONFIG_BYTES`], what the board reports to the host: `cargo xtask qemu` compares the bytes
//! the image re-encodes from [`CONFIG`] with the host's, and `exo record` stores them). Nothing is
//! decoded at boot: the constant is in flash, so neither postcard's decoder nor its nested
//! frames are in the image or on the boot stack. Only a profile uploaded over the link
//! (processor-in-the-loop, QEMU) is decoded, by `decode`.

/// The profile as a constant expression; the config types are in scope for `build.rs`'s
/// unqualified names.
mod literal {
    #[allow(unused_imports)]
    use exo_control::compensation::*;
    #[allow(unused_imports)]
    use exo_control::config::*;
    #[allow(unused_imports)]
    use exo_control::frames::SensorLimits;
    #[allow(unused_imports)]
    use exo_control::gait::*;

    pub static CONFIG: Config = include!(concat!(env!("OUT_DIR"), "/config.rs"));
}

pub use literal::CONFIG;

/// The postcard encoding of the profile, as produced by `build.rs`.
pub static CONFIG_BYTES: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/config.postcard"));

/// Decodes a profile uploaded over the link (processor-in-the-loop); `Controller::new` checks it.
#[cfg(feature = "board-qemu")]
pub fn decode(bytes: &[u8]) -> Result<exo_control::Config, postcard::Error> {
    postcard::from_bytes(bytes)
}
