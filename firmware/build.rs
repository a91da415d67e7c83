//! Build script: picks the board's linker scripts and memory map, compiles the subject profile
//! into the image, and (QEMU board) embeds the sensor sequence to replay.
//!
//! The profile goes through `exo_profile::from_toml_str`, the one reader every host tool uses,
//! so a profile that the host rejects fails this build with the same message. It is embedded as
//! a Rust constant (`exo_profile::rust_literal`: every `f32` by its IEEE bits), so nothing is
//! decoded at boot and the firmware's `Config` is bit-identical to the host's (the QEMU proof
//! compares the image's re-encoded copy with the host's postcard bytes).

use std::path::{Path, PathBuf};
use std::{env, fs, process};

/// Size of one `exo_frames::SensorFrame` on the wire.
const SENSOR_FRAME_BYTES: usize = core::mem::size_of::<exo_control::frames::SensorFrame>();

fn main() {
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("set by cargo"));
    let stm32 = env::var_os("CARGO_FEATURE_BOARD_STM32").is_some();
    let qemu = env::var_os("CARGO_FEATURE_BOARD_QEMU").is_some();
    let board = match (stm32, qemu) {
        (true, false) => "stm32f407",
        (false, true) => "mps2-an386",
        _ => fail(
            "select exactly one board: the default feature `board-stm32`, or \
             `--no-default-features --features board-qemu`",
        ),
    };

    // Memory map and linker scripts.
    let memory = manifest.join("memory").join(format!("{board}.x"));
    copy(&memory, &out.join("memory.x"));
    println!("cargo:rerun-if-changed={}", memory.display());
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg=-Tlink.x");
    if stm32 {
        println!("cargo:rustc-link-arg=-Tdefmt.x");
    }
    if qemu {
        // cortex-m-rt's `device` feature: the QEMU board defines its own interrupt vectors
        // (board/qemu.rs) and has no handler names to PROVIDE.
        write(
            &out.join("device.x"),
            b"/* interrupt vectors: firmware/src/board/qemu.rs */\n",
        );
    }

    embed_profile(&manifest, &out);
    if qemu {
        embed_replay(&out);
    }
}

/// Reads `EXO_PROFILE` (default `profiles/default.toml`), validates it, writes `config.postcard`
/// (the bytes the QEMU board reports back for the proof) and `config.rs` (the same value as a
/// Rust constant expression, which the image embeds).
fn embed_profile(manifest: &Path, out: &Path) {
    println!("cargo:rerun-if-env-changed=EXO_PROFILE");
    let path = match env::var_os("EXO_PROFILE") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => manifest.join("profiles").join("default.toml"),
    };
    println!("cargo:rerun-if-changed={}", path.display());
    let text = fs::read_to_string(&path).unwrap_or_else(|e| {
        fail(&format!(
            "cannot read the subject profile {} (EXO_PROFILE): {e}",
            path.display()
        ))
    });
    let config = exo_profile::from_toml_str(&text, &path.display().to_string())
        .unwrap_or_else(|e| fail(&format!("bad subject profile: {e}")));
    let bytes = postcard::to_allocvec(&config)
        .unwrap_or_else(|e| fail(&format!("cannot serialise the profile: {e}")));
    // The firmware deserialises these bytes at boot: check here that it will succeed and give
    // back the very same configuration, so a boot-time failure cannot happen.
    let back: exo_control::Config = postcard::from_bytes(&bytes).unwrap_or_else(|e| {
        fail(&format!(
            "profile does not round-trip through postcard: {e}"
        ))
    });
    if postcard::to_allocvec(&back).ok().as_deref() != Some(&bytes[..]) {
        fail("profile does not round-trip through postcard bit for bit");
    }
    write(&out.join("config.postcard"), &bytes);
    // The image holds the profile as a constant (no decoding at boot); written from the same
    // value, each f32 by its bits.
    let literal =
        exo_profile::rust_literal::to_rust(&config, exo_profile::rust_literal::CONFIG_SKIPPED)
            .unwrap_or_else(|e| fail(&format!("cannot write the profile as a constant: {e}")));
    write(&out.join("config.rs"), literal.as_bytes());
}

/// QEMU board: embeds `EXO_REPLAY` (raw `SensorFrame` bytes) and `EXO_INJECTIONS` (optional:
/// the faults to inject, in the byte format of `exo_runtime::replay_script`, checked here with
/// its own decoder).
fn embed_replay(out: &Path) {
    println!("cargo:rerun-if-env-changed=EXO_REPLAY");
    println!("cargo:rerun-if-env-changed=EXO_INJECTIONS");
    let Some(replay) = env::var_os("EXO_REPLAY").filter(|p| !p.is_empty()) else {
        fail(
            "the QEMU board replays a recorded sensor sequence: set EXO_REPLAY to a file of raw \
             SensorFrame bytes (`cargo xtask fw build --board qemu` and `cargo xtask qemu` \
             generate one)",
        )
    };
    let replay = PathBuf::from(replay);
    println!("cargo:rerun-if-changed={}", replay.display());
    let bytes = fs::read(&replay)
        .unwrap_or_else(|e| fail(&format!("cannot read EXO_REPLAY {}: {e}", replay.display())));
    if bytes.is_empty() || bytes.len() % SENSOR_FRAME_BYTES != 0 {
        fail(&format!(
            "EXO_REPLAY {} holds {} bytes: not a whole, non-zero number of {SENSOR_FRAME_BYTES}-byte \
             sensor frames",
            replay.display(),
            bytes.len()
        ));
    }
    write(&out.join("replay.bin"), &bytes);

    let injections = match env::var_os("EXO_INJECTIONS").filter(|p| !p.is_empty()) {
        Some(p) => {
            let p = PathBuf::from(p);
            println!("cargo:rerun-if-changed={}", p.display());
            let b = fs::read(&p).unwrap_or_else(|e| {
                fail(&format!("cannot read EXO_INJECTIONS {}: {e}", p.display()))
            });
            if let Err(e) = exo_runtime::replay_script::check_injections(&b) {
                fail(&format!("EXO_INJECTIONS {}: {e}", p.display()));
            }
            b
        }
        None => Vec::new(),
    };
    write(&out.join("injections.bin"), &injections);
}

fn copy(from: &Path, to: &Path) {
    let bytes =
        fs::read(from).unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", from.display())));
    write(to, &bytes);
}

fn write(path: &Path, bytes: &[u8]) {
    // Only rewrite on change, so an unchanged input does not relink the image.
    if fs::read(path).ok().as_deref() == Some(bytes) {
        return;
    }
    fs::write(path, bytes)
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", path.display())));
}

/// Stops the build with a message cargo shows as the error.
fn fail(message: &str) -> ! {
    eprintln!("error: exo-firmware: {message}");
    process::exit(1)
}
