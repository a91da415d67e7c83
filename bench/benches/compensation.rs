//! Cost of the joint-level compensation stack per 1 ms tick.
//!
//! - `controller_step_full_compensation`: `Controller::step`, task Standby, admittance + emulated
//!   inertia compensation on both knees, virtual impedance compensation on both hips.
//! - `compensation_step_alone`: `Compensation::step` with the same configuration.
//!
//! Inputs are a 1 Hz swing on every joint so the filters, observer and tracker do real work.

use criterion::{Criterion, criterion_group, criterion_main};
use exo_control::compensation::{
    Compensation, CompensationConfig, CompensationInput, CompensationOutput,
};
use exo_control::frames::{JOINTS, SensorFrame, Task};
use exo_control::{Config, Controller};
use std::hint::black_box;

fn stack() -> CompensationConfig {
    let mut c = CompensationConfig::default();
    c.left_hip.impedance.enabled = true;
    c.right_hip.impedance.enabled = true;
    for knee in [&mut c.left_knee, &mut c.right_knee] {
        knee.admittance.enabled = true;
        knee.inertia.enabled = true;
    }
    c
}

fn swing(k: u64) -> ([f32; JOINTS], [f32; JOINTS]) {
    let t = (k % 1000) as f32 * 1e-3;
    let s = (2.0 * core::f32::consts::PI * t).sin();
    (
        [0.3 + 0.2 * s, 1.2 + 0.3 * s, 0.3 - 0.2 * s, 1.2 - 0.3 * s],
        [0.5 * s, -s, -0.5 * s, s],
    )
}

fn bench(c: &mut Criterion) {
    let config = Config {
        compensation: stack(),
        ..Config::default()
    };
    let mut controller = Controller::new(&config).expect("valid configuration");
    let mut seq = 0u64;
    c.bench_function("controller_step_full_compensation", |b| {
        b.iter(|| {
            seq += 1;
            let (angle, torque) = swing(seq);
            let frame = SensorFrame {
                seq,
                tick: seq,
                angle,
                interaction_torque: torque,
                task: Task::Standby.code(),
                ..SensorFrame::default()
            };
            black_box(controller.step(black_box(&frame)))
        })
    });

    let comp_config = stack();
    let mut comp = Compensation::new(&comp_config);
    let mut out = CompensationOutput::default();
    let mut k = 0u64;
    c.bench_function("compensation_step_alone", |b| {
        b.iter(|| {
            k += 1;
            let (angle, interaction_torque) = swing(k);
            let input = CompensationInput {
                angle,
                interaction_torque,
                valid: [true; JOINTS],
                enabled: [true; JOINTS],
                ..CompensationInput::default()
            };
            comp.step(&comp_config, black_box(&input), &mut out);
            black_box(&out);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
