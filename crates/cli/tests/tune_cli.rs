//! `exo tune` on the knee-swing race (Aguirre-Ollinger et al. 2010): with a search range that
//! straddles the coupled-stability bound, no trial runs beyond it, and the optimum (inertia
//! compensation lowers the wearer's effort, so the most negative I_c the bound allows) is
//! reported as on the bound; a bad `--param` names its field.

use std::process::Command;

const EXO: &str = env!("CARGO_BIN_EXE_exo");
const IC: &str = "compensation.left_knee.inertia.gain";

#[test]
fn tune_stops_at_the_stability_bound_and_says_so() {
    let dir = std::env::temp_dir().join(format!("exo-tune-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(EXO)
        .args([
            "tune",
            "knee-swing-race",
            "--objective",
            "effort",
            "--param",
        ])
        .arg(format!("{IC}=-0.3:-0.16"))
        .args([
            "--duration",
            "2",
            "--max-evals",
            "8",
            "--jobs",
            "1",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(0));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("tune.json")).unwrap()).unwrap();
    // The bound of the race's wearer (b_h = 2 N m s/rad), 80 % of the threshold, as the
    // validator states it.
    let bound = -0.17736;
    let evals = report["evaluations"].as_array().unwrap();
    assert!(!evals.is_empty() && evals.len() <= 8);
    let mut ran = 0;
    for e in evals {
        let x = e["x"][0].as_f64().unwrap();
        if e["ran"].as_bool().unwrap() {
            ran += 1;
            assert!(x >= bound - 1e-5, "a trial ran beyond the bound at {x}");
            let log = dir.join("trials");
            assert!(log.is_dir());
        }
    }
    assert_eq!(report["trials"].as_u64().unwrap(), ran);
    // I_c reaches the run (it is applied after the race's own I_c): the costs differ.
    let costs: Vec<f64> = evals.iter().filter_map(|e| e["cost"].as_f64()).collect();
    assert!(
        costs.iter().any(|c| (c - costs[0]).abs() > 1e-6),
        "{costs:?}"
    );
    let best = report["optimum"][IC].as_f64().unwrap();
    assert!((best - bound).abs() < 0.005, "optimum {best}");
    let on = report["on_bound"][0].as_str().unwrap();
    assert!(on.contains("stability bound"), "{on}");
    assert!(stdout.contains("ON THE BOUND"), "{stdout}");
    // Every trial that ran has its log and row.
    for i in 0..ran {
        assert!(dir.join(format!("trials/e{i:03}-s0.mcap")).is_file());
        assert!(dir.join(format!("trials/e{i:03}-s0.json")).is_file());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_tune_param_names_the_field() {
    let out = Command::new(EXO)
        .args(["tune", "knee-swing", "--param"])
        .arg("compensation.left_knee.impedance.virtual_viscus=-0.5:0.5")
        .args(["--out", "/nonexistent/never-written"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("compensation.left_knee.impedance.virtual_viscus")
            && err.contains("no such field"),
        "{err}"
    );
}
