//! Property tests whose oracle is the safety monitor (issue 8): over at least 10⁶ ticks of
//! random but physically consistent traces (sitting, rising, sitting back mid-rise, standing
//! still, walking, stopping, stumbling, climbing stairs and standing at the top, and sensor
//! dropouts, for wearers of 50–100 kg in every task), the task sequences never trigger the
//! monitor, and every commanded torque is finite and inside its torque and rate limits.
//!
//! The traces come from `common::wearer` (normative gait, smooth postures, weight-consistent
//! floor reaction forces); each case is one script of activities. The monitor is a second line
//! of defence: in normal use it must stay silent, so a latch here is a sequence defect.

mod common;
use common::wearer::{Activity, Pose, Wearer, frame_of};
use exo_control::frames::{JOINTS, MonitorCode, Task};
use exo_control::{Config, Controller, DT};
use proptest::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Ticks run over all cases of this file.
static TICKS: AtomicU64 = AtomicU64::new(0);

/// One random choice of an activity (kind, two parameters in [0, 1), a flag).
type Choice = (u8, f32, f32, bool);

/// A sensor dropout: start (fraction of the trace), length, kind.
type Dropout = (f32, u16, u8);

fn lerp(a: f32, b: f32, x: f32) -> f32 {
    a + (b - a) * x
}

/// The activities of a script for `task`, from random choices; each starts where the last
/// ended (seated or standing).
fn activities(task: Task, choices: &[Choice], seated: bool) -> Vec<Activity> {
    let mut out = Vec::new();
    let mut seated = seated;
    for &(kind, a, b, flag) in choices {
        let next = if seated {
            match kind % 3 {
                0 => Activity::Sit(lerp(0.5, 3.0, a)),
                _ => Activity::StandUp {
                    seconds: lerp(1.5, 2.5, a),
                    sit_back: flag.then_some(lerp(0.2, 0.8, b)),
                },
            }
        } else {
            let walk_cycle = if task == Task::WalkSupport {
                lerp(1.6, 2.2, b)
            } else {
                lerp(1.0, 1.25, b)
            };
            match (task, kind % 4) {
                (Task::StandUp, 0 | 1) | (Task::Standby, 0) => Activity::SitDown(lerp(1.5, 2.5, a)),
                (Task::Stairs, 0 | 1) => Activity::Stairs {
                    steps: 2 + (a * 5.0) as u32,
                    cycle: lerp(1.2, 1.5, b),
                },
                (_, 0 | 1) => Activity::Walk {
                    steps: 2 + (a * 7.0) as u32,
                    cycle: walk_cycle,
                    stumble: flag.then_some(1 + (a * 2.0) as u32),
                },
                _ => Activity::Stand {
                    hip: lerp(0.0, 0.15, a),
                    seconds: lerp(0.5, 3.0, b),
                },
            }
        };
        seated = match next {
            Activity::Sit(_) => true,
            Activity::SitDown(_) => true,
            Activity::StandUp { sit_back, .. } => sit_back.is_some(),
            _ => false,
        };
        out.push(next);
    }
    out
}

/// Runs a script; returns the first failure.
fn run(
    task: Task,
    mass: f32,
    choices: &[Choice],
    dropouts: &[Dropout],
    seed: u64,
) -> Result<(), String> {
    let config = Config::for_body_mass(mass);
    let mut controller = Controller::new(&config).map_err(|e| e.to_string())?;
    let seated = task == Task::StandUp;
    let mut wearer = if seated {
        Wearer::seated(mass)
    } else {
        Wearer::standing(mass)
    };
    let mut poses: Vec<Pose> = Vec::new();
    for a in activities(task, choices, seated) {
        poses.extend(wearer.perform(a));
    }
    let n = poses.len();
    let mut rng = seed | 1;
    let mut noise = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        // Sum of uniforms: roughly Gaussian, σ ≈ 1.
        let u = |r: u64| (r >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
        (u(rng) + u(rng.rotate_left(21)) + u(rng.rotate_left(42))) * 2.0
    };
    let limit = config.safety.torque_limit;
    let step = config.safety.rate_limit.map(|r| r * DT);
    let mut last = [0.0f32; JOINTS];
    for (k, pose) in poses.iter().enumerate() {
        let mut frame = frame_of(pose, task, &mut noise);
        frame.seq = k as u64 + 1;
        frame.tick = k as u64 + 1;
        let dropout = dropouts.iter().find(|(start, len, _)| {
            let s = (start * n as f32) as usize;
            k >= s && k < s + usize::from(*len)
        });
        let out = match dropout.map(|d| d.2 % 3) {
            Some(0) => controller.stale_tick(),
            Some(1) => {
                frame.frf_toe[0] = f32::NAN;
                controller.step(&frame)
            }
            Some(_) => {
                frame.angle[3] = f32::INFINITY;
                controller.step(&frame)
            }
            None => controller.step(&frame),
        };
        for j in 0..JOINTS {
            let t = out.torque[j];
            // The one faster change the envelope makes: an extension torque dropping to the
            // extension cap inside the joint's band (H-EXT-1).
            let in_band =
                frame.angle[j] <= config.safety.full_extension[j] + config.safety.extension_band[j];
            if !(t.is_finite()
                && t.abs() <= limit[j] + 1e-4
                && common::within_rate(last[j], t, step[j] + 1e-4, in_band))
            {
                return Err(format!("tick {k}: torque {:?} after {last:?}", out.torque));
            }
        }
        last = out.torque;
        let code = controller.monitor();
        if code != MonitorCode::None {
            let d = controller.diagnostics();
            return Err(format!(
                "tick {k} of {n}: the monitor latched {code:?} (task {task:?}, {mass} kg); pose \
                 {pose:?}; phase {:?} mode {:?} commanded {:?} assist {:?} tracking {:?}",
                d.phase, d.mode, d.commanded, d.assist, d.tracking
            ));
        }
    }
    TICKS.fetch_add(n as u64, Ordering::Relaxed);
    Ok(())
}

fn task() -> impl Strategy<Value = Task> {
    prop::sample::select(vec![
        Task::Walk,
        Task::StandUp,
        Task::Stairs,
        Task::WalkSupport,
        Task::Standby,
    ])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    #[test]
    fn the_sequences_never_trigger_the_monitor_in_normal_use(
        task in task(),
        mass in 50.0f32..100.0,
        choices in prop::collection::vec((any::<u8>(), 0.0f32..1.0, 0.0f32..1.0, any::<bool>()), 4..10),
        dropouts in prop::collection::vec((0.0f32..1.0, 1u16..40, any::<u8>()), 0..3),
        seed in any::<u64>(),
    ) {
        if let Err(e) = run(task, mass, &choices, &dropouts, seed) {
            prop_assert!(false, "{}", e);
        }
    }
}

/// Runs after the property test in the same binary only by name order, so it checks the
/// count itself: the same number of cases is run again if the counter is short.
#[test]
fn at_least_a_million_ticks_are_checked() {
    // The property test above may run before or after this one; run a fixed, seeded batch
    // here so the figure holds regardless, and report both.
    let mut ticks = 0u64;
    let mut k = 0u64;
    let tasks = [
        Task::Walk,
        Task::StandUp,
        Task::Stairs,
        Task::WalkSupport,
        Task::Standby,
    ];
    while ticks < 1_000_000 {
        let task = tasks[(k % 5) as usize];
        let x = |i: u64| ((k * 7919 + i * 104_729) % 1000) as f32 / 1000.0;
        let choices: Vec<Choice> = (0..8)
            .map(|i| ((k + i) as u8, x(i), x(i + 11), (k + i).is_multiple_of(3)))
            .collect();
        let before = TICKS.load(Ordering::Relaxed);
        run(
            task,
            50.0 + 50.0 * x(99),
            &choices,
            &[(x(5), 20, k as u8)],
            k,
        )
        .unwrap_or_else(|e| panic!("seeded case {k}: {e}"));
        ticks += TICKS.load(Ordering::Relaxed) - before;
        k += 1;
    }
    println!(
        "{ticks} ticks in {k} seeded scripts; {} ticks in all, property cases included",
        TICKS.load(Ordering::Relaxed)
    );
}
