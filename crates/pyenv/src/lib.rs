//! The one Python environment of exo's tests and tools, created on demand.
//!
//! Tests that need a Python package (Python's `mcap` reading our logs as an independent oracle,
//! the `exo_log` pandas loader, scipy as a reference for filter and gain design, the Ray sweep
//! driver) all run in one virtual environment: `target/pyenv`, pinned by
//! `python/requirements.txt`. The first test that asks for it creates it (`python3 -m venv`,
//! then `pip install -r`); later runs reuse it until the requirements file changes. So
//! `cargo test --workspace` works on a fresh machine with nothing installed by hand, and every
//! test sees the same versions.
//!
//! - `EXO_PYTHON=/path/to/python` uses that interpreter instead (it must already have the
//!   packages of the requirements file): for machines without network access to PyPI.
//! - `EXO_PYTHON_BASE` names the interpreter that creates the environment (default `python3`).
//! - A file lock serialises creation between processes (two `cargo test` runs at once), and a
//!   [`OnceLock`] between the threads of one test binary.
//!
//! When the environment cannot be made, [`get`] returns an error that says which step failed,
//! what it printed, and what to do; tests fail with it rather than skip, because a skipped
//! oracle proves nothing.

use std::fmt;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// A ready Python environment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PythonEnv {
    python: PathBuf,
}

impl PythonEnv {
    /// The interpreter of the environment.
    pub fn python(&self) -> &Path {
        &self.python
    }

    /// A command running the environment's interpreter (add the script and its arguments).
    pub fn command(&self) -> Command {
        Command::new(&self.python)
    }
}

/// Why the environment could not be made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PyEnvError {
    /// The step that failed.
    pub step: &'static str,
    /// What it printed or the OS said.
    pub detail: String,
}

impl fmt::Display for PyEnvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the Python environment for exo's tests (target/pyenv, pinned by \
             python/requirements.txt) could not be made: {} failed: {}. It needs python3 with \
             the venv module (Debian: apt-get install python3-venv) and access to PyPI; \
             without PyPI, set EXO_PYTHON to an interpreter that has the packages of \
             python/requirements.txt",
            self.step,
            self.detail.trim()
        )
    }
}

impl std::error::Error for PyEnvError {}

/// The workspace root (this crate is `crates/pyenv`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The pinned requirements file.
pub fn requirements_file() -> PathBuf {
    workspace_root().join("python/requirements.txt")
}

/// Where the environment lives: `$CARGO_TARGET_DIR/pyenv`, else `target/pyenv`.
pub fn env_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    target.join("pyenv")
}

/// The environment, created on first use (see the module docs).
pub fn get() -> Result<&'static PythonEnv, PyEnvError> {
    static ENV: OnceLock<Result<PythonEnv, PyEnvError>> = OnceLock::new();
    ENV.get_or_init(make).as_ref().map_err(Clone::clone)
}

fn io_error(step: &'static str, path: &Path, e: std::io::Error) -> PyEnvError {
    PyEnvError {
        step,
        detail: format!("{}: {e}", path.display()),
    }
}

fn make() -> Result<PythonEnv, PyEnvError> {
    if let Some(python) = std::env::var_os("EXO_PYTHON") {
        return Ok(PythonEnv {
            python: PathBuf::from(python),
        });
    }
    let base = std::env::var_os("EXO_PYTHON_BASE").unwrap_or_else(|| "python3".into());
    create(&env_dir(), Path::new(&base), &requirements_file())
}

/// Creates (or reuses) the environment in `dir` with interpreter `base`, pinned by the
/// requirements file at `requirements_path`.
fn create(dir: &Path, base: &Path, requirements_path: &Path) -> Result<PythonEnv, PyEnvError> {
    let requirements = fs::read_to_string(requirements_path)
        .map_err(|e| io_error("reading the requirements", requirements_path, e))?;
    let dir = dir.to_path_buf();
    let parent = dir.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(parent).map_err(|e| io_error("creating the target directory", parent, e))?;
    let lock_path = parent.join("pyenv.lock");
    let lock = File::create(&lock_path).map_err(|e| io_error("opening the lock", &lock_path, e))?;
    lock.lock()
        .map_err(|e| io_error("locking the environment", &lock_path, e))?;

    let python = dir.join("bin/python");
    let stamp = dir.join("exo-requirements.txt");
    if python.exists() && fs::read_to_string(&stamp).is_ok_and(|s| s == requirements) {
        return Ok(PythonEnv { python });
    }
    if dir.exists() {
        fs::remove_dir_all(&dir).map_err(|e| io_error("removing the old environment", &dir, e))?;
    }
    run(
        "python3 -m venv",
        Command::new(base).arg("-m").arg("venv").arg(&dir),
    )?;
    run(
        "pip install -r python/requirements.txt",
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(requirements_path),
    )?;
    // The stamp is written last: an interrupted install is redone on the next run.
    fs::write(&stamp, &requirements).map_err(|e| io_error("writing the stamp", &stamp, e))?;
    Ok(PythonEnv { python })
}

fn run(step: &'static str, command: &mut Command) -> Result<(), PyEnvError> {
    let out = command.output().map_err(|e| PyEnvError {
        step,
        detail: e.to_string(),
    })?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The end of pip's output says what went wrong; the start is progress.
    let tail: Vec<&str> = stderr.lines().rev().take(12).collect();
    let tail: Vec<&str> = tail.into_iter().rev().collect();
    Err(PyEnvError {
        step,
        detail: format!("{} ({})", tail.join("\n"), out.status),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_11_a_missing_python3_or_venv_gives_a_clear_error() {
        let dir = std::env::temp_dir().join(format!("exo-pyenv-missing-{}", std::process::id()));
        for base in ["/no/such/python3", "/bin/false"] {
            let e = create(&dir.join("env"), Path::new(base), &requirements_file()).unwrap_err();
            let text = e.to_string();
            assert_eq!(e.step, "python3 -m venv", "{text}");
            assert!(
                text.contains("apt-get install python3-venv") && text.contains("EXO_PYTHON"),
                "{text}"
            );
        }
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_environment_has_every_pinned_package_at_its_version() {
        let env = get().unwrap_or_else(|e| panic!("{e}"));
        let out = env
            .command()
            .args(["-m", "pip", "freeze", "--disable-pip-version-check"])
            .output()
            .expect("pip freeze runs");
        let frozen = String::from_utf8_lossy(&out.stdout).to_lowercase();
        let requirements = fs::read_to_string(requirements_file()).expect("requirements");
        for line in requirements.lines() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            assert!(
                frozen.lines().any(|l| l == line.to_lowercase()),
                "{line} is pinned but the environment has: {frozen}"
            );
        }
    }
}
