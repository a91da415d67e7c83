//! The debounce / hysteresis rule under FRF noise: noise smaller than the hysteresis band
//! around both walking thresholds makes no extra transition; the same noise with the rule
//! switched off (1 tick, no band) makes the phase chatter — so the rule is what prevents it.

mod common;
use common::{Rig, frame};
use exo_control::Config;
use exo_control::frames::{Phase, Task};

/// A deterministic pseudo-random noise in [−amplitude, amplitude] (xorshift32).
struct Noise(u32);
impl Noise {
    fn next(&mut self, amplitude: f32) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 as f32 / u32::MAX as f32 * 2.0 - 1.0) * amplitude
    }
}

/// Counts the right leg's shifts between phases 1 and 2 over 9.5 s of noise around 180 N
/// (rear) and 640 N (front) on the left foot, after one clean step into phase 1 (the right
/// foot in the air, as in a swing). Ends of the sequence (idle after a timeout or the lift
/// window) are not threshold chatter and are not counted.
fn transitions(config: &Config, amplitude: f32) -> usize {
    let mut config = *config;
    // Longer than the noise, so the walking timeouts do not end the sequence.
    config.walk.phase_timeout_ticks = exo_control::config::MAX_ASSIST_TICKS;
    config.walk.lift_window_ticks = exo_control::config::MAX_ASSIST_TICKS;
    let mut rig = Rig::new(&config);
    let f = |heel: f32, toe: f32| frame(Task::Walk, [0.0; 4], [heel, 0.0], [toe, 0.0]);
    rig.run(10, &f(0.0, 0.0));
    rig.run(10, &f(300.0, 0.0));
    assert_eq!(rig.diag().phase[1], Phase::P1.code());
    let mut noise = Noise(0x1234_5678);
    let mut last = rig.diag().phase[1];
    let cyclic = [Phase::P1.code(), Phase::P2.code()];
    let mut count = 0;
    for _ in 0..9_500 {
        let heel = 180.0 + noise.next(amplitude);
        let toe = 640.0 + noise.next(amplitude);
        let out = rig.step(&f(heel, toe));
        if out.phase[1] != last {
            if cyclic.contains(&out.phase[1]) && cyclic.contains(&last) {
                count += 1;
            }
            last = out.phase[1];
        }
    }
    count
}

#[test]
fn noise_inside_the_band_makes_at_most_one_transition() {
    let config = Config::default();
    assert_eq!(config.debounce.frf_hysteresis, 20.0);
    // ±15 N around both thresholds: phase 1 → 2 may fire once (the front really is above
    // 640 N at times), then phase 2 waits for a rear crossing that the noise cannot arm.
    assert!(transitions(&config, 15.0) <= 1);
}

/// Issue 8 (H-WALK-1): before, with the band and the debounce off, this noise chattered (over
/// 100 transitions in 10 s) because a heel crossing 180 N counted as a heel strike. A heel
/// strike now needs the foot to have left the floor first, so even without the band and the
/// debounce, noise on a standing foot makes at most the one front crossing.
#[test]
fn without_the_band_the_noise_still_cannot_make_a_heel_strike() {
    let mut config = Config::default();
    config.debounce.ticks = 1;
    config.debounce.frf_hysteresis = 0.0;
    assert!(transitions(&config, 15.0) <= 1);
}

#[test]
fn the_debounce_alone_filters_single_tick_spikes() {
    let mut config = Config::default();
    config.debounce.frf_hysteresis = 0.0;
    // Spikes of 1 tick out of 4 above threshold never last 5 consecutive ticks.
    let mut rig = Rig::new(&config);
    let f = |heel: f32| frame(Task::Walk, [0.0; 4], [heel, 300.0], [0.0, 300.0]);
    for k in 0..4000 {
        let heel = if k % 4 == 0 { 300.0 } else { 100.0 };
        let out = rig.step(&f(heel));
        assert_eq!(out.phase[1], Phase::Idle.code());
    }
}
