//! Runs the `exo_log` Python package's pytest suite (`python/tests`) in the project's one
//! Python environment (`exo-pyenv`), on logs this test writes: the pandas loader against the
//! frames as written, the checked-in `.proto` files against the embedded descriptors, and the
//! Foxglove channels decoded with Foxglove's published schemas. The package is used from
//! `python/` on `PYTHONPATH`, so concurrent test binaries never race on an install; a second
//! test installs it with pip into a scratch directory, as `pip install ./python` would.

use exo_log::foxglove::{FrameTransform, WORLD_FRAME};
use exo_log::{Event, LogOptions, LogProfile, LogWriter, RunMetadata, derive_events};
use std::path::{Path, PathBuf};
use std::sync::Arc;

const TICKS: u64 = 2000;
const URDF: &str = r#"<?xml version="1.0"?>
<robot name="two_links">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>
  <link name="arm"><visual><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual></link>
  <joint name="elbow" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"#;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-py-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Writes a log of every channel; returns the number of events.
fn write(path: &Path, profile: LogProfile) -> u64 {
    let meta = RunMetadata {
        scenario: "python-test".into(),
        ..RunMetadata::default()
    };
    let w = LogWriter::create_with(path, &meta, LogOptions { profile, tap: None }).unwrap();
    w.robot_description(0, URDF);
    let (base, arm): (Arc<str>, Arc<str>) = ("base".into(), "arm".into());
    let mut prev = None;
    let mut events = 0;
    for k in 0..TICKS {
        let (s, t, d, x) = exo_log::synthetic::frames(k, true);
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&x);
        let mut evs: Vec<Event> = derive_events(prev.as_ref(), &t).collect();
        if k == 500 {
            evs.push(Event::LockstepMiss {
                tick: k,
                expected_seq: k,
                got_seq: None,
                reason: "test".into(),
            });
        }
        for e in &evs {
            w.event(e);
        }
        events += evs.len() as u64;
        prev = Some(t);
        if w.transforms_due(k) {
            let a = k as f64 * 1e-3;
            w.transforms(
                k,
                vec![
                    FrameTransform {
                        parent: WORLD_FRAME.into(),
                        child: base.clone(),
                        translation: [a, 0.0, 1.0],
                        rotation: [0.0, 0.0, 0.0, 1.0],
                    },
                    FrameTransform {
                        parent: base.clone(),
                        child: arm.clone(),
                        translation: [0.0, 0.0, -0.1],
                        rotation: [0.0, (a / 2.0).sin(), 0.0, (a / 2.0).cos()],
                    },
                ],
            );
        }
    }
    w.finish().unwrap();
    events
}

#[test]
fn the_python_package_suite_passes() {
    let full = tmp("full.mcap");
    let compact = tmp("compact.mcap");
    let events = write(&full, LogProfile::Full);
    write(&compact, LogProfile::Compact);
    let sensor: Vec<serde_json::Value> = [0u64, 1, 999, TICKS - 1]
        .iter()
        .map(|&k| {
            let s = exo_log::synthetic::frames(k, true).0;
            serde_json::json!({
                "tick": k,
                "angle_bits": s.angle.map(f32::to_bits),
                "frf_heel": s.frf_heel,
            })
        })
        .collect();
    let expected = tmp("expected.json");
    std::fs::write(
        &expected,
        serde_json::json!({
            "ticks": TICKS,
            "events": events,
            "sensor": sensor,
            "tf_children": ["base", "arm"],
        })
        .to_string(),
    )
    .unwrap();
    let env = exo_pyenv::get().unwrap_or_else(|e| panic!("{e}"));
    let out = env
        .command()
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root().join("python/tests"))
        .env("PYTHONPATH", root().join("python"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .env("EXO_TEST_LOG", &full)
        .env("EXO_TEST_LOG_COMPACT", &compact)
        .env("EXO_TEST_EXPECTED", &expected)
        .output()
        .expect("pytest runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "the exo_log pytest suite failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn pip_installs_the_package() {
    let env = exo_pyenv::get().unwrap_or_else(|e| panic!("{e}"));
    let target = tmp("site");
    let _ = std::fs::remove_dir_all(&target);
    // A copy of the sources: a build writes into the source tree (build/, *.egg-info).
    let src = tmp("src");
    let _ = std::fs::remove_dir_all(&src);
    copy_dir(&root().join("python"), &src);
    let out = env
        .command()
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--target",
        ])
        .arg(&target)
        .arg(&src)
        .output()
        .expect("pip runs");
    assert!(
        out.status.success(),
        "pip install ./python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = env
        .command()
        .args([
            "-c",
            "import exo_log, exo_log.sweep.cli, pathlib; print(exo_log.__version__); \
             assert (exo_log.PROTO_DIR / 'exo' / 'log.proto').is_file()",
        ])
        .env("PYTHONPATH", &target)
        .current_dir(&target)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "the installed package does not import: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The Ray sweep driver's command (docs/scale.md).
    assert!(
        target.join("bin/exo-sweep").is_file(),
        "no exo-sweep script"
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        if name == "__pycache__" || name.to_string_lossy().ends_with(".egg-info") {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(name));
        } else {
            std::fs::copy(e.path(), to.join(name)).unwrap();
        }
    }
}
