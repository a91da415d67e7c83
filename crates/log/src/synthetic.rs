//! A deterministic synthetic run with metrics that can be computed by hand: for tests of the
//! review, for the writer benchmark, and to try `exo review` and the Foxglove layout without a
//! simulator. It is not a model of walking; every signal is chosen so that its metric is exact.
//!
//! Per tick k (t = k ms):
//! * angles: hips `HIP_AMPLITUDE · sin(2π · HIP_HZ · t)`, knees `KNEE_AMPLITUDE · sin(2π ·
//!   KNEE_HZ · t)`, the right leg half a period behind; velocities are the exact derivatives.
//!   `HIP_HZ` = 10/3 Hz makes the 0.15 s window of Aguirre-Ollinger et al. 2010 eq (23) half a period, so
//!   Ω_h = √2·π·A·f exactly (eq (22)).
//! * phases: each leg repeats `phase1` for `P1_TICKS` then `phase2` until `CYCLE_TICKS`; the
//!   right leg is `CYCLE_TICKS / 2` later.
//! * muscle torque (truth), constant per phase: hip `HIP_TORQUE[p]`, knee `KNEE_TORQUE[p]`,
//!   scaled by `ASSIST_SCALE` when assisted, so effort and activation levels are exact.
//! * fault `torque_limited` on ticks `FAULT_START..FAULT_END` of every cycle.
//! * sensors: the angles and velocities with a small deterministic noise, FRF from the phase.

use crate::event::{Event, derive_events};
use crate::{LogError, LogStats, LogWriter, RunMetadata};
use exo_frames::{
    DiagnosticsFrame, Fault, JOINTS, Joint, JointMode, Phase, SensorFrame, Task, TorqueFrame,
    TruthFrame,
};
use exo_runtime::synthetic::Pose;
use std::f64::consts::PI;
use std::path::Path;

/// Hip swing frequency, Hz.
pub const HIP_HZ: f64 = 10.0 / 3.0;
/// Knee swing frequency, Hz.
pub const KNEE_HZ: f64 = 1.0;
/// Hip amplitude, rad.
pub const HIP_AMPLITUDE: f64 = 0.3;
/// Knee amplitude, rad.
pub const KNEE_AMPLITUDE: f64 = 0.5;
/// Ticks of one phase cycle.
pub const CYCLE_TICKS: u64 = 1000;
/// Ticks of `phase1` at the start of each cycle.
pub const P1_TICKS: u64 = 400;
/// Hip muscle torque in phase1 and phase2, N m.
pub const HIP_TORQUE: [f32; 2] = [3.0, -2.0];
/// Knee muscle torque in phase1 and phase2, N m.
pub const KNEE_TORQUE: [f32; 2] = [-1.0, 0.5];
/// Muscle torque scale of an assisted run.
pub const ASSIST_SCALE: f32 = 0.5;
/// First tick of the cycle with `torque_limited` set.
pub const FAULT_START: u64 = 100;
/// End (exclusive) of the fault window in each cycle.
pub const FAULT_END: u64 = 110;

/// Phase of each leg at tick k: 0 = phase1, 1 = phase2.
pub fn phase_index(k: u64) -> [usize; 2] {
    let left = k % CYCLE_TICKS;
    let right = (k + CYCLE_TICKS / 2) % CYCLE_TICKS;
    [
        usize::from(left >= P1_TICKS),
        usize::from(right >= P1_TICKS),
    ]
}

fn joint_signal(j: Joint, t: f64) -> (f64, f64) {
    let (a, f) = if j.is_hip() {
        (HIP_AMPLITUDE, HIP_HZ)
    } else {
        (KNEE_AMPLITUDE, KNEE_HZ)
    };
    let lag = if j.leg() == exo_frames::Leg::Right {
        0.5 / f
    } else {
        0.0
    };
    let w = 2.0 * PI * f;
    let x = w * (t - lag);
    (a * x.sin(), a * w * x.cos())
}

/// The four frames of tick `k`.
pub fn frames(k: u64, assist: bool) -> (SensorFrame, TorqueFrame, DiagnosticsFrame, TruthFrame) {
    let t = k as f64 * 1e-3;
    let phases = phase_index(k);
    let phase_codes = phases.map(|p| if p == 0 { Phase::P1 } else { Phase::P2 }.code());
    let scale = if assist { ASSIST_SCALE } else { 1.0 };
    let mut angle = [0f32; JOINTS];
    let mut velocity = [0f32; JOINTS];
    let mut muscle = [0f32; JOINTS];
    for j in Joint::ALL {
        let (x, v) = joint_signal(j, t);
        angle[j as usize] = x as f32;
        velocity[j as usize] = v as f32;
        let p = phases[j.leg() as usize];
        muscle[j as usize] = scale
            * if j.is_hip() {
                HIP_TORQUE[p]
            } else {
                KNEE_TORQUE[p]
            };
    }
    // Deterministic sensor noise (±0.5 mrad), as an encoder would show.
    let noise = |j: usize| {
        let h = (k.wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9))
            >> 40;
        (h as f32 / (1u64 << 24) as f32 - 0.5) * 1e-3
    };
    let in_fault = (FAULT_START..FAULT_END).contains(&(k % CYCLE_TICKS));
    let faults = if in_fault {
        Fault::TorqueLimited.bit()
    } else {
        0
    };
    let applied: [f32; JOINTS] =
        core::array::from_fn(|j| 0.2 * muscle[j] * if assist { 1.0 } else { 0.0 });
    // The sensor frame through the one frame builder (exo_runtime::synthetic).
    let sensor = Pose {
        angle: core::array::from_fn(|j| angle[j] + noise(j)),
        velocity: core::array::from_fn(|j| velocity[j] + 10.0 * noise(j + 4)),
        velocity_measured: 0,
        torque: core::array::from_fn(|j| muscle[j] - applied[j] + noise(j + 8)),
        heel: phases.map(|p| if p == 0 { 420.0 } else { 60.0 }),
        toe: phases.map(|p| if p == 0 { 150.0 } else { 650.0 }),
    }
    .frame(Task::Walk.code(), k, k);
    let modes = [
        JointMode::Active.code(),
        JointMode::Free.code(),
        JointMode::Active.code(),
        JointMode::Free.code(),
    ];
    let torque = TorqueFrame {
        seq: k,
        tick: k,
        torque: applied,
        faults,
        task: Task::Walk.code(),
        phase: phase_codes,
        mode: modes,
        reserved: [0; 5],
    };
    let diagnostics = DiagnosticsFrame {
        seq: k,
        tick: k,
        assist: applied,
        requested: applied,
        commanded: applied,
        velocity: sensor.velocity,
        observer_angle: sensor.angle,
        observer_velocity: velocity,
        reference_angle: angle,
        reference_velocity: velocity,
        phase_ticks: phases.map(|p| if p == 0 { (k % CYCLE_TICKS) as u32 } else { 0 }),
        faults,
        task: Task::Walk.code(),
        requested_task: Task::Walk.code(),
        phase: phase_codes,
        mode: modes,
        ..DiagnosticsFrame::default()
    };
    let truth = TruthFrame {
        seq: k,
        tick: k,
        angle,
        velocity,
        muscle_torque: muscle,
        applied_torque: applied,
        exo_passive_torque: core::array::from_fn(|j| -0.1 * velocity[j]),
        contact_heel: sensor.frf_heel,
        contact_toe: sensor.frf_toe,
        stabiliser_force: [0.0, 50.0],
        pelvis_position: [1.2 * t as f32, 0.9],
        trunk_pitch: 0.05,
        stabiliser_torque: 0.0,
        ..TruthFrame::default()
    };
    (sensor, torque, diagnostics, truth)
}

/// Writes `ticks` ticks of the synthetic run, with the events derived by [`derive_events`] and
/// one lockstep miss at `ticks × 7 / 10` (for runs of at least 10 ticks).
pub fn write(path: &Path, ticks: u64, assist: bool) -> Result<LogStats, LogError> {
    let meta = RunMetadata {
        scenario: "synthetic".into(),
        assist,
        seed: 0,
        profile_toml: String::new(),
        extra: vec![("generator".into(), "exo_log::synthetic".into())],
    };
    let w = LogWriter::create(path, &meta)?;
    let mut prev: Option<TorqueFrame> = None;
    for k in 0..ticks {
        let (s, t, d, x) = frames(k, assist);
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&x);
        for e in derive_events(prev.as_ref(), &t) {
            w.event(&e);
        }
        if ticks >= 10 && k == ticks * 7 / 10 {
            w.event(&Event::LockstepMiss {
                tick: k,
                expected_seq: k,
                got_seq: None,
                reason: "synthetic: torque frame not received within 50 ms".into(),
            });
        }
        prev = Some(t);
    }
    w.finish()
}
