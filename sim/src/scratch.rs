//! A run's scratch file (the profile handed to the controller process): created new, and
//! removed when the run ends however it ends, including every early error (before, a failure
//! between writing it and the end of the run left `/tmp/exo-PID-*.toml` behind).

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A file removed on drop.
#[derive(Debug)]
pub struct ScratchFile {
    path: PathBuf,
}

impl ScratchFile {
    /// Creates `path` (it must not exist: the name is the run's own) with `contents`.
    pub fn create(path: PathBuf, contents: &str) -> Result<Self> {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .with_context(|| format!("creating {}", path.display()))?;
        let scratch = Self { path };
        file.write_all(contents.as_bytes())
            .with_context(|| format!("writing {}", scratch.path.display()))?;
        Ok(scratch)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scratch_file_is_removed_when_dropped_and_never_reused() {
        let path = std::env::temp_dir().join(format!("exo-scratch-test-{}", std::process::id()));
        let s = ScratchFile::create(path.clone(), "x = 1\n").expect("create");
        assert_eq!(std::fs::read_to_string(s.path()).expect("read"), "x = 1\n");
        assert!(ScratchFile::create(path.clone(), "").is_err(), "create_new");
        drop(s);
        assert!(!path.exists());
    }
}
