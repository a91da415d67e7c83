//! `Controller::step` for both legs, per task, on a realistic pre-generated sensor cycle
//! (`exo_bench::task_cycle`): walk, stand up, stairs, walk support, standby. Default
//! configuration (compensation off, so this is the phase-sequence / tracking / safety cost;
//! `benches/compensation.rs` measures the compensation stack). The budget is 1 ms per tick on
//! the Cortex-M4F; on the host the aim is well under a microsecond.

use criterion::{Criterion, criterion_group, criterion_main};
use exo_bench::task_cycle;
use exo_control::frames::{SensorFrame, Task};
use exo_control::{Config, Controller};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let config = Config::default();
    let mut group = c.benchmark_group("controller_step");
    for task in [
        Task::Walk,
        Task::StandUp,
        Task::Stairs,
        Task::WalkSupport,
        Task::Standby,
    ] {
        let frames = task_cycle(task);
        let mut controller = Controller::new(&config).expect("valid configuration");
        let mut seq = 0u64;
        // Warm up one cycle so the state machine is in its steady rhythm.
        for f in &frames {
            seq += 1;
            controller.step(&SensorFrame {
                seq,
                tick: seq,
                ..*f
            });
        }
        let mut k = 0usize;
        group.bench_function(task.name(), |b| {
            b.iter(|| {
                seq += 1;
                k = (k + 1) % frames.len();
                let f = SensorFrame {
                    seq,
                    tick: seq,
                    ..frames[k]
                };
                black_box(controller.step(black_box(&f)))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
