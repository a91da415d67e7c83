//! `DIR/sweep.json`: what grid a sweep directory holds. Every command that writes into the
//! directory (a run, one `--trial`, a gather) checks it first, so rows of two grids are never
//! mixed in one table.

use super::grid::Param;
use crate::exit::{Status, StatusExt};
use anyhow::Context;
use std::path::Path;

/// The manifest.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// The `exo` version that wrote it.
    pub exo_version: String,
    /// The scenario.
    pub scenario: String,
    /// The swept parameters.
    pub params: Vec<Param>,
    /// Seeds per grid point.
    pub seeds: u64,
    /// The first seed.
    pub seed0: u64,
    /// Simulated duration of each trial, s (`None`: the scenario's own).
    pub duration: Option<f32>,
    /// The fixed `--set PATH=VALUE` overrides of every trial.
    pub sets: Vec<String>,
}

/// The manifest's file.
pub fn path(dir: &Path) -> std::path::PathBuf {
    dir.join("sweep.json")
}

/// Reads the directory's manifest, if it has one.
pub fn read(dir: &Path) -> anyhow::Result<Option<Manifest>> {
    let p = path(dir);
    match std::fs::read_to_string(&p) {
        Ok(text) => serde_json::from_str(&text)
            .with_context(|| format!("{} is not a sweep manifest", p.display()))
            .status(Status::Output)
            .map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(anyhow::Error::new(e).context(format!("reading {}", p.display())))
            .status(Status::Output),
    }
}

/// Refuses a directory whose manifest is not `want`, saying which entries differ.
pub fn check(dir: &Path, have: &Manifest, want: &Manifest) -> anyhow::Result<()> {
    if have == want {
        return Ok(());
    }
    let a = serde_json::to_value(have)?;
    let b = serde_json::to_value(want)?;
    let mut differ = Vec::new();
    if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
        for (k, va) in a {
            if b.get(k) != Some(va) {
                differ.push(format!(
                    "{k}: {} there, {} here",
                    va,
                    b.get(k).unwrap_or(&serde_json::Value::Null)
                ));
            }
        }
    }
    Err(anyhow::anyhow!(
        "{} holds another sweep ({}); give another --out, or remove it to start over",
        path(dir).display(),
        differ.join("; ")
    ))
    .status(Status::Output)
}

/// Writes the manifest if the directory has none (atomically: concurrent `--trial` runs may
/// race to create it, with the same content), else checks it.
pub fn ensure(dir: &Path, want: &Manifest) -> anyhow::Result<()> {
    if let Some(have) = read(dir)? {
        return check(dir, &have, want);
    }
    std::fs::create_dir_all(dir.join("trials"))
        .with_context(|| format!("creating {}", dir.join("trials").display()))
        .status(Status::Output)?;
    let p = path(dir);
    let tmp = dir.join(format!(".sweep.json.tmp-{}", std::process::id()));
    std::fs::write(&tmp, serde_json::to_string_pretty(want)? + "\n")
        .and_then(|()| std::fs::rename(&tmp, &p))
        .with_context(|| format!("writing {}", p.display()))
        .status(Status::Output)?;
    // Another process may have renamed its own over ours meanwhile: check what is there.
    match read(dir)? {
        Some(have) => check(dir, &have, want),
        None => Ok(()),
    }
}
