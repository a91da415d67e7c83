//! Reference gait: a healthy gait cycle for hip and knee as a fixed table, interpolated per tick.
//!
//! Suzuki et al. 2007 §4.3 tracks "reference walking patterns based on a healthy person's walk" (its
//! Fig. 7a) in the swing phase, but does not print the numbers. The default table is the mean
//! sagittal-plane hip and knee flexion of adult level walking at natural cadence, read off at 5 %
//! steps of the gait cycle (0 % = heel strike) from the normative curves in D. A. Winter,
//! *Biomechanics and Motor Control of Human Movement*, 4th ed., Wiley 2009 (ch. 4 and appendix
//! A), cross-checked against J. Perry and J. M. Burnfield, *Gait Analysis: Normal and
//! Pathological Function*, 2nd ed., SLACK 2010 (Fig. 4-3 hip, Fig. 4-9 knee): hip 30° flexed at
//! heel strike, ≈ 10° extended at 50 %, peak flexion ≈ 33° in late swing; knee ≈ 19° in loading
//! response, ≈ 61° peak in swing. Values are rounded to whole degrees: this is a shape to track,
//! and the per-joint gains c of Suzuki et al. 2007 eq (17) scale it for each wearer.
//!
//! The table is cyclic (sample 20 = sample 0) and is interpolated with a Catmull-Rom cubic, so
//! the reference angle is C¹ and the reference velocity (its exact derivative) is continuous:
//! the PD velocity term of eq (11) never sees a step from the table itself.

use crate::DT;

/// Samples per gait cycle (5 % steps).
pub const GAIT_SAMPLES: usize = 20;

const fn deg(values: [f32; GAIT_SAMPLES]) -> [f32; GAIT_SAMPLES] {
    let mut out = [0.0; GAIT_SAMPLES];
    let mut i = 0;
    while i < GAIT_SAMPLES {
        out[i] = values[i] * (core::f32::consts::PI / 180.0);
        i += 1;
    }
    out
}

/// Hip flexion over the gait cycle at 0, 5, …, 95 %, rad (Winter 2009 / Perry 2010, see above).
pub const HIP_DEFAULT: [f32; GAIT_SAMPLES] = deg([
    30.0, 29.0, 26.0, 22.0, 17.0, 12.0, 7.0, 3.0, -1.0, -5.0, -9.0, -8.0, -2.0, 7.0, 16.0, 23.0,
    29.0, 32.0, 33.0, 31.0,
]);

/// Knee flexion over the gait cycle at 0, 5, …, 95 %, rad (Winter 2009 / Perry 2010, see above).
pub const KNEE_DEFAULT: [f32; GAIT_SAMPLES] = deg([
    5.0, 12.0, 17.0, 19.0, 17.0, 13.0, 9.0, 6.0, 5.0, 6.0, 11.0, 21.0, 36.0, 52.0, 61.0, 60.0,
    51.0, 36.0, 19.0, 7.0,
]);

/// The reference gait cycle and the part of it that the swing phase plays.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct GaitTable {
    /// Hip flexion at 0, 5, …, 95 % of the cycle, rad.
    pub hip: [f32; GAIT_SAMPLES],
    /// Knee flexion at 0, 5, …, 95 % of the cycle, rad.
    pub knee: [f32; GAIT_SAMPLES],
    /// Cycle fraction where the swing segment starts (toe-off, 0.6 for healthy gait).
    pub swing_start: f32,
    /// Cycle fraction where the swing segment ends (heel strike, 1.0).
    pub swing_end: f32,
}

impl Default for GaitTable {
    fn default() -> Self {
        Self {
            hip: HIP_DEFAULT,
            knee: KNEE_DEFAULT,
            swing_start: 0.6,
            swing_end: 1.0,
        }
    }
}

/// A reference sample: angle and velocity for hip and knee of one leg.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaitSample {
    /// [hip, knee] angle, rad.
    pub angle: [f32; 2],
    /// [hip, knee] velocity, rad/s.
    pub velocity: [f32; 2],
}

/// `⌊x⌋`, exactly as `libm::floorf` for every finite `x` but the sign of a zero (and NaN and ±∞
/// unchanged): in `f32` range every |x| ≥ 2²³ is an integer already, and below it the
/// truncation to `i32` is exact, one less where it rounded a negative `x` up. A few
/// instructions instead of a call into libm's bit manipulation.
fn floor(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 {
        let t = (x as i32) as f32;
        if t > x { t - 1.0 } else { t }
    } else {
        x
    }
}

/// Where `u` samples into the cyclic table falls: the sample `i` that starts its cubic segment
/// and the position `t` ∈ [0, 1) along it. One segment serves both joints' tables.
fn segment(u: f32) -> (usize, f32) {
    let n = GAIT_SAMPLES as f32;
    // Wrap into [0, n); a non-finite u (impossible from validated inputs) maps to 0.
    let mut u = u - n * floor(u / n);
    if !(u >= 0.0 && u < n) {
        u = 0.0;
    }
    let base = floor(u);
    (base as usize % GAIT_SAMPLES, u - base)
}

/// Catmull-Rom value and derivative (per unit of `t`) of a cyclic table on the segment from
/// sample `i`, at `t` along it.
fn catmull_rom(table: &[f32; GAIT_SAMPLES], (i, t): (usize, f32)) -> (f32, f32) {
    let at = |k: usize| table[(i + k + GAIT_SAMPLES - 1) % GAIT_SAMPLES];
    let (p0, p1, p2, p3) = (at(0), at(1), at(2), at(3));
    let a = 2.0 * p1;
    let b = p2 - p0;
    let c = 2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3;
    let d = -p0 + 3.0 * p1 - 3.0 * p2 + p3;
    let value = 0.5 * (a + t * (b + t * (c + t * d)));
    let slope = 0.5 * (b + t * (2.0 * c + t * 3.0 * d));
    (value, slope)
}

impl GaitTable {
    /// The cycle at fraction `phase` (0 = heel strike, 1 = the next one); velocity for a cycle
    /// played at `cycles_per_second`.
    pub fn at_cycle(&self, phase: f32, cycles_per_second: f32) -> GaitSample {
        let u = phase * GAIT_SAMPLES as f32;
        let scale = GAIT_SAMPLES as f32 * cycles_per_second;
        let at = segment(u);
        let (h, dh) = catmull_rom(&self.hip, at);
        let (k, dk) = catmull_rom(&self.knee, at);
        GaitSample {
            angle: [h, k],
            velocity: [dh * scale, dk * scale],
        }
    }

    /// The swing segment `tick` ticks after toe-off, when the swing lasts `swing_ticks`.
    /// Past the end, the last sample of the segment with zero velocity.
    pub fn swing(&self, tick: u32, swing_ticks: u32) -> GaitSample {
        let span = (swing_ticks.max(1)) as f32;
        let s = tick as f32 / span;
        if s >= 1.0 {
            let mut end = self.at_cycle(self.swing_end, 0.0);
            end.velocity = [0.0; 2];
            return end;
        }
        let width = self.swing_end - self.swing_start;
        let cycles_per_second = width / (span * DT);
        self.at_cycle(self.swing_start + width * s, cycles_per_second)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_is_libm_floorf() {
        let mut x = -50.0f32;
        while x < 50.0 {
            // Either side of x (the neighbours of ±0 are the smallest subnormals).
            for y in [x, x.next_up(), x.next_down()] {
                assert_eq!(floor(y), libm::floorf(y), "{y}");
            }
            x += 0.125;
        }
        for y in [
            8_388_607.5f32,
            -8_388_607.5,
            8_388_608.0,
            -1e30,
            1e30,
            f32::MAX,
            f32::MIN,
            -0.5,
            0.5,
        ] {
            assert_eq!(floor(y), libm::floorf(y), "{y}");
        }
        assert_eq!(floor(f32::INFINITY), f32::INFINITY);
        assert_eq!(floor(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert!(floor(f32::NAN).is_nan());
    }

    #[test]
    fn interpolation_passes_through_the_samples() {
        let g = GaitTable::default();
        for i in 0..GAIT_SAMPLES {
            let s = g.at_cycle(i as f32 / GAIT_SAMPLES as f32, 1.0);
            assert!((s.angle[0] - g.hip[i]).abs() < 1e-5, "hip sample {i}");
            assert!((s.angle[1] - g.knee[i]).abs() < 1e-5, "knee sample {i}");
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_the_angle() {
        let g = GaitTable::default();
        for i in 0..200 {
            let phase = i as f32 / 200.0;
            let h = 1e-3;
            let a = g.at_cycle(phase - h, 1.0).angle;
            let b = g.at_cycle(phase + h, 1.0).angle;
            let v = g.at_cycle(phase, 1.0).velocity;
            for j in 0..2 {
                let fd = (b[j] - a[j]) / (2.0 * h);
                assert!((fd - v[j]).abs() < 0.02 + 0.01 * v[j].abs(), "{phase} {j}");
            }
        }
    }

    #[test]
    fn swing_segment_runs_from_toe_off_to_heel_strike() {
        let g = GaitTable::default();
        let start = g.swing(0, 900);
        assert!((start.angle[1] - g.knee[12]).abs() < 1e-5); // 60 %
        let end = g.swing(900, 900);
        assert!((end.angle[0] - g.hip[0]).abs() < 1e-5); // 100 % = 0 %
        assert_eq!(end.velocity, [0.0; 2]);
        // Peak knee flexion in swing (≈ 61° at 70 %) is reached 0.225 s into a 0.9 s swing.
        let peak = g.swing(225, 900);
        assert!((peak.angle[1] - g.knee[14]).abs() < 1e-5);
    }
}
