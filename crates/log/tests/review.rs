//! Review metrics on synthetic logs against values computed by hand from the synthetic run's
//! definition (`exo_log::synthetic`), written out and read back through the MCAP file.

use exo_log::review::{compare, review};
use exo_log::synthetic::{self, ASSIST_SCALE};
use exo_log::{LogContents, read, read_bytes};
use std::f64::consts::PI;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-log-review-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn synthetic_log(name: &str, ticks: u64, assist: bool) -> (PathBuf, LogContents) {
    let path = tmp(name);
    synthetic::write(&path, ticks, assist).unwrap();
    let log = read(&path).unwrap();
    assert_eq!(log.truncated, None);
    (path, log)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn metrics_of_the_synthetic_run_match_hand_computed_values() {
    // 10 s = 10 whole phase cycles.
    let (_, log) = synthetic_log("unassisted.mcap", 10_000, false);
    let r = review(&log);
    assert_eq!(r.ticks, 10_000);
    assert_eq!(r.duration_s, 10.0);
    assert_eq!(r.scenario.as_deref(), Some("synthetic"));
    assert_eq!(r.assist, Some(false));

    // Effort, Lee & Sankai 2005 eq (12): per cycle 400 ticks at |phase1 torque| and 600 at |phase2|.
    // Hip: (400·3 + 600·2)/1000 = 2.4 N m; knee: (400·1 + 600·0.5)/1000 = 0.7 N m; the right leg
    // is shifted by half a cycle, the same over whole cycles.
    for (joint, want) in [
        ("left_hip", 2.4),
        ("left_knee", 0.7),
        ("right_hip", 2.4),
        ("right_knee", 0.7),
    ] {
        let got = r.effort_nm[joint];
        assert!(close(got, want, 1e-9), "{joint}: {got} vs {want}");
    }

    // Phase timeline. Left: phase1→phase2 at 400 + 1000 i (10), phase2→phase1 at 1000 i, i ≥ 1
    // (9). Right (starts in phase2 at 500 into its cycle): phase2→phase1 at 500 + 1000 i (10),
    // phase1→phase2 at 900 + 1000 i (10). 39 in all.
    assert_eq!(r.phase_transitions.len(), 39);
    let first: Vec<(u64, &str, &str, &str)> = r.phase_transitions[..4]
        .iter()
        .map(|t| (t.tick, t.leg.as_str(), t.from.as_str(), t.to.as_str()))
        .collect();
    assert_eq!(
        first,
        vec![
            (400, "left", "phase1", "phase2"),
            (500, "right", "phase2", "phase1"),
            (900, "right", "phase1", "phase2"),
            (1000, "left", "phase2", "phase1"),
        ]
    );
    let left = &r.phase_timeline["left"];
    assert_eq!(left.len(), 20);
    assert_eq!(
        (left[0].phase.as_str(), left[0].start_tick, left[0].end_tick),
        ("phase1", 0, 399)
    );
    assert_eq!(left[0].duration_s, 0.4);
    assert_eq!(
        (left[1].phase.as_str(), left[1].duration_s),
        ("phase2", 0.6)
    );
    let right = &r.phase_timeline["right"];
    assert_eq!(
        (right[0].phase.as_str(), right[0].end_tick),
        ("phase2", 499)
    );
    assert_eq!(right.last().unwrap().end_tick, 9999);

    // Activation level, Kawamoto & Sankai 2005 eq (1): constant torque per phase, so every occurrence's mean
    // is that constant. Left: 10 occurrences of each phase; right: 10 of phase1 and 11 of phase2
    // (cut at both ends of the log).
    let act = |leg: &str, phase: &str| {
        r.activation_nm
            .iter()
            .find(|e| e.leg == leg && e.phase == phase)
            .unwrap_or_else(|| panic!("{leg} {phase}"))
    };
    let e = act("left", "phase1");
    assert_eq!(e.occurrences, 10);
    assert!(close(e.mean_duration_s, 0.4, 1e-12));
    assert!(close(e.joints["left_hip"], 3.0, 1e-9) && close(e.joints["left_knee"], 1.0, 1e-9));
    let e = act("left", "phase2");
    assert!(close(e.joints["left_hip"], 2.0, 1e-9) && close(e.joints["left_knee"], 0.5, 1e-9));
    assert_eq!(act("right", "phase1").occurrences, 10);
    let e = act("right", "phase2");
    assert_eq!(e.occurrences, 11);
    assert!(close(e.joints["right_hip"], 2.0, 1e-9));
    // Mean occurrence length: (500 + 9·600 + 100) / 11 ticks.
    assert!(close(e.mean_duration_s, 6.0 / 11.0, 1e-12));

    // Faults: torque_limited on 10 ticks of each of the 10 cycles; one lockstep miss.
    let f = &r.faults["torque_limited"];
    assert_eq!((f.ticks, f.onsets, f.first_tick), (100, 10, 100));
    assert_eq!(r.faults.len(), 1);
    assert_eq!(r.lockstep_misses, 1);
    assert_eq!(r.lockstep_miss_list[0].tick, 7000);

    // Ω_h, Aguirre-Ollinger et al. 2010 eq (23): the hips swing at 10/3 Hz, so the 0.15 s window is half a period
    // and Ω_h = √2·π·A·f (eq (22)) at every tick: √2·π·0.3·10/3.
    let hip = 2f64.sqrt() * PI * 0.3 * (10.0 / 3.0);
    for j in ["left_hip", "right_hip"] {
        assert!(
            close(r.rms_angular_velocity[j], hip, 1e-4 * hip),
            "{j}: {} vs {hip}",
            r.rms_angular_velocity[j]
        );
    }
    // Knees at 1 Hz: Ω_h(t) ripples between about 0 and the peak Aω; its mean lies below
    // the eq (22) value and above half of it.
    let knee22 = 2f64.sqrt() * PI * 0.5;
    let k = r.rms_angular_velocity["left_knee"];
    assert!(k < knee22 && k > 0.5 * knee22, "{k}");

    // Swing frequency over the steady state (the second half).
    assert_eq!(r.steady_state_from_tick, Some(5000));
    for (j, f) in [
        ("left_knee", 1.0),
        ("right_knee", 1.0),
        ("left_hip", 10.0 / 3.0),
        ("right_hip", 10.0 / 3.0),
    ] {
        let got = r.swing_frequency_hz[j].unwrap();
        assert!(close(got, f, 1e-3 * f), "{j}: {got} vs {f}");
        assert!(close(
            r.swing_detail[j].amplitude_rad,
            if j.ends_with("knee") { 0.5 } else { 0.3 },
            2e-3
        ));
    }
    assert_eq!(r.sources.muscle_torque.as_deref(), Some("truth"));

    // Text form mentions the essentials.
    let text = r.to_string();
    for needle in [
        "synthetic",
        "10000 ticks",
        "torque_limited",
        "lockstep misses: 1",
        "phase1 @0.000s",
        "2.400",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn json_has_the_documented_keys() {
    let (_, log) = synthetic_log("json.mcap", 3000, false);
    let v = serde_json::to_value(review(&log)).unwrap();
    for key in [
        "ticks",
        "faults",
        "lockstep_misses",
        "phase_transitions",
        "effort_nm",
        "rms_angular_velocity",
        "swing_frequency_hz",
        "activation_nm",
        "duration_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["ticks"], 3000);
    let t = &v["phase_transitions"][0];
    assert_eq!(
        (
            t["tick"].as_u64(),
            t["leg"].as_str(),
            t["from"].as_str(),
            t["to"].as_str()
        ),
        (Some(400), Some("left"), Some("phase1"), Some("phase2"))
    );
    assert!(v["effort_nm"]["left_knee"].is_f64());
}

#[test]
fn comparison_shows_the_assisted_run_needs_less_effort() {
    let (_, a) = synthetic_log("cmp_off.mcap", 4000, false);
    let (_, b) = synthetic_log("cmp_on.mcap", 4000, true);
    let (ra, rb) = (review(&a), review(&b));
    let c = compare(&rb, &ra);
    // b = unassisted relative to a = assisted: effort doubles (ASSIST_SCALE = 0.5): +100 %.
    let d = c.differences.effort_nm["left_hip"];
    assert!(close(d.a.unwrap(), 2.4 * f64::from(ASSIST_SCALE), 1e-6));
    assert!(close(d.b_minus_a.unwrap(), 1.2, 1e-6));
    assert!(close(d.percent.unwrap(), 100.0, 1e-4));
    assert_eq!(c.differences.ticks, 0);
    let text = c.to_string();
    assert!(
        text.contains("effort J_tm left_hip") && text.contains("+100.0%"),
        "{text}"
    );
    let v = serde_json::to_value(&c).unwrap();
    assert!(v["a"]["effort_nm"].is_object() && v["b"]["ticks"] == 4000);
    assert!(v["differences"]["effort_nm"]["left_knee"]["percent"].is_f64());
}

#[test]
fn a_truncated_log_is_still_reviewed() {
    let (path, _) = synthetic_log("cut.mcap", 8000, false);
    let bytes = std::fs::read(&path).unwrap();
    let log = read_bytes(&bytes[..bytes.len() * 2 / 3]).unwrap();
    assert!(log.truncated.is_some());
    let r = review(&log);
    assert!(r.truncated.is_some());
    assert!(r.ticks > 0 && r.ticks < 8000, "{}", r.ticks);
    assert!(r.to_string().contains("WARNING: incomplete log"));
}

#[test]
fn a_log_without_truth_reviews_from_sensors_and_says_so() {
    let (_, mut log) = synthetic_log("notruth.mcap", 3000, false);
    log.truths.clear();
    let r = review(&log);
    assert!(r.effort_nm.is_empty() && r.activation_nm.is_empty());
    assert_eq!(r.sources.angle.as_deref(), Some("sensor"));
    assert_eq!(r.sources.velocity.as_deref(), Some("diagnostics"));
    assert!(r.notes.iter().any(|n| n.contains("no simulator truth")));
    // The sensor noise (±0.5 mrad) does not upset the swing frequency.
    assert!(close(
        r.swing_frequency_hz["left_hip"].unwrap(),
        10.0 / 3.0,
        1e-2
    ));
}

#[test]
fn an_empty_log_reviews_to_zeros_without_panicking() {
    let r = review(&LogContents::default());
    assert_eq!(r.ticks, 0);
    assert!(r.phase_transitions.is_empty() && r.effort_nm.is_empty());
    assert!(r.swing_frequency_hz.values().all(Option::is_none));
    let _ = r.to_string();
}

#[test]
fn the_streamed_review_of_a_file_equals_the_review_of_it_in_memory() {
    // `review_file` reads the file in passes, with truth and torque frames interleaved as
    // written; `review` replays the channels one after another. Same numbers, to the bit,
    // for an intact file and for one with a damaged chunk in the middle (a gap).
    let (path, log) = synthetic_log("streamed.mcap", 12_345, true);
    let streamed = exo_log::review::review_file(&path).unwrap();
    assert_eq!(streamed, review(&log));
    assert!(!streamed.activation_nm.is_empty() && !streamed.swing_detail.is_empty());

    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let c = &summary.chunk_indexes[summary.chunk_indexes.len() / 2];
    bytes[(c.chunk_start_offset + c.chunk_length / 2) as usize] ^= 0xff;
    let damaged = tmp("streamed-damaged.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    let streamed = exo_log::review::review_file(&damaged).unwrap();
    assert_eq!(streamed.gaps.len(), 1, "{:?}", streamed.gaps);
    assert_eq!(streamed, review(&read_bytes(&bytes).unwrap()));

    // Nothing readable is an error, as for `read`.
    let junk = tmp("streamed-junk.mcap");
    std::fs::write(&junk, b"not a log at all").unwrap();
    assert!(exo_log::review::review_file(&junk).is_err());
}
