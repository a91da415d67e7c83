//! `exo sweep` on tiny grids of short knee-swing runs: resumability (a second run runs
//! nothing; a deleted row re-runs exactly that trial), a failed trial recorded while the sweep
//! goes on, a different grid refused, the CSV and Parquet tables agreeing cell by cell and with
//! `exo review` of each trial's own log, `--list` and `--trial`, and a bad `--param` naming
//! its field.

use parquet::file::reader::{FileReader, SerializedFileReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

const EXO: &str = env!("CARGO_BIN_EXE_exo");
const PARAM: &str = "compensation.left_knee.impedance.virtual_viscous";

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("exo-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `exo sweep knee-swing --param PARAM=-0.6:0:2 --duration 0.4 --out DIR` plus `extra`.
fn sweep(dir: &Path, extra: &[&str]) -> Output {
    sweep_env(dir, extra, &[])
}

fn sweep_env(dir: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(EXO);
    c.args([
        "sweep",
        "knee-swing",
        "--param",
        &format!("{PARAM}=-0.6:0:2"),
        "--duration",
        "0.4",
        "--out",
    ])
    .arg(dir)
    .args(extra);
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().expect("exo runs");
    eprintln!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

fn row(dir: &Path, id: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("trials").join(format!("{id}.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn a_sweep_resumes_reruns_a_deleted_row_only_and_refuses_another_grid() {
    let dir = tmp("resume");
    let out = sweep(&dir, &["--seeds", "2", "--jobs", "2"]);
    assert_eq!(out.status.code(), Some(0));
    let ids = ["p00-s0", "p00-s1", "p01-s0", "p01-s1"];
    for id in ids {
        let r = row(&dir, id);
        assert_eq!(r["status"], "ok", "{r}");
        assert!(dir.join("trials").join(format!("{id}.mcap")).is_file());
    }
    let logs: Vec<PathBuf> = ids
        .iter()
        .map(|id| dir.join("trials").join(format!("{id}.mcap")))
        .collect();
    let before: Vec<SystemTime> = logs.iter().map(|l| mtime(l)).collect();
    std::thread::sleep(std::time::Duration::from_millis(50));

    // A second run runs nothing new.
    let again = sweep(&dir, &["--seeds", "2"]);
    assert_eq!(again.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&again.stderr).contains("0 to run"));
    let after: Vec<SystemTime> = logs.iter().map(|l| mtime(l)).collect();
    assert_eq!(before, after, "no log was rewritten");

    // Deleting one row re-runs exactly that trial.
    std::fs::remove_file(dir.join("trials/p01-s0.json")).unwrap();
    let gathered = sweep(&dir, &["--seeds", "2", "--gather"]);
    assert_eq!(gathered.status.code(), Some(1), "a trial has no row");
    assert!(String::from_utf8_lossy(&gathered.stdout).contains("no row yet: p01-s0"));
    let third = sweep(&dir, &["--seeds", "2"]);
    assert_eq!(third.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&third.stderr).contains("1 to run"));
    let now: Vec<SystemTime> = logs.iter().map(|l| mtime(l)).collect();
    for (i, id) in ids.iter().enumerate() {
        assert_eq!(now[i] != before[i], *id == "p01-s0", "{id}");
    }
    assert_eq!(row(&dir, "p01-s0")["status"], "ok");
    // No temporary file is left beside the rows.
    for e in std::fs::read_dir(dir.join("trials")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.starts_with('.'), "{name}");
    }

    // Another grid into the same directory is refused, naming what differs.
    let other = sweep(&dir, &["--seeds", "3"]);
    assert_eq!(other.status.code(), Some(4));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        err.contains("another sweep") && err.contains("seeds"),
        "{err}"
    );
    assert_eq!(row(&dir, "p00-s0")["status"], "ok");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_trial_is_recorded_and_the_sweep_goes_on() {
    let dir = tmp("fail");
    std::fs::create_dir_all(&dir).unwrap();
    // A controller that dies at its second start (one trial at a time: the second trial).
    let script = dir.join("controller.sh");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\nn=$(cat '{c}' 2>/dev/null || echo 0); n=$((n+1)); echo $n > '{c}'\n\
             [ \"$n\" = 2 ] && exit 3\nexec '{EXO}' sim --controller-process \"$@\"\n",
            c = dir.join("count").display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out_dir = dir.join("sweep");
    let env = [("EXO_CONTROLLER", script.to_str().unwrap())];
    let out = sweep_env(
        &out_dir,
        &["--param", "walk.hip_assist=5:10:2", "--jobs", "1"],
        &env,
    );
    assert_eq!(out.status.code(), Some(1), "a trial failed");
    let failed = row(&out_dir, "p00-p01-s0");
    assert_eq!(failed["status"], "failed");
    let why = failed["error"].as_str().unwrap();
    assert!(why.contains("status 1"), "{why}");
    assert_eq!(failed["metrics"], serde_json::json!({}));
    for id in ["p00-p00-s0", "p01-p00-s0", "p01-p01-s0"] {
        assert_eq!(row(&out_dir, id)["status"], "ok", "{id}");
    }
    let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(
        csv.lines()
            .any(|l| l.starts_with("p00-p01-s0,") && l.contains(",failed,"))
    );
    // A plain re-run keeps the failed row; --retry-failed runs it again (now it passes).
    let again = sweep_env(
        &out_dir,
        &["--param", "walk.hip_assist=5:10:2", "--jobs", "1"],
        &env,
    );
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("0 to run"));
    let retry = sweep_env(
        &out_dir,
        &[
            "--param",
            "walk.hip_assist=5:10:2",
            "--jobs",
            "1",
            "--retry-failed",
        ],
        &env,
    );
    assert_eq!(retry.status.code(), Some(0));
    assert_eq!(row(&out_dir, "p00-p01-s0")["status"], "ok");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The CSV's cells, by header.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    // No cell of these tables holds a comma (every trial is ok: no error text).
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn the_csv_and_parquet_tables_agree_and_match_each_logs_review() {
    let dir = tmp("tables");
    let out = sweep(&dir, &["--seeds", "1", "--seed0", "5"]);
    assert_eq!(out.status.code(), Some(0));
    let (header, rows) = read_csv(&dir.join("results.csv"));
    assert_eq!(
        &header[..6],
        &["id", PARAM, "seed", "status", "error", "wall_s"]
    );
    assert!(header.contains(&"effort_nm.left_knee".to_string()));
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][0], "p00-s5");
    assert_eq!(rows[0][1], "-0.6");
    assert_eq!(rows[1][1], "0");
    assert_eq!(rows[1][2], "5");

    let file = std::fs::File::open(dir.join("results.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr();
    let names: Vec<String> = (0..schema.num_columns())
        .map(|i| schema.column(i).name().to_string())
        .collect();
    assert_eq!(names, header);
    let prows: Vec<parquet::record::Row> = reader
        .get_row_iter(None)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(prows.len(), rows.len());
    use parquet::record::Field;
    for (p, c) in prows.iter().zip(&rows) {
        for (i, (_, f)) in p.get_column_iter().enumerate() {
            let cell = &c[i];
            match f {
                Field::Null => assert!(cell.is_empty(), "{}: {cell}", header[i]),
                Field::Str(s) => assert_eq!(s, cell, "{}", header[i]),
                Field::ULong(n) => assert_eq!(n.to_string(), *cell, "{}", header[i]),
                Field::Double(x) => {
                    assert_eq!(*x, cell.parse::<f64>().unwrap(), "{}", header[i])
                }
                other => panic!("{}: unexpected {other:?}", header[i]),
            }
        }
    }

    // Each row's effort is the one `exo review` computes from the trial's own log.
    let col = header
        .iter()
        .position(|h| h == "effort_nm.left_knee")
        .unwrap();
    for c in &rows {
        let review = Command::new(EXO)
            .args(["review", "--json"])
            .arg(dir.join("trials").join(format!("{}.mcap", c[0])))
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&review.stdout).unwrap();
        let want = v["effort_nm"]["left_knee"].as_f64().unwrap();
        assert_eq!(c[col].parse::<f64>().unwrap(), want, "{}", c[0]);
        assert!(want > 0.0);
    }
    // D_v changes the run: the two points' efforts differ.
    assert_ne!(rows[0][col], rows[1][col]);
    for png in ["effort", "activation", "swing_frequency", "faults"] {
        let img = image::open(dir.join("plots").join(format!("{png}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (1200, 700), "{png}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn list_and_one_trial_follow_the_contract() {
    let dir = tmp("list");
    let out = sweep(&dir, &["--seeds", "2", "--list"]);
    assert_eq!(out.status.code(), Some(0));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(
        lines[3],
        serde_json::json!({"id": "p01-s1", "params": {PARAM: 0.0}, "seed": 1})
    );
    assert!(!dir.exists(), "--list writes nothing");
    let one = sweep(&dir, &["--seeds", "2", "--trial", "p01-s1"]);
    assert_eq!(one.status.code(), Some(0));
    let r: serde_json::Value = serde_json::from_slice(&one.stdout).unwrap();
    assert_eq!(r["id"], "p01-s1");
    assert_eq!(r["status"], "ok");
    assert!(!dir.join("results.csv").exists(), "--trial does not gather");
    let skipped = sweep(&dir, &["--seeds", "2", "--trial", "p01-s1"]);
    assert_eq!(skipped.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&skipped.stderr).contains("skipped"));
    let unknown = sweep(&dir, &["--seeds", "2", "--trial", "p09-s0"]);
    assert_eq!(unknown.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_param_names_the_field_and_refused_points_are_listed() {
    let dir = tmp("bad");
    let typo = Command::new(EXO)
        .args(["sweep", "knee-swing-race", "--param"])
        .arg("compensation.left_knee.inertia.gian=-0.1:0:3")
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(typo.status.code(), Some(2));
    let err = String::from_utf8_lossy(&typo.stderr);
    assert!(
        err.contains("compensation.left_knee.inertia.gian") && err.contains("no such field"),
        "{err}"
    );
    // I_c beyond the stability bound (about −0.177 kg m² with the race's wearer damping):
    // the two points past it are listed with the rule, and nothing runs.
    let bound = Command::new(EXO)
        .args(["sweep", "knee-swing-race", "--param"])
        .arg("compensation.left_knee.inertia.gain=-0.3:0:4")
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bound.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bound.stderr);
    assert!(err.contains("2 of 4 grid points are refused"), "{err}");
    assert!(
        err.contains("p00 (compensation.left_knee.inertia.gain=-0.3)"),
        "{err}"
    );
    assert!(
        err.contains("p01 (compensation.left_knee.inertia.gain=-0.2)"),
        "{err}"
    );
    assert!(!err.contains("p02 ("), "{err}");
    assert!(!dir.exists(), "nothing ran");
}
