//! Where things are: the repository, the firmware package, the output folders.

use std::path::{Path, PathBuf};

/// The repository root (the parent of `xtask/`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The firmware package.
pub fn firmware() -> PathBuf {
    root().join("firmware")
}

/// The target root: `CARGO_TARGET_DIR` if set, else `<root>/target`.
pub fn target() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        _ => root().join("target"),
    }
}

/// The firmware's own cargo target dir (separate from the host build's, so the two never wait
/// on each other's lock).
pub fn firmware_cargo_target() -> PathBuf {
    target().join("fw-cargo")
}

/// The published outputs of one board: `target/fw/<board>/`.
pub fn board_out(board: &str) -> PathBuf {
    target().join("fw").join(board)
}
