//! Output files that never lose data: the one way `exo` writes a file the user named
//! (`exo sim --out`, `exo design calibrate --out`).
//!
//! - An existing file is replaced only with `--force`; a symbolic link, a directory or a device
//!   at the path is never written through, `--force` or not.
//! - The output is never one of the command's inputs (the same file, by device and inode: a
//!   hard link or another spelling of the path is caught too), `--force` or not.
//! - The command writes a temporary file beside the output (`.NAME.partial-PID`, created new),
//!   and publishes it only when it has something worth keeping: a run that fails before its
//!   first tick leaves the old file as it was. Publishing without `--force` is a hard link,
//!   which fails if the name exists: of two runs started at once with the same `--out`, one
//!   publishes and the other reports that the name was taken and where its own file is (status
//!   4), so both cannot report success. With `--force` publishing is an atomic rename: the file
//!   is always one complete log, never a mix.

use crate::exit::{Status, StatusExt, tag};
use anyhow::{Context, anyhow};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// An output being written: the temporary file, and where it goes.
#[derive(Debug)]
pub struct Output {
    path: PathBuf,
    temp: PathBuf,
    force: bool,
    done: bool,
}

/// The device and inode of an existing file (following links, as opening it would).
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

impl Output {
    /// Checks that `path` may be written (see the module docs) and creates its temporary file.
    /// `inputs` are the files the command reads.
    pub fn prepare(path: &Path, force: bool, inputs: &[&Path]) -> anyhow::Result<Output> {
        let refuse = |why: String| Err(tag(Status::Output, anyhow!("{}: {why}", path.display())));
        if path.file_name().is_none() {
            return refuse("not a file name".into());
        }
        if let Ok(meta) = std::fs::symlink_metadata(path) {
            let kind = meta.file_type();
            if kind.is_symlink() {
                return refuse(
                    "is a symbolic link; exo does not write through links (give the real path)"
                        .into(),
                );
            }
            if !kind.is_file() {
                return refuse("exists and is not a regular file".into());
            }
            let me = identity(path);
            if let Some(input) = inputs
                .iter()
                .find(|i| identity(i).is_some() && identity(i) == me)
            {
                return refuse(format!(
                    "is the input {} of this command; refusing to overwrite it (choose another \
                     output)",
                    input.display()
                ));
            }
            if !force {
                return refuse("exists; pass --force to replace it, or choose another path".into());
            }
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating the directory {}", dir.display()))
                .status(Status::Output)?;
        }
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let temp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .with_context(|| format!("creating {}", temp.display()))
            .status(Status::Output)?;
        Ok(Output {
            path: path.to_owned(),
            temp,
            force,
            done: false,
        })
    }

    /// The temporary file to write.
    pub fn temp(&self) -> &Path {
        &self.temp
    }

    /// Moves the temporary file to the output's path. Without `--force`, a file that appeared
    /// at the path meanwhile (another run) is not replaced: the error says where this
    /// command's file was kept. A failed publish never deletes the temporary file.
    pub fn publish(mut self) -> anyhow::Result<PathBuf> {
        self.done = true;
        if self.force {
            self.rename()?;
        } else {
            match std::fs::hard_link(&self.temp, &self.path) {
                Ok(()) => {
                    let _ = std::fs::remove_file(&self.temp);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    return Err(tag(
                        Status::Output,
                        anyhow!(
                            "{} was created by another process during this command; it is left \
                             as it is, and this command's output is kept as {}",
                            self.path.display(),
                            self.temp.display()
                        ),
                    ));
                }
                // A file system without hard links: a rename, if the name is still free
                // (the check and the rename are not atomic there).
                Err(_) if !self.path.exists() => self.rename()?,
                Err(e) => {
                    return Err(tag(
                        Status::Output,
                        anyhow::Error::new(e).context(format!(
                            "publishing {} as {}; the output is kept as {}",
                            self.temp.display(),
                            self.path.display(),
                            self.temp.display()
                        )),
                    ));
                }
            }
        }
        Ok(self.path.clone())
    }
}

impl Output {
    /// The atomic replace of `--force` (and the fallback without hard links).
    fn rename(&self) -> anyhow::Result<()> {
        std::fs::rename(&self.temp, &self.path)
            .with_context(|| {
                format!(
                    "moving {} to {}; the output is kept as {}",
                    self.temp.display(),
                    self.path.display(),
                    self.temp.display()
                )
            })
            .status(Status::Output)
    }
}

impl Drop for Output {
    /// Not published: the temporary file is removed, the old output stays as it was.
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("exo-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("dir");
        d
    }

    fn status(e: &anyhow::Error) -> Status {
        crate::exit::status_of(e)
    }

    #[test]
    fn an_existing_file_needs_force_and_a_link_or_an_input_is_never_written() {
        let d = dir("refuse");
        let old = d.join("old.mcap");
        std::fs::write(&old, "old").expect("write");
        let e = Output::prepare(&old, false, &[]).unwrap_err();
        assert!(e.to_string().contains("--force"), "{e}");
        assert_eq!(status(&e), Status::Output);

        let link = d.join("link.mcap");
        std::os::unix::fs::symlink(&old, &link).expect("symlink");
        let e = Output::prepare(&link, true, &[]).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");

        let hard = d.join("hard.toml");
        std::fs::hard_link(&old, &hard).expect("hard link");
        let e = Output::prepare(&old, true, &[&hard]).unwrap_err();
        assert!(e.to_string().contains("is the input"), "{e}");
        assert_eq!(std::fs::read_to_string(&old).expect("old"), "old");
        // Nothing was left behind by the refusals.
        let names: Vec<_> = std::fs::read_dir(&d).expect("ls").collect();
        assert_eq!(names.len(), 3);
    }

    #[test]
    fn an_unpublished_output_leaves_the_old_file_and_no_temporary() {
        let d = dir("discard");
        let old = d.join("x.mcap");
        std::fs::write(&old, "old").expect("write");
        let o = Output::prepare(&old, true, &[]).expect("prepare");
        std::fs::write(o.temp(), "new").expect("temp");
        let temp = o.temp().to_owned();
        drop(o);
        assert!(!temp.exists());
        assert_eq!(std::fs::read_to_string(&old).expect("old"), "old");
        let o = Output::prepare(&old, true, &[]).expect("prepare");
        std::fs::write(o.temp(), "new").expect("temp");
        o.publish().expect("publish");
        assert_eq!(std::fs::read_to_string(&old).expect("new"), "new");
    }

    #[test]
    fn of_two_writers_of_one_new_path_only_one_publishes() {
        let d = dir("race");
        let path = d.join("same.mcap");
        let a = Output::prepare(&path, false, &[]).expect("a");
        std::fs::write(a.temp(), "a").expect("temp a");
        // Another process's temporary file (a different pid in its name).
        let b = Output {
            path: path.clone(),
            temp: d.join(".same.mcap.partial-other"),
            force: false,
            done: false,
        };
        std::fs::write(b.temp(), "b").expect("temp b");
        a.publish().expect("the first publishes");
        let e = b.publish().unwrap_err();
        assert!(e.to_string().contains("kept as"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).expect("a"), "a");
        assert_eq!(
            std::fs::read_to_string(d.join(".same.mcap.partial-other")).expect("b kept"),
            "b"
        );
    }
}
