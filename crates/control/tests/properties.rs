//! Property tests: for arbitrary frames (any bit pattern of every field, NaN and ±inf
//! included) and arbitrary sequences (gaps, repeats, missing ticks, task changes), `step` and
//! `stale_tick` never panic and every commanded torque is finite, inside its torque limit and
//! inside the rate limit relative to the previous tick.

mod common;

use exo_control::frames::{JOINTS, SensorFrame, safety_bits};
use exo_control::{Config, Controller, DT};
use proptest::prelude::*;

/// Any frame at all: every float any bit pattern.
fn any_frame() -> impl Strategy<Value = SensorFrame> {
    (
        any::<u64>(),
        prop::array::uniform4(any::<f32>()),
        prop::array::uniform4(any::<f32>()),
        prop::array::uniform4(any::<f32>()),
        prop::array::uniform2(any::<f32>()),
        prop::array::uniform2(any::<f32>()),
        any::<u8>(),
        any::<u8>(),
    )
        .prop_map(
            |(seq, angle, velocity, torque, heel, toe, mask, task)| SensorFrame {
                seq,
                tick: seq,
                angle,
                velocity,
                interaction_torque: torque,
                frf_heel: heel,
                frf_toe: toe,
                velocity_measured: mask,
                task,
                reserved: [0; 6],
            },
        )
}

/// A plausible frame: in range, so the state machines actually run.
fn plausible_frame() -> impl Strategy<Value = SensorFrame> {
    (
        prop::array::uniform4(-0.3f32..1.9),
        prop::array::uniform4(-5.0f32..5.0),
        prop::array::uniform2(0.0f32..900.0),
        prop::array::uniform2(0.0f32..900.0),
        0u8..16,
        0u8..5,
    )
        .prop_map(|(angle, velocity, heel, toe, mask, task)| SensorFrame {
            angle,
            velocity,
            frf_heel: heel,
            frf_toe: toe,
            velocity_measured: mask,
            task,
            ..SensorFrame::default()
        })
}

/// One tick of a sequence.
#[derive(Clone, Debug)]
enum Event {
    /// A frame with the next seq.
    Next(SensorFrame),
    /// A frame with its own (arbitrary) seq.
    Raw(SensorFrame),
    /// The same frame `n` times (plausible frames held for a while, to let phases shift).
    Hold(SensorFrame, u16),
    /// No frame this tick.
    Missing,
}

fn event() -> impl Strategy<Value = Event> {
    prop_oneof![
        4 => plausible_frame().prop_map(Event::Next),
        3 => (plausible_frame(), 1u16..400).prop_map(|(f, n)| Event::Hold(f, n)),
        1 => any_frame().prop_map(Event::Next),
        1 => any_frame().prop_map(Event::Raw),
        1 => Just(Event::Missing),
    ]
}

/// Finite, within the torque limit, within the rate limit, except the one faster change the
/// envelope makes: an extension torque dropping to the extension cap (H-EXT-1), which it
/// marks with the `EXTENSION_CAP` bit.
fn check(c: &Controller, config: &Config, last: &mut [f32; JOINTS], torque: &[f32; JOINTS]) {
    let bits = c.diagnostics().safety;
    for j in 0..JOINTS {
        let t = torque[j];
        assert!(t.is_finite(), "joint {j}: {t}");
        assert!(t.abs() <= config.safety.torque_limit[j], "joint {j}: {t}");
        let step = config.safety.rate_limit[j] * DT;
        let capped = bits[j] & safety_bits::EXTENSION_CAP != 0;
        assert!(
            common::within_rate(last[j], t, step * (1.0 + 1e-4), capped),
            "joint {j}: {} → {t}",
            last[j]
        );
    }
    *last = *torque;
}

fn run(config: &Config, events: &[Event]) {
    let mut c = Controller::new(config).expect("valid");
    let mut seq = 0u64;
    let mut last = [0.0; JOINTS];
    for e in events {
        match e {
            Event::Next(f) => {
                seq = seq.wrapping_add(1);
                let out = c.step(&SensorFrame { seq, ..*f });
                check(&c, config, &mut last, &out.torque);
            }
            Event::Raw(f) => {
                seq = f.seq;
                let out = c.step(f);
                check(&c, config, &mut last, &out.torque);
            }
            Event::Hold(f, n) => {
                for _ in 0..*n {
                    seq = seq.wrapping_add(1);
                    let out = c.step(&SensorFrame { seq, ..*f });
                    check(&c, config, &mut last, &out.torque);
                }
            }
            Event::Missing => {
                let out = c.stale_tick();
                check(&c, config, &mut last, &out.torque);
            }
        }
        let d = c.diagnostics();
        assert_eq!(d.commanded, last);
        assert!(d.assist.iter().chain(&d.tracking).all(|v| v.is_finite()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn arbitrary_frames_never_panic_and_stay_in_limits(frames in prop::collection::vec(any_frame(), 1..200)) {
        let config = Config::default();
        let events: Vec<Event> = frames.into_iter().map(Event::Raw).collect();
        run(&config, &events);
    }

    #[test]
    fn arbitrary_sequences_never_panic_and_stay_in_limits(events in prop::collection::vec(event(), 1..60)) {
        run(&Config::default(), &events);
    }

    #[test]
    fn tight_limits_hold_too(events in prop::collection::vec(event(), 1..40), limit in 24.0f32..60.0, rate in 10.0f32..5000.0) {
        let mut config = Config::default();
        // At least the largest default assist (24 N m), which validation requires.
        config.safety.torque_limit = [limit; JOINTS];
        config.safety.rate_limit = [rate; JOINTS];
        run(&config, &events);
    }
}
