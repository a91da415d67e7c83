//! One rapier physics step of the wearer-in-exoskeleton model (five multibody links on a
//! planar root, contacts at heels and toes), with the walk scenario's wearer torques and
//! stabiliser, as `exo sim walk` steps it each tick (without transport and logging).

use criterion::{Criterion, criterion_group, criterion_main};
use exo_sim::model::{DT, G, Model, URDF};
use exo_sim::scenario::{Kind, Scenario};
use exo_sim::wearer::{passive_torque, tracking_torque};

fn bench(c: &mut Criterion) {
    let scenario = Scenario::new(Kind::Walk, None);
    let mut model = Model::new(URDF, &scenario.world).expect("model");
    let weight = model.total_mass() * G;
    let mut k = 0u64;
    let mut tick = |model: &mut Model| {
        let t = (k % 20_000) as f32 * DT;
        let st = model.state();
        let r = scenario.reference(t);
        let m = tracking_torque(&scenario.wearer, &r, &st.angle, &st.velocity);
        let p = passive_torque(&scenario.wearer, &st.angle);
        let tau = [m[0] + p[0], m[1] + p[1], m[2] + p[2], m[3] + p[3]];
        let (f, ty) = exo_sim::run::stabiliser(
            &scenario.stabiliser,
            &scenario.trunk(t),
            &st,
            weight,
            scenario.world.pelvis[1],
        );
        model.step(&tau, f, ty);
        k += 1;
    };
    // Into the gait's steady rhythm first.
    for _ in 0..2000 {
        tick(&mut model);
    }
    c.bench_function("physics_step_walk", |b| b.iter(|| tick(&mut model)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
