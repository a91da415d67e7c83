//! Shared helpers of the exo-design tests: a deterministic RNG and the simulated
//! identification trial of Lee & Sankai 2005 eq (1) with Table 1 values.
#![allow(dead_code)]

use std::f64::consts::PI;
use std::fmt::Write as _;

/// Lee & Sankai 2005 Table 1: inertia, viscous, gravity moment, Coulomb friction.
pub const TABLE1: [f64; 4] = [0.17, 3.13, 3.31, 0.57];

/// SplitMix64: a tiny, deterministic, well-mixed generator (no dependency, same on every run).
#[derive(Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// One simulated identification trial: the knee driven in position along a sum of sinusoids at
/// the paper's 0.33, 0.67 and 1.33 Hz, the actuator torque computed from eq (1) exactly
/// (inverse dynamics of the analytic trajectory), sampled at 1 kHz for `seconds`.
/// With `noisy`, the angle is quantised to 16 bits per turn and the torque gets N(0, 0.05²).
pub fn simulated_trial(seconds: f64, noisy: bool, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let [i, d, g, c] = TABLE1;
    let comps = [(0.33, 0.35, 0.0), (0.67, 0.25, 1.0), (1.33, 0.12, 2.0)];
    let mut rng = Rng::new(seed);
    let q = 2.0 * PI / 65536.0;
    let n = (seconds * 1000.0).round() as usize;
    let (mut t, mut ang, mut tor) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        let tk = k as f64 * 0.001;
        let (mut th, mut w, mut a) = (0.0, 0.0, 0.0);
        for (f, amp, ph) in comps {
            let om = 2.0 * PI * f;
            th += amp * (om * tk + ph).sin();
            w += amp * om * (om * tk + ph).cos();
            a -= amp * om * om * (om * tk + ph).sin();
        }
        let tau = i * a + d * w + g * th.sin() + c * w.signum();
        let (th_m, tau_m) = if noisy {
            ((th / q).round() * q, tau + 0.05 * rng.normal())
        } else {
            (th, tau)
        };
        t.push(tk);
        ang.push(th_m);
        tor.push(tau_m);
    }
    (t, ang, tor)
}

/// The trial as CSV text with the header `t,angle,torque`.
pub fn trial_csv(t: &[f64], ang: &[f64], tor: &[f64]) -> String {
    let mut s = String::from("t,angle,torque\n");
    for k in 0..t.len() {
        let _ = writeln!(s, "{:.3},{:.9},{:.9}", t[k], ang[k], tor[k]);
    }
    s
}

/// A forward simulation of eq (1) with Table 1 values: the joint is driven by a 1 kHz servo
/// (inverse-dynamics feed-forward of the sinusoidal reference plus PD, held over each tick,
/// as a real controller commands it), and eq (1) is integrated by RK4 at 10 kHz, Coulomb
/// friction with the exact sign of the simulated velocity. Returns (t, angle, commanded torque)
/// at 1 kHz, quantised and noisy if `noisy`.
pub fn integrated_trial(seconds: f64, noisy: bool, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let [i, d, g, c] = TABLE1;
    let comps = [(0.33, 0.35, 0.0), (0.67, 0.25, 1.0), (1.33, 0.12, 2.0)];
    let reference = |t: f64| {
        let (mut th, mut w, mut a) = (0.0, 0.0, 0.0);
        for (f, amp, ph) in comps {
            let om = 2.0 * PI * f;
            th += amp * (om * t + ph).sin();
            w += amp * om * (om * t + ph).cos();
            a -= amp * om * om * (om * t + ph).sin();
        }
        (th, w, a)
    };
    let accel = |th: f64, w: f64, tau: f64| (tau - d * w - g * th.sin() - c * w.signum()) / i;
    let mut rng = Rng::new(seed);
    let q = 2.0 * PI / 65536.0;
    let n = (seconds * 1000.0).round() as usize;
    let (r0, w0, _) = reference(0.0);
    let (mut th, mut w) = (r0, w0);
    let (mut t_out, mut a_out, mut u_out) = (Vec::new(), Vec::new(), Vec::new());
    let h = 1e-4;
    for k in 0..n {
        let tk = k as f64 * 0.001;
        let measured = if noisy { (th / q).round() * q } else { th };
        let (rt, rw, ra) = reference(tk);
        let tau = i * ra
            + d * rw
            + g * rt.sin()
            + c * rw.signum()
            + 200.0 * (rt - measured)
            + 5.0 * (rw - w);
        t_out.push(tk);
        a_out.push(measured);
        u_out.push(if noisy {
            tau + 0.05 * rng.normal()
        } else {
            tau
        });
        for _ in 0..10 {
            let k1 = (w, accel(th, w, tau));
            let k2 = (
                w + 0.5 * h * k1.1,
                accel(th + 0.5 * h * k1.0, w + 0.5 * h * k1.1, tau),
            );
            let k3 = (
                w + 0.5 * h * k2.1,
                accel(th + 0.5 * h * k2.0, w + 0.5 * h * k2.1, tau),
            );
            let k4 = (w + h * k3.1, accel(th + h * k3.0, w + h * k3.1, tau));
            th += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            w += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
    }
    (t_out, a_out, u_out)
}
