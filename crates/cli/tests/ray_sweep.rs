//! The Ray driver of the Python package (`python -m exo_log.sweep`, docs/scale.md) against
//! `exo sweep` itself, on a small grid (2 values × 2 seeds of a 1 s `knee-swing`): on a local
//! Ray instance of 2 CPUs it must give the same trials, rows and table as `exo sweep --jobs 2`,
//! and the same run in every trial's log (`exo_log::same_run`: the runs are deterministic per
//! seed, docs/determinism.md), even though one task loses its Ray worker after its trial wrote
//! its row and the `exo` of another is killed before its trial ran: Ray retries both, and each
//! trial still has exactly one row. A Ray that cannot be reached ends with a clear error, not a hang.
//!
//! Everything runs through the project's Python environment (`exo-pyenv`, which pins Ray), with
//! the package from `python/` on `PYTHONPATH`. Ray's processes listen on loopback only
//! (`RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`), and send no usage report.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const EXO: &str = env!("CARGO_BIN_EXE_exo");

/// The swept parameter: the left knee's virtual inertia (Lee & Sankai 2005 eq (10)), two values.
const GRID: &[&str] = &[
    "knee-swing",
    "--param",
    "compensation.left_knee.impedance.virtual_inertia=0.02:0.05:2",
    "--seeds",
    "2",
    "--duration",
    "1",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-ray-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `command` to its end, killed (and the test failed) if it is still running after
/// `limit`: a hung Ray must fail the test, not stall `cargo test`. This is a guard against a
/// hang, not a timed assertion: the limit is ten times what the run needs.
fn run_bounded(command: &mut Command, limit: Duration, what: &str) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "{what} was still running after {limit:?} (killed):\n{}\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// `python -m exo_log.sweep` in the project's environment.
fn driver() -> Command {
    let env = exo_pyenv::get().unwrap_or_else(|e| panic!("{e}"));
    let mut c = env.command();
    c.args(["-m", "exo_log.sweep"])
        .env("PYTHONPATH", root().join("python"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .env("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        .env("RAY_USAGE_STATS_ENABLED", "0");
    c
}

/// A stand-in for `exo` that makes two tasks fail once: the first attempt of `kill` runs its
/// trial (the row is written) and then kills its Ray worker, as a lost node would; the first
/// attempt of `fail` is killed (SIGKILL, as by the OOM killer) before the trial runs. Every
/// attempt is logged in `attempts`.
fn flaky_exo(dir: &Path, kill: &str, fail: &str) -> PathBuf {
    let script = format!(
        r#"#!/bin/sh
id=""; prev=""
for a in "$@"; do [ "$prev" = "--trial" ] && id="$a"; prev="$a"; done
[ -z "$id" ] && exec '{exo}' "$@"
echo "$id" >> '{dir}/attempts'
if [ "$id" = '{kill}' ] && mkdir '{dir}/killed' 2>/dev/null; then
  '{exo}' "$@"; kill -9 $PPID; exit 137
fi
if [ "$id" = '{fail}' ] && mkdir '{dir}/failed' 2>/dev/null; then
  echo "flaky exo: the first attempt of {fail} is killed" >&2; kill -9 $$
fi
exec '{exo}' "$@"
"#,
        exo = EXO,
        dir = dir.display()
    );
    let path = dir.join("exo");
    std::fs::write(&path, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

fn row(dir: &Path, id: &str) -> serde_json::Value {
    let path = dir.join("trials").join(format!("{id}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("a row is JSON");
    // Wall time is when and how fast, not what the trial did.
    v.as_object_mut()
        .expect("a row is an object")
        .remove("wall_s");
    v
}

/// The CSV table by column, without `wall_s`.
fn table(dir: &Path) -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).expect("results.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let mut columns: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        for (h, c) in header.iter().zip(cells) {
            columns
                .entry(h.to_string())
                .or_default()
                .push(c.to_string());
        }
    }
    columns.remove("wall_s");
    columns
}

fn trial_ids(grid: &[&str], out: &Path) -> Vec<String> {
    let o = Command::new(EXO)
        .arg("sweep")
        .args(grid)
        .arg("--out")
        .arg(out)
        .arg("--list")
        .output()
        .expect("exo runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            v["id"].as_str().expect("an id").to_owned()
        })
        .collect()
}

/// `exo sweep GRID --jobs 2` into `out`.
fn exo_sweep(grid: &[&str], out: &Path) {
    let o = run_bounded(
        Command::new(EXO)
            .arg("sweep")
            .args(grid)
            .args(["--jobs", "2", "--out"])
            .arg(out),
        Duration::from_secs(600),
        "exo sweep",
    );
    assert!(
        o.status.success(),
        "exo sweep: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn issue_14_a_ray_sweep_with_retried_tasks_gives_the_table_of_exo_sweep() {
    let local = scratch("local").join("sweep");
    exo_sweep(GRID, &local);
    let ids = trial_ids(GRID, &local);
    assert_eq!(ids.len(), 4, "{ids:?}");
    let work = scratch("ray");
    let exo = flaky_exo(&work, &ids[0], &ids[3]);
    let ray = work.join("sweep");
    let o = run_bounded(
        driver()
            .args(GRID)
            .arg("--out")
            .arg(&ray)
            .args(["--num-cpus", "2", "--jobs", "2", "--max-retries", "2"])
            .args(["--timeout", "300"])
            .arg("--exo")
            .arg(&exo),
        Duration::from_secs(900),
        "python -m exo_log.sweep",
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    eprintln!("{}\n{stderr}", String::from_utf8_lossy(&o.stdout));
    assert!(o.status.success(), "the Ray sweep failed: {stderr}");

    // Both failures happened, and were retried once each.
    let attempts = std::fs::read_to_string(work.join("attempts")).expect("attempts");
    for (i, id) in ids.iter().enumerate() {
        let n = attempts.lines().filter(|l| l == id).count();
        let want = if i == 0 || i == 3 { 2 } else { 1 };
        assert_eq!(n, want, "attempts of {id}: {attempts}");
    }
    // One row per trial, no other file beside the logs, and the same rows as exo sweep's.
    let mut files: Vec<String> = std::fs::read_dir(ray.join("trials"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut want: Vec<String> = ids
        .iter()
        .flat_map(|id| [format!("{id}.json"), format!("{id}.mcap")])
        .collect();
    want.sort();
    assert_eq!(files, want);
    for id in &ids {
        let (a, b) = (row(&local, id), row(&ray, id));
        assert_eq!(a["status"], "ok", "{id}: {a}");
        assert!(
            a["metrics"].as_object().is_some_and(|m| m.len() > 5),
            "{id}: {a}"
        );
        assert_eq!(a, b, "{id}: the rows differ");
        let la = exo_log::read(&local.join("trials").join(format!("{id}.mcap"))).expect("log");
        let lb = exo_log::read(&ray.join("trials").join(format!("{id}.mcap"))).expect("log");
        exo_log::same_run(&la, &lb, exo_log::WALL_CLOCK_KEYS)
            .unwrap_or_else(|e| panic!("{id}: the logs are not the same run: {e}"));
    }
    // The same table, and the same files.
    let (ta, tb) = (table(&local), table(&ray));
    assert_eq!(ta["id"], ids);
    assert_eq!(ta, tb, "the tables differ");
    for f in ["results.parquet", "sweep.json"] {
        assert!(ray.join(f).is_file(), "{f}");
    }
    assert_eq!(
        std::fs::read_to_string(local.join("sweep.json")).unwrap(),
        std::fs::read_to_string(ray.join("sweep.json")).unwrap()
    );
    let _ = std::fs::remove_dir_all(local.parent().unwrap());
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn issue_14_a_ray_cluster_that_cannot_be_reached_fails_clearly() {
    let out = scratch("unreachable");
    // Nothing listens on port 1 of loopback: Ray would retry for minutes.
    let o = run_bounded(
        driver()
            .args(GRID)
            .arg("--out")
            .arg(out.join("sweep"))
            .args(["--address", "127.0.0.1:1", "--init-timeout", "5"])
            .arg("--exo")
            .arg(EXO),
        Duration::from_secs(120),
        "python -m exo_log.sweep --address 127.0.0.1:1",
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("Ray did not start within 5 s (the cluster at 127.0.0.1:1)"),
        "{stderr}"
    );
    assert!(!out.join("sweep/trials").exists(), "nothing ran");
    let _ = std::fs::remove_dir_all(&out);
}

/// The long options in a `--help` text.
fn options(help: &[u8]) -> std::collections::BTreeSet<String> {
    String::from_utf8_lossy(help)
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
        .filter(|w| w.len() > 2 && w.starts_with("--"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn issue_14_the_driver_takes_every_option_of_exo_sweep() {
    let exo = Command::new(EXO)
        .args(["sweep", "--help"])
        .output()
        .expect("exo runs");
    let py = run_bounded(
        driver().arg("--help"),
        Duration::from_secs(120),
        "python -m exo_log.sweep --help",
    );
    assert!(exo.status.success() && py.status.success());
    let (exo, py) = (options(&exo.stdout), options(&py.stdout));
    // The modes are the driver's own steps: it lists, runs each trial, gathers.
    let steps = ["--list", "--trial", "--gather"];
    for o in &exo {
        assert!(
            steps.contains(&o.as_str()) || py.contains(o),
            "exo sweep has {o}, the Ray driver does not: {py:?}"
        );
    }
}
