//! `exo design identify`: least-squares identification of the exoskeleton joint model,
//! Lee & Sankai 2005 eq (1)–(8):
//!
//!   I θ̈ + D θ̇ + Mgl sin θ + C sign θ̇ = τ_a                       (eq (1))
//!   Ω(t) X = τ_a,  Ω = [θ̈  θ̇  sin θ  sign θ̇],  X = [I D Mgl C]ᵀ    (eq (2)–(4))
//!   X̂ = (ΩᵀΩ)⁻¹ Ωᵀ τ_a                                            (eq (8))
//!
//! θ is measured from the gravity-neutral (hanging) position, as in eq (1).
//!
//! Velocity and acceleration come from "smoothed differences of angle data" (Lee & Sankai 2005 §2.2).
//! Off-line the smoothing can be zero-phase: a centred Gaussian kernel G (σ = 15 ms), then
//! central differences. The paper's recipe leaves one trap: smoothing θ̈ but not τ_a biases the
//! inertia (the filter attenuates the 1.33 Hz part of θ̈ but not of τ_a). So the SAME filter G
//! is applied to every column of eq (2) and to τ_a: because G is linear, eq (1) holds exactly
//! for the filtered signals, G[τ_a] = I G[θ̈] + D G[θ̇] + Mgl G[sin θ] + C G[sign θ̇], and the
//! estimate is unbiased whatever the kernel width (the width only trades noise for edge loss).
//! The normal equations are solved with columns scaled to unit RMS, and an excitation that
//! cannot separate the four parameters (a near-singular ΩᵀΩ) is an error, not a guess.

use crate::csv::{Table, uniform_step};
use crate::error::{DesignError, Result};
use nalgebra::{Matrix4, Vector4};

/// Standard deviation of the Gaussian smoothing kernel, s.
pub const SMOOTHING_SIGMA_S: f64 = 0.015;
/// Shortest sample step accepted, s (1 MHz): the smoothing kernel spans 8σ/dt samples, so a
/// step of 1e-10 s asked for a 9 GB kernel, and 1e-203 s overflowed its length.
pub const MIN_STEP_S: f64 = 1e-6;
/// Longest sample step accepted, s (20 Hz): the 1.33 Hz excitation needs at least 15 samples a
/// period, and σ = 15 ms smoothing is meaningless on coarser data.
pub const MAX_STEP_S: f64 = 0.05;

/// Largest |angle| accepted, rad: a joint never turns a full turn (a larger value is a unit
/// mistake, degrees for radians, or damage).
pub const MAX_ANGLE_RAD: f64 = std::f64::consts::TAU;
/// Largest |torque| accepted, N m: far above any human joint or exoskeleton actuator, far
/// below where the squares of eq (8) overflow (a torque of 8e187 N m in a fuzzed CSV gave
/// "parameters" of 1e182 and an infinite residual, reported as a result).
pub const MAX_TORQUE_NM: f64 = 1e4;

/// Fewest samples accepted (1 s at 1 kHz): fewer cannot hold one period of the 0.33 Hz
/// excitation's neighbours, let alone separate four parameters.
pub const MIN_SAMPLES: usize = 1000;

/// A joint trajectory with the actuator torque, uniformly sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Where it came from, for messages.
    pub origin: String,
    /// Sample step, s.
    pub dt: f64,
    /// Joint angle, rad, from the gravity-neutral position.
    pub angle: Vec<f64>,
    /// Actuator torque, N m.
    pub torque: Vec<f64>,
}

impl Trajectory {
    /// Builds a trajectory from a CSV table with columns `t` (s), `angle` (rad), `torque` (N m).
    pub fn from_table(table: &Table) -> Result<Self> {
        table.require(&["t", "angle", "torque"])?;
        let t = table.column("t")?;
        if table.len() < MIN_SAMPLES {
            return Err(DesignError::Data {
                origin: table.origin.clone(),
                message: format!(
                    "too few rows: {} (need at least {MIN_SAMPLES}, and several periods of the \
                     0.33/0.67/1.33 Hz excitation for a useful fit)",
                    table.len()
                ),
            });
        }
        let dt = uniform_step(t, &table.lines, &table.origin)?;
        Ok(Self {
            origin: table.origin.clone(),
            dt,
            angle: table.column("angle")?.to_vec(),
            torque: table.column("torque")?.to_vec(),
        })
    }
}

/// The identified parameters of eq (1).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Identified {
    /// Inertia I, kg m².
    pub inertia: f64,
    /// Viscous coefficient D, N m s/rad.
    pub viscous: f64,
    /// Gravity moment Mgl, N m.
    pub gravity: f64,
    /// Coulomb friction C, N m.
    pub coulomb: f64,
    /// RMS of ε of eq (5) on the smoothed equation, N m.
    pub residual_rms: f64,
    /// Samples used in the fit (edges lost to smoothing are excluded).
    pub samples: usize,
    /// Sample rate of the data, Hz.
    pub rate_hz: f64,
}

/// Zero-phase Gaussian smoothing with a kernel truncated at ±4σ; returns the kernel half-width.
fn gaussian_kernel(dt: f64) -> Vec<f64> {
    let sigma = SMOOTHING_SIGMA_S / dt;
    let half = (4.0 * sigma).ceil() as usize;
    let mut k: Vec<f64> = (0..=2 * half)
        .map(|i| {
            let x = i as f64 - half as f64;
            (-0.5 * (x / sigma).powi(2)).exp()
        })
        .collect();
    let sum: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    k
}

/// Convolution "valid" part: output[i] corresponds to input[i + half].
fn smooth(x: &[f64], kernel: &[f64]) -> Vec<f64> {
    if x.len() < kernel.len() {
        return Vec::new();
    }
    (0..=x.len() - kernel.len())
        .map(|i| kernel.iter().zip(&x[i..]).map(|(k, v)| k * v).sum())
        .collect()
}

/// Identifies eq (1) from a trajectory by eq (8).
pub fn identify(traj: &Trajectory) -> Result<Identified> {
    let err = |message: String| DesignError::Data {
        origin: traj.origin.clone(),
        message,
    };
    let n = traj.angle.len();
    if n != traj.torque.len() {
        return Err(err(format!(
            "{n} angle samples but {} torque samples",
            traj.torque.len()
        )));
    }
    if let Some(i) = traj
        .angle
        .iter()
        .chain(&traj.torque)
        .position(|v| !v.is_finite())
    {
        return Err(err(format!("sample {} is not finite", i % n.max(1))));
    }
    for (what, values, max, unit) in [
        (
            "angle",
            &traj.angle,
            MAX_ANGLE_RAD,
            "rad (radians, not degrees?)",
        ),
        ("torque", &traj.torque, MAX_TORQUE_NM, "N m"),
    ] {
        if let Some(i) = values.iter().position(|v| v.abs() > max) {
            return Err(err(format!(
                "{what} sample {i} is {:e}: outside ±{max} {unit}",
                values[i]
            )));
        }
    }
    let dt = traj.dt;
    if !(dt.is_finite() && (MIN_STEP_S..=MAX_STEP_S).contains(&dt)) {
        return Err(err(format!(
            "sample step {dt:e} s is outside {MIN_STEP_S:e}..={MAX_STEP_S} s (a sample rate of \
             20 Hz to 1 MHz); check the time column's unit (seconds)"
        )));
    }
    // Checked in f64 before anything is allocated: the kernel must fit the data.
    let kernel_len = 2.0 * (4.0 * SMOOTHING_SIGMA_S / dt).ceil() + 1.0;
    let needed = (MIN_SAMPLES as f64).max(kernel_len + 3.0);
    if (n as f64) < needed {
        return Err(err(format!(
            "too few samples: {n} at a step of {dt:e} s (need at least {needed:.0}: the \
             {SMOOTHING_SIGMA_S} s smoothing kernel alone spans {kernel_len:.0} samples)"
        )));
    }
    let kernel = gaussian_kernel(dt);
    let half = kernel.len() / 2;
    // Smoothed angle θ_s[i] ↔ raw index i + half.
    let theta_s = smooth(&traj.angle, &kernel);
    // Central differences of the smoothed angle: index j ↔ θ_s[j + 1] ↔ raw j + 1 + half.
    let m = theta_s.len() - 2;
    let vel: Vec<f64> = (0..m)
        .map(|j| (theta_s[j + 2] - theta_s[j]) / (2.0 * dt))
        .collect();
    let acc: Vec<f64> = (0..m)
        .map(|j| (theta_s[j + 2] - 2.0 * theta_s[j + 1] + theta_s[j]) / (dt * dt))
        .collect();
    // sign θ̇ needs a velocity at every raw sample: a lightly smoothed one (raw differences of
    // a quantised encoder flicker at rest). The same kernel on central differences of raw θ.
    let raw_vel: Vec<f64> = (0..n)
        .map(|i| {
            let lo = i.saturating_sub(1);
            let hi = (i + 1).min(n - 1);
            (traj.angle[hi] - traj.angle[lo]) / ((hi - lo) as f64 * dt)
        })
        .collect();
    let vel_for_sign = smooth(&raw_vel, &kernel); // ↔ raw i + half
    // The sign series must cover raw indices [half, n − half) to be smoothed once more; use
    // the smoothed velocity where it exists and clamp at the edges (those samples are dropped).
    let sign: Vec<f64> = (0..n)
        .map(|i| {
            let j = i
                .saturating_sub(half)
                .min(vel_for_sign.len().saturating_sub(1));
            let v = vel_for_sign.get(j).copied().unwrap_or(0.0);
            if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            }
        })
        .collect();
    let sin: Vec<f64> = traj.angle.iter().map(|t| t.sin()).collect();
    let sin_s = smooth(&sin, &kernel); // ↔ raw i + half
    let sign_s = smooth(&sign, &kernel);
    let tau_s = smooth(&traj.torque, &kernel);
    // Drop a further `half` samples at each end, where `sign` was clamped.
    let rows: Vec<usize> = (half..m.saturating_sub(half)).collect();
    if rows.len() < 8 {
        return Err(err("too few samples left after smoothing".to_owned()));
    }
    // Row j uses acc[j], vel[j] (↔ raw j+1+half) and sin_s/sign_s/tau_s at index j + 1.
    let phi = |j: usize| Vector4::new(acc[j], vel[j], sin_s[j + 1], sign_s[j + 1]);
    let mut scale = Vector4::zeros();
    for &j in &rows {
        scale += phi(j).map(|v| v * v);
    }
    let scale = scale.map(|s| (s / rows.len() as f64).sqrt());
    const NAMES: [&str; 4] = [
        "inertia (no acceleration)",
        "viscous (no velocity)",
        "gravity (no angle change)",
        "Coulomb (no velocity reversal)",
    ];
    for (i, s) in scale.iter().enumerate() {
        if s.is_nan() || *s <= 1e-12 {
            return Err(err(format!(
                "the data do not excite the {} term: the joint must move",
                NAMES[i]
            )));
        }
    }
    let mut ata = Matrix4::zeros();
    let mut atb = Vector4::zeros();
    for &j in &rows {
        let p = phi(j).component_div(&scale);
        ata += p * p.transpose();
        atb += p * tau_s[j + 1];
    }
    let eig = ata.symmetric_eigenvalues();
    let (min, max) = eig.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    if min.is_nan() || min <= 1e-8 * max {
        return Err(err(format!(
            "the excitation does not separate the four parameters (condition number {:.1e}); \
             excite the joint at several frequencies (Lee & Sankai 2005: 0.33, 0.67, 1.33 Hz)",
            max / min.max(f64::MIN_POSITIVE)
        )));
    }
    let x_scaled = ata
        .cholesky()
        .ok_or_else(|| err("normal equations are not positive definite".to_owned()))?
        .solve(&atb);
    let x = x_scaled.component_div(&scale);
    let mut ss = 0.0;
    for &j in &rows {
        let e = tau_s[j + 1] - phi(j).dot(&x);
        ss += e * e;
    }
    let residual_rms = (ss / rows.len() as f64).sqrt();
    if !(x.iter().all(|v| v.is_finite()) && residual_rms.is_finite()) {
        return Err(err(
            "the least-squares solution is not finite: the data are degenerate".to_owned(),
        ));
    }
    Ok(Identified {
        inertia: x[0],
        viscous: x[1],
        gravity: x[2],
        coulomb: x[3],
        residual_rms,
        samples: rows.len(),
        rate_hz: 1.0 / dt,
    })
}

/// Reads a CSV file and identifies eq (1) from it.
pub fn identify_csv(path: &std::path::Path) -> Result<Identified> {
    let table = Table::load(path)?;
    identify(&Trajectory::from_table(&table)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trajectory(dt: f64, n: usize) -> Trajectory {
        Trajectory {
            origin: "t.csv".into(),
            dt,
            angle: (0..n).map(|i| (i as f64 * 0.01).sin()).collect(),
            torque: vec![0.0; n],
        }
    }

    #[test]
    fn issue_11_a_tiny_time_step_is_an_error_before_any_kernel_is_built() {
        // Before: 1e-10 s allocated 9.4 GB, 1e-12 s aborted, 1e-203 s panicked.
        for dt in [1e-10, 1e-12, 1e-203, 5e-324, 1.0, f64::INFINITY] {
            let e = identify(&trajectory(dt, 2000)).unwrap_err().to_string();
            assert!(e.contains("sample step"), "{dt}: {e}");
        }
        // A torque of 8e187 N m (found by the fuzzer) and an angle in degrees.
        let mut t = trajectory(1e-3, 2000);
        t.torque[78] = 7.96e187;
        let e = identify(&t).unwrap_err().to_string();
        assert!(e.contains("torque sample 78"), "{e}");
        let mut t = trajectory(1e-3, 2000);
        t.angle[5] = 90.0;
        let e = identify(&t).unwrap_err().to_string();
        assert!(e.contains("not degrees"), "{e}");
        // In range, but the kernel is longer than the data: the count is checked first.
        let e = identify(&trajectory(2e-6, 2000)).unwrap_err().to_string();
        assert!(e.contains("too few samples") && e.contains("kernel"), "{e}");
    }
}
