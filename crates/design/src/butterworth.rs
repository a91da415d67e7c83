//! `exo design filter`: digital Butterworth low-pass filters as second-order sections (SOS),
//! for the acceleration filter H_lo of the emulated inertia compensator (Aguirre-Ollinger et al. 2010 §7.2 and
//! Fig. 10: 4th order, 4 Hz) and any other low-pass the controller needs.
//!
//! Design: the analog Butterworth prototype has its N poles evenly spaced on the left half of
//! a circle of radius Ω_c; Ω_c is prewarped, Ω_c = 2 f_s tan(π f_c / f_s), so that after the
//! bilinear transform z = (2 f_s + s) / (2 f_s − s) the −3 dB point lands exactly at f_c. All
//! N zeros go to z = −1 (the image of s = ∞).
//!
//! Output convention (the one scipy's `butter(..., output="sos")` uses, so coefficients can be
//! compared with common tools): rows [b0, b1, b2, a0, a1, a2] with a0 = 1; sections ordered
//! with the poles farthest from the unit circle first; the overall gain (unity at DC) is put in
//! the first section; for odd N the first section is first order (b2 = a2 = 0).

use crate::error::{DesignError, Result};
use nalgebra::Complex;
use std::f64::consts::PI;

/// Highest order accepted: beyond this the sections' poles crowd z = 1 so closely in f32 that
/// the filter is useless on the controller anyway.
pub const MAX_ORDER: usize = 16;

/// A Butterworth low-pass design.
#[derive(Clone, Debug, PartialEq)]
pub struct Butterworth {
    /// Filter order N.
    pub order: usize,
    /// Cutoff (−3 dB) frequency, Hz.
    pub cutoff_hz: f64,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Second-order sections [b0, b1, b2, a0, a1, a2].
    pub sos: Vec<[f64; 6]>,
    /// The digital poles (the bilinear images of the analog prototype's poles).
    pub poles: Vec<Complex<f64>>,
}

/// Checks a filter specification.
fn check_spec(order: usize, cutoff_hz: f64, rate_hz: f64) -> Result<()> {
    if order == 0 || order > MAX_ORDER {
        return Err(DesignError::Filter(format!(
            "order must be 1..={MAX_ORDER}, got {order}"
        )));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(DesignError::Filter(format!(
            "sample rate must be a positive number of Hz, got {rate_hz}"
        )));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
        return Err(DesignError::Filter(format!(
            "cutoff must be a positive number of Hz, got {cutoff_hz}"
        )));
    }
    if cutoff_hz >= rate_hz / 2.0 {
        return Err(DesignError::Filter(format!(
            "cutoff {cutoff_hz} Hz is not below the Nyquist frequency {} Hz of rate {rate_hz} Hz",
            rate_hz / 2.0
        )));
    }
    Ok(())
}

/// Designs an N-th order Butterworth low-pass with −3 dB at `cutoff_hz`, sampled at `rate_hz`.
pub fn lowpass(order: usize, cutoff_hz: f64, rate_hz: f64) -> Result<Butterworth> {
    check_spec(order, cutoff_hz, rate_hz)?;
    let fs2 = 2.0 * rate_hz;
    let wc = fs2 * (PI * cutoff_hz / rate_hz).tan();
    let n = order as f64;
    // Analog poles in the upper half plane (and the real one for odd N), k = 0..N−1:
    // s_k = Ω_c exp(jπ(2k + N + 1)/(2N)).
    let mut upper = Vec::new();
    let mut real = None;
    let mut poles = Vec::new();
    for k in 0..order {
        let theta = PI * (2.0 * k as f64 + n + 1.0) / (2.0 * n);
        let s = Complex::from_polar(wc, theta);
        let z = (Complex::new(fs2, 0.0) + s) / (Complex::new(fs2, 0.0) - s);
        poles.push(z);
        if s.im.abs() < 1e-9 * wc {
            real = Some(z.re);
        } else if s.im > 0.0 {
            upper.push(z);
        }
    }
    // Farthest from the unit circle first (smallest |z|), as scipy orders sections.
    upper.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    let mut sos = Vec::new();
    if let Some(p) = real {
        // First-order section, unity DC gain: (1 − p)/2 · (1 + z⁻¹)/(1 − p z⁻¹).
        let g = (1.0 - p) / 2.0;
        sos.push([g, g, 0.0, 1.0, -p, 0.0]);
    }
    for z in upper {
        let a1 = -2.0 * z.re;
        let a2 = z.norm_sqr();
        let g = (1.0 + a1 + a2) / 4.0;
        sos.push([g, 2.0 * g, g, 1.0, a1, a2]);
    }
    // Move the whole gain into the first section (scipy's convention); the product is unchanged.
    let total: f64 = sos.iter().map(|s| s[0]).product();
    for (i, s) in sos.iter_mut().enumerate() {
        let g = s[0];
        let scale = if i == 0 { total / g } else { 1.0 / g };
        s[0] *= scale;
        s[1] *= scale;
        s[2] *= scale;
    }
    check_coefficients(&sos, order, cutoff_hz, rate_hz)?;
    Ok(Butterworth {
        order,
        cutoff_hz,
        rate_hz,
        sos,
        poles,
    })
}

/// Every coefficient must be a normal number in f32 (the controller's arithmetic) as well as
/// in f64, or zero: a cutoff far below the sample rate makes the gain underflow (order 16 at
/// 1 Hz of 1 kHz: b0 ≈ 1e-40, subnormal in f32, so the filter's output is flushed or wrong) or
/// the poles' arithmetic cancel to NaN (1e-6 Hz of 1 kHz), and such a filter must not be
/// printed as if it were one.
fn check_coefficients(sos: &[[f64; 6]], order: usize, cutoff_hz: f64, rate_hz: f64) -> Result<()> {
    const NAMES: [&str; 6] = ["b0", "b1", "b2", "a0", "a1", "a2"];
    for (i, s) in sos.iter().enumerate() {
        for (name, &c) in NAMES.iter().zip(s) {
            let single = c as f32;
            let usable = c == 0.0 || (c.is_normal() && single.is_normal());
            if !usable {
                return Err(DesignError::Filter(format!(
                    "order {order} at cutoff {cutoff_hz} Hz and rate {rate_hz} Hz gives \
                     coefficient {name} = {c:e} in section {i}, which is {} in the controller's \
                     f32 arithmetic; raise the cutoff relative to the rate (cutoff/rate = {:e}) \
                     or lower the order",
                    if c.is_nan() {
                        "not a number"
                    } else if single == 0.0 || !single.is_finite() {
                        "out of range"
                    } else {
                        "subnormal"
                    },
                    cutoff_hz / rate_hz
                )));
            }
        }
    }
    Ok(())
}

/// Frequency response of a cascade of sections at `freq_hz`, sample rate `rate_hz`.
pub fn sos_response(sos: &[[f64; 6]], freq_hz: f64, rate_hz: f64) -> Complex<f64> {
    let w = 2.0 * PI * freq_hz / rate_hz;
    let zi = Complex::from_polar(1.0, -w); // z⁻¹
    let zi2 = zi * zi;
    sos.iter().fold(Complex::new(1.0, 0.0), |h, s| {
        let num = Complex::new(s[0], 0.0) + zi * s[1] + zi2 * s[2];
        let den = Complex::new(s[3], 0.0) + zi * s[4] + zi2 * s[5];
        h * num / den
    })
}

/// Runs a cascade of sections over a signal (direct form II transposed, f64), for tests and
/// off-line smoothing.
pub fn sos_filter(sos: &[[f64; 6]], x: &[f64]) -> Vec<f64> {
    let mut state = vec![[0.0_f64; 2]; sos.len()];
    x.iter()
        .map(|&v| {
            let mut y = v;
            for (s, z) in sos.iter().zip(state.iter_mut()) {
                let out = s[0] * y + z[0];
                z[0] = s[1] * y - s[4] * out + z[1];
                z[1] = s[2] * y - s[5] * out;
                y = out;
            }
            y
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_one_matches_the_bilinear_closed_form() {
        let f = lowpass(1, 10.0, 1000.0).expect("valid");
        let k = (PI * 10.0 / 1000.0).tan();
        let b0 = k / (1.0 + k);
        assert_eq!(f.sos.len(), 1);
        assert!((f.sos[0][0] - b0).abs() < 1e-15);
        assert!((f.sos[0][4] - (k - 1.0) / (k + 1.0)).abs() < 1e-15);
    }

    #[test]
    fn issue_11_cutoffs_giving_nan_or_subnormal_f32_coefficients_are_refused() {
        // Before: NaN coefficients (`null` in the JSON) at 1e-6 Hz and below, exit 0; order 16
        // at 1 Hz gave b0 ≈ 1e-40, subnormal in f32, with no warning.
        for (order, cutoff) in [(2, 1e-6), (4, 1e-9), (16, 1.0), (8, 1e-3)] {
            let e = lowpass(order, cutoff, 1000.0).unwrap_err().to_string();
            assert!(e.contains("coefficient"), "{order} {cutoff}: {e}");
        }
        // The controller's own filters stay designable.
        for (order, cutoff) in [(4, 4.0), (2, 50.0), (1, 0.5), (16, 100.0)] {
            let f = lowpass(order, cutoff, 1000.0).expect("valid");
            assert!(
                f.sos
                    .iter()
                    .flatten()
                    .all(|c| *c == 0.0 || (*c as f32).is_normal())
            );
        }
    }
}
