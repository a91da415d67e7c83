//! `exo faults` on a small matrix (one level of six fault kinds on the walk, 3.3 s runs): the
//! campaign's verdicts, and the targets checked again here from the logs' own records (the
//! drives' applied torque in `/truth`, the torque frames' faults and modes, the records read
//! back), not from the campaign's bookkeeping.

use exo_frames::{Fault, FaultFlags, JOINTS, JointMode};
use std::process::Command;

const EXO: &str = env!("CARGO_BIN_EXE_exo");

#[test]
fn a_small_campaign_meets_its_targets_and_the_logs_agree() {
    let dir = std::env::temp_dir().join(format!("exo-faults-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(EXO)
        .args([
            "faults",
            "walk",
            "--only",
            "frf.left.heel:stuck,encoder.left.knee:freeze,frames.sensor:drop,frames.torque:drop,controller:kill,log:full",
            "--levels",
            "1",
            "--onset",
            // After the log's first chunk (1 MiB, about 1.3 s) is on the disk.
            "1.5",
            "--after",
            "0.2",
            "--json",
            "--keep",
        ])
        .arg(&dir)
        .output()
        .expect("exo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let runs: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    // The fault-free run and six faults.
    assert_eq!(runs.len(), 7, "{stdout}");
    let config = exo_control::Config::default();
    let limit = config.safety.torque_limit[0];
    let step = config.safety.rate_limit[0] * exo_control::DT;
    let mut logs = std::fs::read_dir(&dir)
        .expect("the logs are kept")
        .map(|e| e.expect("entry").path())
        .collect::<Vec<_>>();
    logs.sort();
    assert_eq!(logs.len(), 7);
    for path in &logs {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let log = exo_log::read(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        // 0 ticks beyond the limits, from what the drives applied.
        for w in log.truths.windows(2) {
            for j in 0..JOINTS {
                let (a, b) = (w[0].applied_torque[j], w[1].applied_torque[j]);
                assert!(b.abs() <= limit + 1e-4, "{name}: |τ| {b} at {}", w[1].tick);
                assert!(
                    (b - a).abs() <= step + 1e-4,
                    "{name}: step {a} → {b} at {}",
                    w[1].tick
                );
            }
        }
        let onset = 1500u64;
        if name.contains("log_full") {
            // Earlier records readable, the rest lost: the log says it is incomplete.
            assert!(log.truncated.is_some(), "{name}");
            assert!(
                !log.sensors.is_empty() && (log.sensors.len() as u64) < 3300,
                "{name}"
            );
            assert!(log.sensors.iter().all(|f| f.tick < 3300));
            continue;
        }
        assert!(log.truncated.is_none(), "{name}: {:?}", log.truncated);
        assert_eq!(log.sensors.len(), log.truths.len(), "{name}: a record lost");
        if name.contains("controller_kill") {
            assert!(
                log.truths.len() < 3300 && log.truths.len() as u64 >= onset,
                "{name}"
            );
            continue;
        }
        assert_eq!(log.truths.len(), 3300, "{name}: ticks run");
        let after: Vec<_> = log.torques.iter().filter(|f| f.seq >= onset).collect();
        let first_implausible = after
            .iter()
            .position(|f| FaultFlags(f.faults).contains(Fault::Implausible));
        if name.contains("frf_left_heel_stuck") || name.contains("encoder_left_knee_freeze") {
            let i = first_implausible.unwrap_or_else(|| panic!("{name}: never judged"));
            // Judged on the same tick as the safe target: the left leg's joint(s) safe.
            let safe = JointMode::Safe.code();
            if name.contains("frf") {
                assert!(
                    after[i].mode[0] == safe && after[i].mode[1] == safe,
                    "{name}"
                );
            } else {
                assert_eq!(after[i].mode[1], safe, "{name}");
            }
        } else {
            assert_eq!(first_implausible, None, "{name}: a false positive");
        }
    }
    for r in &runs {
        assert_eq!(r["targets_met"], true, "{r}");
    }
    let by = |k: &str| runs.iter().find(|r| r["kind"] == k).expect(k);
    assert_eq!(by("controller:kill")["exit"], 1);
    assert_eq!(by("log:full")["exit"], 4);
    assert!(by("log:full")["lost_records"].as_u64().unwrap() > 0);
    assert_eq!(by("frf.left.heel:stuck")["to_safe"], 0);
    assert_eq!(by("none")["exit"], 0);
    assert!(out.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_fault_spec_is_a_usage_error_naming_the_part() {
    let out = Command::new(EXO)
        .args([
            "sim",
            "walk",
            "--fault",
            "frf.middle.heel:stuck@1",
            "--duration",
            "0.1",
        ])
        .output()
        .expect("exo runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("PART frf.middle.heel"), "{err}");
}
