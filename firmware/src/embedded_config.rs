//! The controller configuration compiled into the image.
//!
//! `build.rs` reads the subject profile (`EXO_PROFILE`, default `profiles/default.toml`) with
//! the host's profile reader, checks it, and writes it twice: as a Rust constant ([`CONFIG`],
//! every `f32` by its IEEE bits, so it equals the host's value bit for bit) and as postcard bytes
//! ([`CONFIG_BYTES`], what the board reports to the host: `cargo xtask qemu` compares the bytes
//! the image re-encodes from [`CONFIG`] with the host's, and `exo record` stores them). Nothing is
//! decoded at boot: the constant is in flash, so neither postcard's decoder nor its nested
//! frames are in the image or on the boot stack. Only a profile uploaded over the link
//! (processor-in-the-loop, QEMU) is decoded, by [`decode_uploaded`].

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

/// Decodes a profile uploaded over the link (processor-in-the-loop) into a static, so the
/// decoded copy is not on the boot stack; `Controller::new` checks it. `None` if the bytes are not
/// a `Config`, or on a second call.
#[cfg(feature = "board-qemu")]
#[inline(never)] // its frames (postcard's visitors) only on the stack when a profile is uploaded
pub fn decode_uploaded(bytes: &[u8]) -> Option<&'static exo_control::Config> {
    static UPLOADED: crate::cell::TakeOnce<Option<exo_control::Config>> =
        crate::cell::TakeOnce::new(None);
    let slot = UPLOADED.take()?;
    *slot = postcard::from_bytes(bytes).ok();
    slot.as_ref()
}
