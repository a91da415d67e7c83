//! One physics tick of the walk as `exo sim walk` runs it, without transport and logging: the
//! wearer's plan, motor control and muscles, the stabiliser, the compliant contacts and one
//! rapier step of the nine-DOF multibody (pelvis on a planar root, hips, knees, ankles).
//! `physics_step_walk` is the whole tick; `physics_mujoco` (its own bench) compares the body's
//! step alone with MuJoCo's of the same body.

use criterion::{Criterion, criterion_group, criterion_main};
use exo_sim::run::Headless;
use exo_sim::scenario::{Scenario, ScenarioOptions};

fn bench(c: &mut Criterion) {
    let scenario = Scenario::named("walk", &ScenarioOptions::default()).expect("walk");
    let mut h = Headless::new(&scenario, Vec::new()).expect("headless walk");
    // Into the gait's steady rhythm first.
    for _ in 0..3000 {
        h.step();
    }
    c.bench_function("physics_step_walk", |b| b.iter(|| h.step()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
