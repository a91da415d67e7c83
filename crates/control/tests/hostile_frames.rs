//! Issue 11: hostile frames through `Controller::step`. Over a million frames (random bytes
//! reinterpreted as a `SensorFrame`, NaN, ±inf, extremes, subnormals, out-of-order, repeated
//! and wrapping `seq`, unknown task codes, stale ticks between them) in several
//! configurations: not one panic, and every commanded torque is finite, within its joint's
//! torque limit, and within the rate limit of the previous tick's command.
//!
//! The generator is a seeded SplitMix64, so a failure names the configuration, the frame index
//! and the frame, and reproduces.

use exo_control::frames::FromBytes;
use exo_control::frames::{JOINTS, SensorFrame, TorqueFrame};
use exo_control::{Config, Controller, DT};

/// Frames per configuration; four configurations give 1.2 × 10⁶ frames.
const FRAMES: usize = 300_000;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

/// Values no sensor should send.
const SPECIAL: [f32; 12] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1e-45, // subnormal
    -0.0,
    1e30,
    -1e30,
    1e-30,
    -f32::NAN,
];

/// A plausible frame (angles, velocities, torques and FRF in range), the controller's bread
/// and butter, so the state machines get going between the hostile ones.
fn plausible(rng: &mut Rng, seq: u64) -> SensorFrame {
    let mut f = SensorFrame {
        seq,
        tick: seq,
        task: rng.below(5) as u8,
        velocity_measured: rng.below(16) as u8,
        ..SensorFrame::default()
    };
    for j in 0..JOINTS {
        f.angle[j] = rng.uniform(-0.3, 1.8);
        f.velocity[j] = rng.uniform(-6.0, 6.0);
        f.interaction_torque[j] = rng.uniform(-60.0, 60.0);
    }
    for leg in 0..2 {
        f.frf_heel[leg] = rng.uniform(0.0, 900.0);
        f.frf_toe[leg] = rng.uniform(0.0, 900.0);
    }
    f
}

/// Every f32 field of a frame, mutable.
fn floats(f: &mut SensorFrame) -> Vec<&mut f32> {
    f.angle
        .iter_mut()
        .chain(f.velocity.iter_mut())
        .chain(f.interaction_torque.iter_mut())
        .chain(f.frf_heel.iter_mut())
        .chain(f.frf_toe.iter_mut())
        .collect()
}

/// One hostile frame.
fn hostile(rng: &mut Rng, seq: &mut u64) -> SensorFrame {
    *seq = match rng.below(16) {
        0 => seq.wrapping_sub(rng.below(5)),    // repeated or backward
        1 => seq.wrapping_add(rng.below(1000)), // a gap
        2 => rng.next(),                        // anywhere, incl. near u64::MAX
        _ => seq.wrapping_add(1),
    };
    match rng.below(8) {
        // Random bytes reinterpreted as a frame (every bit pattern is a valid SensorFrame).
        0 => {
            let mut bytes = [0u8; core::mem::size_of::<SensorFrame>()];
            for b in bytes.iter_mut() {
                *b = rng.next() as u8;
            }
            let mut f = SensorFrame::read_from_bytes(&bytes).expect("88 bytes");
            if rng.below(2) == 0 {
                f.seq = *seq;
            }
            f
        }
        // A plausible frame with some fields replaced by special values.
        1..=3 => {
            let mut f = plausible(rng, *seq);
            let n = 1 + rng.below(4);
            for _ in 0..n {
                let mut fields = floats(&mut f);
                let i = rng.below(fields.len() as u64) as usize;
                *fields[i] = SPECIAL[rng.below(SPECIAL.len() as u64) as usize];
            }
            if rng.below(8) == 0 {
                f.task = rng.next() as u8;
            }
            f
        }
        // Extremes of every field at once.
        4 => {
            let mut f = plausible(rng, *seq);
            let v = [f32::MAX, f32::MIN, 1e9, -1e9][rng.below(4) as usize];
            for x in floats(&mut f) {
                *x = v;
            }
            f
        }
        _ => plausible(rng, *seq),
    }
}

/// The configurations: the defaults, and every compensation term on (impedance, admittance
/// with the LQ tracker and observer, emulated inertia), so their filters see the hostile input.
fn configs() -> Vec<(&'static str, Config)> {
    let default = Config::default();
    let mut impedance = Config::default();
    for c in [
        &mut impedance.compensation.left_knee.impedance.enabled,
        &mut impedance.compensation.right_knee.impedance.enabled,
        &mut impedance.compensation.left_hip.impedance.enabled,
        &mut impedance.compensation.right_hip.impedance.enabled,
    ] {
        *c = true;
    }
    let mut admittance = Config::default();
    for knee in [
        &mut admittance.compensation.left_knee,
        &mut admittance.compensation.right_knee,
    ] {
        knee.admittance.enabled = true;
        knee.inertia.enabled = true;
    }
    let mut tight = Config::default();
    tight.safety.rate_limit = [50.0, 20.0, 50.0, 20.0];
    vec![
        ("default", default),
        ("impedance", impedance),
        ("admittance+inertia", admittance),
        ("tight rate limits", tight),
    ]
}

fn check(
    name: &str,
    i: usize,
    c: &Config,
    prev: &[f32; JOINTS],
    out: &TorqueFrame,
    f: &SensorFrame,
) {
    for (j, (&t, &before)) in out.torque.iter().zip(prev).enumerate() {
        let limit = c.safety.torque_limit[j];
        let step = c.safety.rate_limit[j] * DT;
        assert!(
            t.is_finite() && t.abs() <= limit && (t - before).abs() <= step * (1.0 + 1e-5) + 1e-6,
            "{name}, frame {i}, joint {j}: torque {t} after {before} (limit {limit}, step \
             {step}); frame {f:?}"
        );
    }
}

#[test]
fn issue_11_a_million_hostile_frames_give_no_panic_and_only_bounded_finite_torques() {
    let mut total = 0usize;
    let start = std::time::Instant::now();
    for (n, (name, config)) in configs().into_iter().enumerate() {
        let mut controller = Controller::new(&config).expect("valid configuration");
        let mut rng = Rng(0x11_0000 + n as u64);
        let mut seq = 0u64;
        let mut prev = [0.0f32; JOINTS];
        for i in 0..FRAMES {
            let f = hostile(&mut rng, &mut seq);
            let out = if rng.below(32) == 0 {
                controller.stale_tick()
            } else {
                controller.step(&f)
            };
            check(name, i, &config, &prev, &out, &f);
            prev = out.torque;
            total += 1;
        }
    }
    // Measured, not asserted (no timed assertions): shown with --nocapture.
    eprintln!("{total} hostile frames in {:.2?}", start.elapsed());
    assert!(total >= 1_000_000);
}
