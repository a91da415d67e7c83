//! `exo review --normative`'s figures of a real simulated walk against an independent
//! computation: numpy on the `/truth` table read by Python's `mcap` through the `exo_log` pandas
//! loader (tests/python/normative_figures.py implements docs/validation.md's definitions on its
//! own). The walk's figures against their normative bands are pinned in `tests/tests/gait.rs`.

use exo_tests::run;
use std::path::PathBuf;

const CONTROLLER: &str = env!("CARGO_BIN_EXE_exo-tests-controller");

#[test]
fn the_walks_normative_figures_agree_with_numpy_on_the_log() {
    let walk = run(CONTROLLER, "normative-walk", "walk", false, 8.0, 3);
    walk.result.as_ref().expect("the walk runs");
    let from = 3.0;
    let ours = exo_log::normative::figures(&walk.log, Some(from)).expect("figures");
    println!("{ours}");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/normative_figures.py");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = exo_pyenv::get()
        .unwrap_or_else(|e| panic!("{e}"))
        .command()
        .arg(&script)
        .arg(&walk.path)
        .arg(from.to_string())
        .env("PYTHONPATH", root.join("python"))
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "normative_figures.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(
        ours.strides >= 4,
        "too few strides to compare: {}",
        ours.strides
    );
    for fig in &ours.figures {
        let want = theirs
            .get(fig.key)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or_else(|| panic!("numpy has no `{}`", fig.key));
        let got = fig
            .value
            .unwrap_or_else(|| panic!("no value for `{}`", fig.key));
        assert!(
            (got - want).abs() <= 1e-6 * want.abs().max(1e-3),
            "{}: {got} here, {want} by numpy",
            fig.key
        );
    }
    assert_eq!(theirs.len(), ours.figures.len(), "the same figures");
}
