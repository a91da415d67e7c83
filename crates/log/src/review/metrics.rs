//! The papers' metrics as plain functions of sample series (1 sample per 1 ms tick), so each can be
//! checked against a hand-computed value.

/// Samples per second: one per 1 ms tick.
pub const SAMPLE_RATE_HZ: f64 = 1000.0;

/// Window of the running RMS angular velocity, Aguirre-Ollinger et al. 2010 eq (23): T = 0.15 s.
pub const OMEGA_WINDOW_S: f64 = 0.15;

/// Smallest swing amplitude (rad, ≈ 3°) for which a swing frequency is reported; below it the
/// joint is taken as still and vibration or noise would make up the "frequency" (a simulated
/// seated knee held still showed 9.5 Hz at 0.01 rad). Swings studied here are ±0.3…0.5 rad.
pub const MIN_SWING_AMPLITUDE_RAD: f64 = 0.05;

/// Hysteresis of the zero-crossing detector as a fraction of the swing amplitude.
pub const SWING_HYSTERESIS: f64 = 0.25;

/// Wearer effort, Lee & Sankai 2005 eq (12): J_τm = (1/t_f) ∫₀^t_f |τ_m(t)| dt, the mean absolute muscle
/// torque over the trial, here the mean of |τ_m| over equally spaced samples. `None` for no
/// samples.
pub fn mean_abs(samples: &[f64]) -> Option<f64> {
    if samples.is_empty() {
        return None;
    }
    Some(samples.iter().map(|x| x.abs()).sum::<f64>() / samples.len() as f64)
}

/// The running RMS angular velocity of Aguirre-Ollinger et al. 2010 eq (23),
/// Ω_h(t) = sqrt((1/T) ∫_{t−T}^{t} θ̇(τ)² dτ), for every sample whose window of `window`
/// samples is complete (the first `window − 1` samples have none). See [`RunningRms`].
pub fn running_rms(velocity: &[f64], window: usize) -> Vec<f64> {
    let mut rms = RunningRms::new(window);
    velocity.iter().filter_map(|&v| rms.push(v)).collect()
}

/// Ω_h of eq (23) one sample at a time, holding only the last window: the window sum slides,
/// and is recomputed from scratch every window length so rounding cannot accumulate.
#[derive(Clone, Debug)]
pub struct RunningRms {
    window: Vec<f64>,
    seen: usize,
    sum: f64,
}

impl RunningRms {
    /// A window of `window` samples (at least 1).
    pub fn new(window: usize) -> Self {
        RunningRms {
            window: vec![0.0; window.max(1)],
            seen: 0,
            sum: 0.0,
        }
    }

    /// Takes the next sample; Ω_h at it once the window is complete.
    pub fn push(&mut self, v: f64) -> Option<f64> {
        let w = self.window.len();
        let i = self.seen;
        self.seen += 1;
        let slot = i % w;
        let oldest = self.window[slot];
        self.window[slot] = v;
        if i + 1 < w {
            self.sum += v * v;
            return None;
        }
        if i + 1 == w {
            self.sum += v * v;
        } else if (i + 1 - w).is_multiple_of(w) {
            // Oldest first, as the samples came.
            let (newer, older) = self.window.split_at(slot + 1);
            self.sum = older.iter().chain(newer).map(|v| v * v).sum();
        } else {
            self.sum += v * v - oldest * oldest;
        }
        Some((self.sum / w as f64).max(0.0).sqrt())
    }
}

/// Summary of Ω_h over a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OmegaSummary {
    /// Mean of Ω_h(t) over the whole run, rad/s.
    pub mean_rad_s: f64,
    /// Mean of Ω_h(t) over the steady state (the second half of the run, as Aguirre-Ollinger et al. 2010 §8 takes
    /// the last 7.5 s of its 15 s trials), rad/s.
    pub steady_state_rad_s: f64,
    /// Largest Ω_h(t), rad/s.
    pub max_rad_s: f64,
}

/// Samples in the window of eq (23), T = 0.15 s.
fn omega_window() -> usize {
    (OMEGA_WINDOW_S * SAMPLE_RATE_HZ).round() as usize
}

/// Ω_h (eq (23), T = 0.15 s) summarised; `None` if the run is shorter than one window.
/// `steady_from` is the first sample of the steady state.
pub fn omega_summary(velocity: &[f64], steady_from: usize) -> Option<OmegaSummary> {
    let mut acc = OmegaAccumulator::new(velocity.len(), steady_from);
    for &v in velocity {
        acc.push(v);
    }
    acc.finish()
}

/// [`omega_summary`] one sample at a time, for a series of `len` samples known in advance.
#[derive(Clone, Debug)]
pub struct OmegaAccumulator {
    rms: RunningRms,
    first_steady: usize,
    k: usize,
    sum: f64,
    steady_sum: f64,
    steady_n: usize,
    max: f64,
}

impl OmegaAccumulator {
    /// For a series of `len` samples whose steady state starts at sample `steady_from`.
    pub fn new(len: usize, steady_from: usize) -> Self {
        let window = omega_window();
        // Ω_h value k belongs to sample k + window − 1.
        let values = (len + 1).saturating_sub(window);
        OmegaAccumulator {
            rms: RunningRms::new(window),
            first_steady: steady_from
                .saturating_sub(window - 1)
                .min(values.saturating_sub(1)),
            k: 0,
            sum: 0.0,
            steady_sum: 0.0,
            steady_n: 0,
            max: 0.0,
        }
    }

    /// Takes the next velocity sample.
    pub fn push(&mut self, v: f64) {
        if let Some(omega) = self.rms.push(v) {
            self.sum += omega;
            if self.k >= self.first_steady {
                self.steady_sum += omega;
                self.steady_n += 1;
            }
            self.max = self.max.max(omega);
            self.k += 1;
        }
    }

    /// The summary; `None` if the series was shorter than one window.
    pub fn finish(&self) -> Option<OmegaSummary> {
        if self.k == 0 {
            return None;
        }
        Some(OmegaSummary {
            mean_rad_s: self.sum / self.k as f64,
            steady_state_rad_s: self.steady_sum / self.steady_n.max(1) as f64,
            max_rad_s: self.max,
        })
    }
}

/// A steady swing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Swing {
    /// Swing frequency f_c, Hz.
    pub frequency_hz: f64,
    /// Swing amplitude A_c, rad (√2 × RMS about the mean: exact for a sinusoid).
    pub amplitude_rad: f64,
    /// Whole cycles the frequency was measured over.
    pub cycles: usize,
}

/// Steady-state swing frequency f_c,ss of an angle series (Aguirre-Ollinger et al. 2010 §8: the average frequency
/// over the steady-state interval). Aguirre-Ollinger et al. 2010 takes it from the Hilbert transform of the lowest
/// intrinsic mode and notes (footnote 4) that other methods serve for a steady swing; this uses
/// upward zero crossings of the mean-removed angle with hysteresis (a crossing counts only after
/// the angle went below −h, h = 25 % of the amplitude, so sensor noise cannot add crossings),
/// each crossing time interpolated between samples: f = (crossings − 1) / (t_last − t_first).
/// `None` when the swing is smaller than [`MIN_SWING_AMPLITUDE_RAD`] or shows fewer than two
/// whole cycles. Two passes: [`SwingLevel`] (mean and amplitude), then [`SwingCrossings`].
pub fn swing_frequency(time_s: &[f64], angle: &[f64]) -> Option<Swing> {
    let n = time_s.len().min(angle.len());
    let mut level = SwingLevel::default();
    for &x in &angle[..n] {
        level.push(x);
    }
    let mut crossings = level.crossings()?;
    for (&t, &x) in time_s[..n].iter().zip(&angle[..n]) {
        crossings.push(t, x);
    }
    crossings.finish()
}

/// First pass of [`swing_frequency`]: the mean and the RMS about it, from sums shifted by the
/// first sample (so an offset large against the swing costs no precision).
#[derive(Clone, Copy, Debug, Default)]
pub struct SwingLevel {
    n: usize,
    shift: f64,
    sum: f64,
    sum_sq: f64,
}

impl SwingLevel {
    /// Takes the next angle sample.
    pub fn push(&mut self, x: f64) {
        if self.n == 0 {
            self.shift = x;
        }
        let d = x - self.shift;
        self.n += 1;
        self.sum += d;
        self.sum_sq += d * d;
    }

    /// The detector for the second pass; `None` with fewer than 3 samples or a swing smaller
    /// than [`MIN_SWING_AMPLITUDE_RAD`].
    pub fn crossings(&self) -> Option<SwingCrossings> {
        if self.n < 3 {
            return None;
        }
        let n = self.n as f64;
        let mean_d = self.sum / n;
        let rms = (self.sum_sq / n - mean_d * mean_d).max(0.0).sqrt();
        let amplitude = std::f64::consts::SQRT_2 * rms;
        if amplitude.is_nan() || amplitude < MIN_SWING_AMPLITUDE_RAD {
            return None;
        }
        Some(SwingCrossings {
            mean: self.shift + mean_d,
            h: SWING_HYSTERESIS * amplitude,
            amplitude,
            armed: false,
            prev: None,
            first: None,
            last: 0.0,
            count: 0,
        })
    }
}

/// Second pass of [`swing_frequency`]: the upward crossings, one sample at a time.
#[derive(Clone, Copy, Debug)]
pub struct SwingCrossings {
    mean: f64,
    h: f64,
    amplitude: f64,
    armed: bool,
    prev: Option<(f64, f64)>,
    first: Option<f64>,
    last: f64,
    count: usize,
}

impl SwingCrossings {
    /// Takes the next sample, time `t` s and angle `x` rad.
    pub fn push(&mut self, t: f64, x: f64) {
        let xi = x - self.mean;
        if xi < -self.h {
            self.armed = true;
        } else if self.armed
            && xi >= 0.0
            && let Some((tp, x_prev)) = self.prev
        {
            let xp = x_prev - self.mean;
            let frac = if xi > xp { -xp / (xi - xp) } else { 0.0 };
            let crossing = tp + frac.clamp(0.0, 1.0) * (t - tp);
            self.first.get_or_insert(crossing);
            self.last = crossing;
            self.count += 1;
            self.armed = false;
        }
        self.prev = Some((t, x));
    }

    /// The swing; `None` under two whole cycles.
    pub fn finish(&self) -> Option<Swing> {
        let cycles = self.count.checked_sub(1)?;
        if cycles < 2 {
            return None;
        }
        let span = self.last - self.first?;
        if span.is_nan() || span <= 0.0 {
            return None;
        }
        Some(Swing {
            frequency_hz: cycles as f64 / span,
            amplitude_rad: self.amplitude,
            cycles,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn effort_is_the_mean_absolute_torque() {
        assert_eq!(mean_abs(&[1.0, -3.0, 2.0, -2.0]), Some(2.0));
        assert_eq!(mean_abs(&[]), None);
    }

    #[test]
    fn running_rms_of_a_step_and_a_constant() {
        // Window 3 over [1,1,1,3,3,3]: sqrt((1+1+1)/3)=1, sqrt((1+1+9)/3), sqrt((1+9+9)/3), 3.
        let out = running_rms(&[1.0, 1.0, 1.0, 3.0, 3.0, 3.0], 3);
        let want = [1.0, (11.0f64 / 3.0).sqrt(), (19.0f64 / 3.0).sqrt(), 3.0];
        assert_eq!(out.len(), 4);
        for (a, b) in out.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        // A long constant stays exact across the periodic recomputation.
        let c = running_rms(&vec![-2.5; 10_000], 150);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
        assert!(running_rms(&[1.0], 2).is_empty());
    }

    fn sine_velocity(a: f64, f: f64, n: usize) -> Vec<f64> {
        // θ = A sin(2π f t) sampled at 1 kHz; θ̇ = A·2πf·cos(2π f t).
        (0..n)
            .map(|k| a * 2.0 * PI * f * (2.0 * PI * f * k as f64 * 1e-3).cos())
            .collect()
    }

    #[test]
    fn omega_of_a_sinusoid_matches_eq_22_when_the_window_spans_half_periods() {
        // With T = 0.15 s exactly one half period (f = 10/3 Hz) the window mean of cos² is 1/2 at
        // every t, so Ω_h(t) = A·2πf/√2 = √2·π·A·f, Aguirre-Ollinger et al. 2010 eq (22), at every sample.
        let (a, f) = (0.4, 10.0 / 3.0);
        let s = omega_summary(&sine_velocity(a, f, 6000), 3000).unwrap();
        let eq22 = 2f64.sqrt() * PI * a * f;
        for v in [s.mean_rad_s, s.steady_state_rad_s, s.max_rad_s] {
            assert!((v - eq22).abs() / eq22 < 1e-6, "{s:?} vs {eq22}");
        }
    }

    #[test]
    fn omega_of_a_slow_sinusoid_matches_the_closed_form_window_integral() {
        // (1/T)∫_{t−T}^{t} (Aω cos ωτ)² dτ = (Aω)²/2 · [1 + (sin 2ωt − sin 2ω(t−T)) / (2ωT)].
        // The discrete window covers samples k−149..k, i.e. the integral over
        // [t − T + dt/2 − dt/2, t + dt/2] to midpoint accuracy.
        let (a, f) = (0.5, 1.0);
        let w = 2.0 * PI * f;
        let v = sine_velocity(a, f, 20_000);
        let out = running_rms(&v, 150);
        let (t_win, dt) = (0.15, 1e-3);
        let mut sum = 0.0;
        for (i, got) in out.iter().enumerate() {
            let t = (i + 149) as f64 * dt + dt / 2.0;
            let ms = (a * w).powi(2) / 2.0
                * (1.0 + ((2.0 * w * t).sin() - (2.0 * w * (t - t_win)).sin()) / (2.0 * w * t_win));
            let want = ms.max(0.0).sqrt();
            assert!(
                (got - want).abs() < 2e-3 * a * w,
                "sample {i}: {got} vs {want}"
            );
            sum += want;
        }
        let s = omega_summary(&v, 0).unwrap();
        assert!(
            (s.mean_rad_s - sum / out.len() as f64).abs() < 1e-3,
            "{s:?}"
        );
        assert!(s.max_rad_s <= a * w + 1e-9);
    }

    #[test]
    fn swing_frequency_of_known_sines() {
        for f in [0.33, 0.67, 1.0, 1.33] {
            let t: Vec<f64> = (0..15_000).map(|k| k as f64 * 1e-3).collect();
            // Offset, phase and deterministic noise (an LCG, ±0.02 rad) must not matter.
            let mut seed = 12345u32;
            let x: Vec<f64> = t
                .iter()
                .map(|&t| {
                    seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    let noise = (f64::from(seed >> 8) / f64::from(1u32 << 24) - 0.5) * 0.04;
                    0.3 + 0.5 * (2.0 * PI * f * t + 0.7).sin() + noise
                })
                .collect();
            let s = swing_frequency(&t, &x).unwrap();
            assert!((s.frequency_hz - f).abs() < 2e-3 * f, "{f}: {s:?}");
            assert!((s.amplitude_rad - 0.5).abs() < 0.01, "{s:?}");
        }
    }

    #[test]
    fn no_swing_frequency_for_still_or_short_signals() {
        let t: Vec<f64> = (0..5000).map(|k| k as f64 * 1e-3).collect();
        let still: Vec<f64> = t.iter().map(|t| 0.03 * (60.0 * t).sin()).collect();
        assert_eq!(swing_frequency(&t, &still), None);
        // 1.5 cycles only.
        let short: Vec<f64> = t.iter().map(|t| (2.0 * PI * 0.3 * t).sin()).collect();
        assert_eq!(swing_frequency(&t, &short), None);
        assert_eq!(swing_frequency(&[], &[]), None);
    }
}
