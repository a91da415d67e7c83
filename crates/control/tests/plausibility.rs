//! The plausibility checks (H-SENSOR-2, H-SENSOR-3, H-STREAM-2) on a moving leg: a reading
//! frozen while its joint moves is judged within the configured frames and takes its joint or
//! leg to the safe torque through the rate limit; still or unloaded readings never are.

mod common;

use common::Rig;
use exo_control::Config;
use exo_control::config::ConfigErrorKind;
use exo_control::frames::{Fault, FaultFlags, JointMode, SensorFrame, Task};

/// A seated knee swing (standby: the compensation acts) with every tachometer on: knees ±0.5
/// rad at 1 Hz, hips ±0.2 rad at 1 Hz, feet loaded (heel 300 N, toe 200 N) with ±2 N of noise,
/// encoders with ±0.0005 rad; `t` in ticks.
fn moving(t: u64, noise: &mut u64) -> SensorFrame {
    let mut n = || {
        *noise = noise
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*noise >> 40) as f32 / (1u64 << 24) as f32) - 0.5
    };
    let w = core::f32::consts::TAU * t as f32 * 0.001;
    let mut f = SensorFrame {
        task: Task::Standby.code(),
        velocity_measured: 0x0f,
        ..SensorFrame::default()
    };
    for j in 0..4 {
        let (amp, mid) = if j % 2 == 1 { (0.5, 0.8) } else { (0.2, 0.3) };
        f.angle[j] = mid + amp * w.sin() + 0.001 * n();
        f.velocity[j] = amp * core::f32::consts::TAU * w.cos() + 0.01 * n();
        f.interaction_torque[j] = 2.0 * w.sin() + 0.1 * n();
    }
    for l in 0..2 {
        f.frf_heel[l] = 300.0 + 4.0 * n();
        f.frf_toe[l] = 200.0 + 4.0 * n();
    }
    f
}

/// Runs 1000 moving ticks, then `freeze` alters every frame from then on; returns the ticks
/// after onset at which `Fault::Implausible` first appears and every output after onset.
fn run_with(
    config: &Config,
    freeze: impl Fn(&mut SensorFrame, &SensorFrame),
) -> (Option<u64>, Vec<exo_control::frames::TorqueFrame>) {
    let mut rig = Rig::new(config);
    let mut noise = 7;
    let mut at_onset = SensorFrame::default();
    let mut out = Vec::new();
    let mut detected = None;
    for t in 0..1400u64 {
        let mut f = moving(t, &mut noise);
        if t == 1000 {
            at_onset = f;
        }
        if t >= 1000 {
            freeze(&mut f, &at_onset);
        }
        let o = rig.step(&f);
        if t >= 1000 {
            if detected.is_none() && FaultFlags(o.faults).contains(Fault::Implausible) {
                detected = Some(t - 1000);
            }
            out.push(o);
        } else {
            assert_eq!(
                o.faults & Fault::Implausible.bit(),
                0,
                "false positive at {t}"
            );
        }
    }
    (detected, out)
}

/// Checks the joints in `safe` go to the safe torque at detection and reach 0 through the
/// rate limit, and the others are never safe.
fn assert_safe(
    config: &Config,
    detected: u64,
    out: &[exo_control::frames::TorqueFrame],
    safe: &[usize],
) {
    let d = detected as usize;
    let step = config.safety.rate_limit[0] * exo_control::DT;
    for j in 0..4 {
        let is_safe = out[d].mode[j] == JointMode::Safe.code();
        assert_eq!(
            is_safe,
            safe.contains(&j),
            "joint {j} at detection: {:?}",
            out[d]
        );
    }
    for w in out[d..].windows(2) {
        for j in safe {
            assert!((w[1].torque[*j] - w[0].torque[*j]).abs() <= step + 1e-5);
        }
    }
    let bound = safe
        .iter()
        .map(|j| (out[d.saturating_sub(1)].torque[*j].abs() / step).ceil() as usize)
        .max()
        .unwrap_or(0);
    for j in safe {
        assert_eq!(out[d + bound + 1].torque[*j], 0.0, "joint {j} not at zero");
    }
}

fn config() -> Config {
    let mut c = Config::default();
    // Impedance compensation on every joint, so there is torque to take away.
    c.compensation.left_hip.impedance.enabled = true;
    c.compensation.left_knee.impedance.enabled = true;
    c.compensation.right_hip.impedance.enabled = true;
    c.compensation.right_knee.impedance.enabled = true;
    c
}

#[test]
fn a_stuck_frf_on_a_moving_leg_puts_that_leg_on_the_safe_torque() {
    let c = config();
    let (d, out) = run_with(&c, |f, at| f.frf_heel[0] = at.frf_heel[0]);
    // The first frozen frame equals the onset's: counting starts with the second.
    assert_eq!(d, Some(u64::from(c.plausibility.frf_stuck_frames)));
    assert_safe(&c, d.unwrap(), &out, &[0, 1]);
}

#[test]
fn a_frozen_encoder_on_a_moving_joint_puts_that_joint_on_the_safe_torque() {
    let c = config();
    let (d, out) = run_with(&c, |f, at| f.angle[1] = at.angle[1]);
    assert_eq!(d, Some(u64::from(c.plausibility.encoder_frozen_frames)));
    assert_safe(&c, d.unwrap(), &out, &[1]);
}

#[test]
fn a_frozen_stream_puts_every_joint_on_the_safe_torque() {
    let c = config();
    let (d, out) = run_with(&c, |f, at| {
        *f = SensorFrame {
            seq: f.seq,
            tick: f.tick,
            ..*at
        }
    });
    assert_eq!(d, Some(u64::from(c.plausibility.stream_frozen_frames)));
    assert_safe(&c, d.unwrap(), &out, &[0, 1, 2, 3]);
}

#[test]
fn still_joints_unloaded_feet_and_no_tachometer_are_never_judged() {
    let c = config();
    // Still: every reading frozen, velocity zero.
    let (d, _) = run_with(&c, |f, at| {
        *f = SensorFrame {
            seq: f.seq,
            tick: f.tick,
            velocity: [0.0; 4],
            ..*at
        }
    });
    assert_eq!(d, None);
    // A foot in the air reads exactly 0 on a moving leg.
    let (d, _) = run_with(&c, |f, _| {
        f.frf_heel[0] = 0.0;
        f.frf_toe[0] = 0.0;
    });
    assert_eq!(d, None);
    // No tachometer: nothing reads as moving, so a frozen angle is not judged.
    let (d, _) = run_with(&c, |f, at| {
        f.velocity_measured = 0;
        f.angle[1] = at.angle[1];
    });
    assert_eq!(d, None);
}

#[test]
fn a_reading_judged_stuck_stays_so_while_the_wearer_pauses_and_recovers_when_it_moves() {
    let c = config();
    let mut rig = Rig::new(&c);
    let mut noise = 3;
    let mut stuck = None;
    let mut flags = Vec::new();
    for t in 0..1400u64 {
        let mut f = moving(t, &mut noise);
        if (1000..1300).contains(&t) {
            let v = *stuck.get_or_insert(f.frf_toe[1]);
            f.frf_toe[1] = v;
            if (1100..1200).contains(&t) {
                f.velocity = [0.0; 4];
            }
        }
        flags.push(FaultFlags(rig.step(&f).faults).contains(Fault::Implausible));
    }
    assert!(
        flags[1060] && flags[1150] && flags[1299],
        "judged, and kept through the pause"
    );
    assert!(!flags[1300], "a changed reading is plausible again");
}

#[test]
fn every_plausibility_threshold_is_validated_with_its_field() {
    for (field, set) in [
        (
            "plausibility.moving_velocity",
            (|c: &mut Config| c.plausibility.moving_velocity = 0.0) as fn(&mut Config),
        ),
        ("plausibility.moving_velocity", |c| {
            c.plausibility.moving_velocity = f32::NAN
        }),
        ("plausibility.frf_stuck_frames", |c| {
            c.plausibility.frf_stuck_frames = 1
        }),
        ("plausibility.encoder_frozen_frames", |c| {
            c.plausibility.encoder_frozen_frames = 0
        }),
        ("plausibility.stream_frozen_frames", |c| {
            c.plausibility.stream_frozen_frames = 100_000
        }),
    ] {
        let mut c = Config::default();
        set(&mut c);
        let e = c.validate().expect_err(field);
        assert_eq!(e.field.path, field);
        assert!(matches!(
            e.kind,
            ConfigErrorKind::PlausibilityOutOfRange | ConfigErrorKind::NotFinite
        ));
    }
    assert!(Config::default().validate().is_ok());
}
