//! Issue 3 / Aguirre-Ollinger et al. 2010 §9: the admittance + emulated inertia compensation stack, running inside
//! `Controller::step` (task Standby), coupled to a simulated 1-DOF leg, raises the leg's
//! free-swing frequency when `I_c < 0`.
//!
//! The "leg" is a plain ODE: Aguirre-Ollinger et al. 2010 §7.3 exoskeleton (I_m + I_s + I_arm) rigidly coupled
//! to the human shank (I_h, b_h, k_h about its rest angle), integrated at 1 kHz with 10
//! sub-steps. The sensor frame carries the knee angle (16-bit-per-turn encoder) and the torque
//! the leg applies to the exoskeleton, `τ_int = τ_h − (I_h θ̈ + b_h θ̇ + k_h (θ − θ_rest))`,
//! with `τ_h = 0`: the leg is released from 0.3 rad off rest and swings freely.

use exo_control::compensation::CompensationConfig;
use exo_control::compensation::inertia::inertia_gain_bound;
use exo_control::config::{ConfigErrorKind, TorqueSensorLocation};
use exo_control::frames::{Joint, SensorFrame, Task};
use exo_control::{Config, Controller};

const I_M: f64 = 0.0059;
const I_S: f64 = 0.0091;
const I_ARM: f64 = 0.185;
const I_H: f64 = 0.26;
const B_H: f64 = 2.0;
const K_H: f64 = 11.0;
/// Knee rest angle of the seated, relaxed shank, rad (inside the safety envelope's range).
const REST: f64 = 1.2;
const RELEASE: f64 = 0.3;
const DT: f64 = 1e-3;
const TICKS: usize = 6000;

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    /// Controller off: the wearer moves the bare exoskeleton hardware.
    Passive,
    /// Admittance control with inertia compensation gain `I_c`.
    Admittance(f32),
}

/// Admittance and inertia compensation on both knees with `I_c = ic`, the torque sensor where
/// `sensor` says, and the test leg's damping B_H stated as the wearer's least damping (the
/// bound on `I_c` depends on both).
fn config(ic: f32, sensor: Sensor) -> Config {
    let mut c = Config::default();
    c.device.torque_sensor = match sensor {
        Sensor::Cuff => TorqueSensorLocation::Cuff,
        Sensor::Drive => TorqueSensorLocation::DriveSide,
    };
    let mut comp = CompensationConfig::default();
    for jc in [&mut comp.left_knee, &mut comp.right_knee] {
        jc.admittance.enabled = true;
        jc.inertia.enabled = true;
        jc.inertia.gain = ic;
        jc.inertia.min_wearer_damping = B_H as f32;
    }
    c.compensation = comp;
    c
}

struct Run {
    /// Knee angle minus rest, rad, one per tick.
    angle: Vec<f64>,
    max_admittance_torque: f32,
    /// Largest tick-to-tick change of the commanded knee torque over the last second, N m.
    late_torque_step: f32,
    max_filtered_acceleration: f32,
}

/// Where the torque sensor sits.
#[derive(Clone, Copy, PartialEq)]
enum Sensor {
    /// Between wearer and exoskeleton (our conventions, port P): it reads the leg's reaction.
    Cuff,
    /// Between drive and arm (Aguirre-Ollinger et al. 2010's port S): it reads the arm's and the leg's reaction.
    Drive,
}

fn simulate(mode: Mode) -> Run {
    simulate_with(mode, Sensor::Cuff)
}

fn simulate_with(mode: Mode, sensor: Sensor) -> Run {
    let mut controller = match mode {
        Mode::Passive => None,
        Mode::Admittance(ic) => Some(Controller::new(&config(ic, sensor)).expect("valid config")),
    };
    let j_exo = I_M + I_S + I_ARM;
    let (mut th, mut w, mut acc) = (REST + RELEASE, 0.0f64, 0.0f64);
    let mut u = 0.0f64;
    let quantum = 2.0 * std::f64::consts::PI / 65536.0;
    let mut run = Run {
        angle: Vec::new(),
        max_admittance_torque: 0.0,
        late_torque_step: 0.0,
        max_filtered_acceleration: 0.0,
    };
    for k in 0..TICKS {
        let behind = match sensor {
            Sensor::Cuff => I_H,
            Sensor::Drive => I_ARM + I_H,
        };
        let tau_int = -(behind * acc + B_H * w + K_H * (th - REST));
        if let Some(c) = controller.as_mut() {
            let knee = ((th / quantum).round() * quantum) as f32;
            let frame = SensorFrame {
                seq: k as u64 + 1,
                tick: k as u64 + 1,
                angle: [1.5, knee, 1.5, REST as f32],
                interaction_torque: [0.0, tau_int as f32, 0.0, 0.0],
                task: Task::Standby.code(),
                ..SensorFrame::default()
            };
            let out = c.step(&frame);
            let next = f64::from(out.torque[Joint::LeftKnee as usize]);
            if k >= TICKS - 1000 {
                run.late_torque_step = run.late_torque_step.max((next - u).abs() as f32);
            }
            u = next;
            let d = c.diagnostics();
            let j = Joint::LeftKnee as usize;
            // With admittance on, the compensator acts through the model input (Fig. 10).
            assert_eq!(d.inertia[j], 0.0);
            run.max_admittance_torque = run.max_admittance_torque.max(d.admittance[j].abs());
            run.max_filtered_acceleration = run
                .max_filtered_acceleration
                .max(d.acceleration_filtered[j].abs());
        }
        let h = DT / 10.0;
        for _ in 0..10 {
            acc = (u - B_H * w - K_H * (th - REST)) / (j_exo + I_H);
            w += h * acc;
            th += h * w;
        }
        run.angle.push(th - REST);
    }
    run
}

/// Free-swing analysis of a decaying oscillation `x`, using the half-cycles whose peak is above
/// `floor` rad: `(damped frequency, undamped natural frequency)`, Hz. The damped frequency comes
/// from the zero crossings, the damping ratio from the logarithmic decrement of successive
/// half-cycle peaks, and `f_n = f_d / √(1 − ζ²)` (free vibration of a second-order system).
fn swing_frequencies(x: &[f64], floor: f64) -> (f64, f64) {
    let mut crossings = Vec::new();
    let mut peaks = Vec::new();
    let mut peak = 0.0f64;
    for k in 1..x.len() {
        peak = peak.max(x[k].abs());
        if x[k - 1].signum() != x[k].signum() && x[k] != 0.0 {
            // Linear interpolation of the crossing time.
            let t = (k - 1) as f64 + x[k - 1].abs() / (x[k - 1] - x[k]).abs();
            crossings.push(t * DT);
            peaks.push(peak);
            peak = 0.0;
            if *peaks.last().unwrap_or(&0.0) < floor {
                break;
            }
        }
    }
    // peaks[i] is the peak of the half-cycle ending at crossings[i]; peaks[0] is the release.
    let n = crossings.len().min(peaks.len()) - 1;
    assert!(n >= 2, "too few half-cycles: {crossings:?} {peaks:?}");
    let f_d = (n - 1) as f64 / (2.0 * (crossings[n - 1] - crossings[0]));
    let half_decrements: Vec<f64> = (1..n).map(|i| (peaks[i] / peaks[i + 1]).ln()).collect();
    let delta = 2.0 * half_decrements.iter().sum::<f64>() / half_decrements.len() as f64;
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    (f_d, f_d / (1.0 - zeta * zeta).sqrt())
}

/// Damped frequency of a rigid second-order leg of inertia `j`, Hz.
fn rigid_damped_frequency(j: f64) -> f64 {
    (K_H / j - (B_H / (2.0 * j)).powi(2)).sqrt() / (2.0 * std::f64::consts::PI)
}

#[test]
fn inertia_compensation_raises_the_free_swing_frequency() {
    let passive = simulate(Mode::Passive);
    let baseline = simulate(Mode::Admittance(0.0));
    let assist = simulate(Mode::Admittance(-0.125));

    let floor = 2e-3;
    let (f_passive, _) = swing_frequencies(&passive.angle, floor);
    let (f_baseline, n_baseline) = swing_frequencies(&baseline.angle, floor);
    let (f_assist, n_assist) = swing_frequencies(&assist.angle, floor);
    let f_leg = rigid_damped_frequency(I_H);
    println!(
        "free-swing frequency: unaided leg {f_leg:.3} Hz (analytic), bare exoskeleton {f_passive:.3} Hz, \
         admittance I_c = 0: {f_baseline:.3} Hz, I_c = -0.125: {f_assist:.3} Hz; \
         natural frequency I_c = 0: {n_baseline:.3} Hz, I_c = -0.125: {n_assist:.3} Hz"
    );

    // The bare hardware swings as the rigid 0.46 kg m² pendulum (checks the test ODE itself).
    let f_rigid = rigid_damped_frequency(I_M + I_S + I_ARM + I_H);
    assert!(
        (f_passive / f_rigid - 1.0).abs() < 0.02,
        "{f_passive} vs {f_rigid}"
    );
    // Admittance with I_c = 0: the wearer feels Ī = 0.035 kg m² instead of 0.2 (the sensor is at
    // the cuff, so the arm is masked too): the leg swings like a 0.295 kg m² pendulum.
    let f_model = rigid_damped_frequency(0.035 + I_H);
    assert!(
        (f_baseline / f_model - 1.0).abs() < 0.05,
        "{f_baseline} vs {f_model}"
    );
    assert!(
        f_baseline < f_leg,
        "the virtual inertia still slows the leg"
    );
    // Emulated inertia compensation: higher than with I_c = 0, and higher than the unaided leg
    // (the paper's aim: an assisted natural frequency above the unaided one).
    assert!(f_assist > 1.2 * f_baseline, "{f_assist} vs {f_baseline}");
    assert!(f_assist > f_leg, "{f_assist} vs unaided {f_leg}");
    assert!(n_assist > 1.2 * n_baseline, "{n_assist} vs {n_baseline}");
    let n_model = (K_H / (0.035 + I_H)).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(
        (n_baseline / n_model - 1.0).abs() < 0.05,
        "{n_baseline} vs {n_model}"
    );

    // The stack really ran inside the controller and stayed bounded; the swing decays.
    for r in [&baseline, &assist] {
        assert!(r.max_admittance_torque > 0.5 && r.max_admittance_torque < 20.0);
        let tail = r.angle[TICKS - 500..]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(tail < 0.02, "swing did not decay: {tail}");
    }
    assert!(assist.max_filtered_acceleration > 0.1);
}

/// Issue 8 (H-COMP-1): the paper's largest gain, −0.24 kg m², oscillated in this loop with the
/// sensor at the cuff; the bound for that location and this leg's damping refuses it, and the
/// most negative gain the bound allows still gives a decaying swing in closed loop (the bound
/// comes from the linear analysis of docs/control/stability.md; this loop adds the clamps,
/// f32 and the quantised encoder).
#[test]
fn the_inertia_gain_bound_refuses_the_oscillating_gain_and_its_edge_is_stable() {
    let e = Controller::new(&config(-0.24, Sensor::Cuff)).expect_err("beyond the cuff bound");
    assert_eq!(e.kind, ConfigErrorKind::InertiaGainOutOfRange, "{e}");
    assert_eq!(e.field.to_string(), "compensation.left_knee.inertia.gain");
    for (sensor, location) in [
        (Sensor::Cuff, TorqueSensorLocation::Cuff),
        (Sensor::Drive, TorqueSensorLocation::DriveSide),
    ] {
        let edge = inertia_gain_bound(location, B_H as f32);
        let run = simulate_with(Mode::Admittance(edge), sensor);
        let tail = run.angle[TICKS - 500..]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        println!("{location:?}: I_c = {edge:.4} (the bound), last 0.5 s |swing| {tail:.4} rad");
        assert!(tail < 0.02, "swing at the bound did not decay: {tail}");
        assert!(run.late_torque_step < 1.5, "{}", run.late_torque_step);
    }
}

/// The loop through the torque sensor (the actuator's own torque reappears in the model input
/// within a tick) must be stable also when the sensor sits between drive and arm, as in Aguirre-Ollinger et al. 2010 (docs/control/admittance.md, "Choosing the weights").
/// With the sensor there the wearer also feels the arm: Ī + I_arm + I_h at I_c = 0.
#[test]
fn admittance_stack_is_stable_with_the_sensor_behind_the_drive() {
    let baseline = simulate_with(Mode::Admittance(0.0), Sensor::Drive);
    let assist = simulate_with(Mode::Admittance(-0.125), Sensor::Drive);
    let (f_baseline, _) = swing_frequencies(&baseline.angle, 2e-3);
    let (f_assist, _) = swing_frequencies(&assist.angle, 2e-3);
    println!("sensor at the drive: I_c = 0: {f_baseline:.3} Hz, I_c = -0.125: {f_assist:.3} Hz");
    let f_model = rigid_damped_frequency(0.035 + I_ARM + I_H);
    assert!(
        (f_baseline / f_model - 1.0).abs() < 0.05,
        "{f_baseline} vs {f_model}"
    );
    assert!(f_assist > 1.1 * f_baseline, "{f_assist} vs {f_baseline}");
    for r in [&baseline, &assist] {
        let tail = r.angle[TICKS - 500..]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(tail < 0.02, "swing did not decay: {tail}");
        // No chatter: an unstable sensor loop grows into a torque alternating every tick up to
        // the 20 N m clamp. What remains is the encoder: with the compliant-drive gains one
        // count flip moves the torque by k[0] L[0] q + k[1] L[1] q = 0.82 N m
        // (docs/control/admittance.md, "Choosing the weights").
        assert!(
            r.late_torque_step < 1.5,
            "torque steps {} N m per tick",
            r.late_torque_step
        );
    }
}
