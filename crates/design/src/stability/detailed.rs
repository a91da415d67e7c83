//! The detailed model of Aguirre-Ollinger et al. 2010 Fig. 10 and §7.3, built from OUR controller: the physical
//! two-mass drive of §7.3 (motor I_m, cable k_c from eq (33), output I_s), the arm I_arm and the
//! leg Z_h of eq (19) rigidly coupled behind the torque sensor, sampled with a zero-order hold
//! at the controller's 1 kHz, in closed loop with a step-for-step f64 mirror of exo-control's
//! admittance stack (`crates/control/src/compensation/`), with its default gains:
//!
//! 1. Kalman observer on the encoder angle: x⁻ = A x̂ + B u_prev, x̂ = x⁻ + L (y − C x⁻);
//! 2. acceleration = backward difference of the estimated velocity, through the 4th-order
//!    Butterworth H_lo (two sections), τ_ic = −I_c · H_lo(θ̈);
//! 3. admittance model eq (15), ZOH-discretised (Φ, Γ), driven by τ_net = τ_s + τ_ic;
//! 4. LQ tracker with error integral: u = −K [θ̂ − θ_ref, θ̂̇ − θ̇_ref, z],
//!    z ← z + dt θ̂ − Δξ_ref;
//! 5. u is the motor torque over the next tick.
//!
//! The closed loop is linear (the runtime's clamps are inactive near equilibrium), so its
//! one-tick map is a matrix M, built column by column by running the step on unit vectors;
//! the coupled system is stable iff the spectral radius of M is < 1 (the discrete
//! counterpart of the paper's Nyquist test of [Y_e^p Z_h]⁻¹). The α_i threshold of eq (20) is
//! the I_c at which that radius crosses 1, found by bisection.
//!
//! The paper's own tracker and observer weights are not published, so its 0.53 cannot be
//! reproduced exactly; docs/control/stability.md compares the two.

use super::{StabilityParameters, bisect};
use crate::Result;
use crate::discretize::zoh;
use crate::error::DesignError;
use crate::matrix::{Mat, spectral_radius};

/// Which angle the controller's encoder reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoder {
    /// The motor's emulated encoder, reflected on the output shaft (Aguirre-Ollinger et al. 2010 §3): the
    /// non-collocated arrangement of the paper's hardware.
    Motor,
    /// An encoder on the output shaft (collocated with the torque sensor).
    Output,
}

/// The controller numbers of the admittance stack, in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerDesign {
    /// Control period, s.
    pub dt: f64,
    /// Observer state transition.
    pub obs_a: [[f64; 2]; 2],
    /// Observer input matrix.
    pub obs_b: [f64; 2],
    /// Observer measurement-update gain (angle only).
    pub obs_l: [f64; 2],
    /// Admittance model Φ.
    pub phi: [[f64; 3]; 3],
    /// Admittance model Γ.
    pub gamma: [f64; 3],
    /// LQ gain.
    pub k: [f64; 3],
    /// The admittance model's virtual inertia Ī, kg m².
    pub virtual_inertia: f64,
    /// Inertia compensator low-pass sections.
    pub sos: Vec<[f64; 6]>,
}

impl ControllerDesign {
    /// exo-control's defaults for a knee (`CompensationConfig::default().right_knee`).
    pub fn from_control_defaults() -> Self {
        let c = exo_control::compensation::CompensationConfig::default().right_knee;
        let f = |v: f32| f64::from(v);
        Self {
            dt: f64::from(exo_control::DT),
            obs_a: c.observer.a.map(|r| r.map(f)),
            obs_b: c.observer.b.map(f),
            obs_l: c.observer.gain_angle.map(f),
            phi: c.admittance.phi.map(|r| r.map(f)),
            gamma: c.admittance.gamma.map(f),
            k: c.admittance.lq_gain.map(f),
            virtual_inertia: f(c.admittance.inertia),
            sos: c.inertia.sos.iter().map(|s| s.map(f)).collect(),
        }
    }

    /// The same controller with another admittance model (Aguirre-Ollinger et al. 2010 eq (15)): Φ and Γ are
    /// rediscretised by zero-order hold; the LQ and Kalman gains are kept.
    pub fn with_admittance_model(
        &self,
        inertia: f64,
        damping: f64,
        stiffness: f64,
    ) -> Result<Self> {
        if !(inertia.is_finite() && inertia > 0.0 && damping.is_finite() && stiffness.is_finite()) {
            return Err(DesignError::Parameter(format!(
                "virtual inertia must be > 0 and damping/stiffness finite, got {inertia}, {damping}, {stiffness}"
            )));
        }
        let f = Mat::from_row_slice(
            3,
            3,
            &[
                0.0,
                1.0,
                0.0,
                -stiffness / inertia,
                -damping / inertia,
                0.0,
                1.0,
                0.0,
                0.0,
            ],
        );
        let g = Mat::from_row_slice(3, 1, &[0.0, 1.0 / inertia, 0.0]);
        let (phi, gamma) = zoh(&f, &g, self.dt)?;
        Ok(Self {
            phi: std::array::from_fn(|i| std::array::from_fn(|j| phi[(i, j)])),
            gamma: std::array::from_fn(|i| gamma[(i, 0)]),
            virtual_inertia: inertia,
            ..self.clone()
        })
    }

    /// Number of controller states: observer (2), previous velocity (1), filter (2 per
    /// section), reference (2), integral (1), previous torque (1).
    pub fn states(&self) -> usize {
        7 + 2 * self.sos.len()
    }

    /// One controller tick, linear in (state, y, τ_s): returns the next state and the torque.
    /// Mirrors `Compensation::step` with admittance and inertia compensation on.
    pub fn step(&self, xc: &[f64], y: f64, tau_s: f64, ic: f64) -> (Vec<f64>, f64) {
        let (a, b, l) = (&self.obs_a, &self.obs_b, &self.obs_l);
        let (x0, x1, v_prev) = (xc[0], xc[1], xc[2]);
        let ns = self.sos.len();
        let u_prev = xc[6 + 2 * ns];
        let p0 = a[0][0] * x0 + a[0][1] * x1 + b[0] * u_prev;
        let p1 = a[1][0] * x0 + a[1][1] * x1 + b[1] * u_prev;
        let e = y - p0;
        let (h0, h1) = (p0 + l[0] * e, p1 + l[1] * e);
        let acc = (h1 - v_prev) / self.dt;
        let mut out = xc.to_vec();
        out[0] = h0;
        out[1] = h1;
        out[2] = h1;
        // Butterworth cascade, direct form II transposed (as biquad.rs).
        let mut v = acc;
        for (i, s) in self.sos.iter().enumerate() {
            let (s1, s2) = (xc[3 + 2 * i], xc[4 + 2 * i]);
            let yk = s[0] * v + s1;
            out[3 + 2 * i] = s[1] * v - s[4] * yk + s2;
            out[4 + 2 * i] = s[2] * v - s[5] * yk;
            v = yk;
        }
        let tau_ic = -ic * v;
        let tau_net = tau_s + tau_ic;
        let ri = 3 + 2 * ns;
        let (r0, r1, z) = (xc[ri], xc[ri + 1], xc[ri + 2]);
        let (p, g) = (&self.phi, &self.gamma);
        let dxi = p[2][0] * r0 + p[2][1] * r1 + g[2] * tau_net;
        let n0 = p[0][0] * r0 + p[0][1] * r1 + g[0] * tau_net;
        let n1 = p[1][0] * r0 + p[1][1] * r1 + g[1] * tau_net;
        let z_new = z + self.dt * h0 - dxi;
        let u = -(self.k[0] * (h0 - n0) + self.k[1] * (h1 - n1) + self.k[2] * z_new);
        out[ri] = n0;
        out[ri + 1] = n1;
        out[ri + 2] = z_new;
        out[ri + 3] = u;
        (out, u)
    }
}

/// Where the torque sensor that drives the admittance model sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorPort {
    /// Port S, between the drive output and the arm (Aguirre-Ollinger et al. 2010 Fig. 5, 10): the arm's inertia
    /// is outside the loop, and eq (20) reads I_c = (α_i − 1) I_h − I_arm.
    S,
    /// Port P, between the arm and the wearer (our `interaction_torque`, the cuff): the arm is
    /// inside the loop, and eq (20) becomes I_c = (α_i − 1) I_h − Ī (docs/control/admittance.md).
    P,
}

/// How the drive's output is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// The paper's cable drive: I_m and I_s joined by the cable spring k_c (eq (33)).
    Compliant,
    /// A rigid drive (k_c → ∞): motor, output, arm and leg move as one inertia, which is the
    /// plant exo-control's LQ and Kalman designs assume.
    Rigid,
}

/// The detailed coupled system: physical drive + arm + leg, and our controller.
#[derive(Clone, Debug, PartialEq)]
pub struct DetailedModel {
    /// Physical parameters (§7.3).
    pub params: StabilityParameters,
    /// The controller's numbers.
    pub controller: ControllerDesign,
    /// Which angle the encoder reads (ignored for a rigid drive).
    pub encoder: Encoder,
    /// Compliant (the paper's) or rigid drive.
    pub drive: Drive,
    /// Where the admittance model's torque sensor sits.
    pub port: SensorPort,
}

impl DetailedModel {
    /// §7.3 parameters, exo-control's default knee design, the paper's motor encoder.
    pub fn seed_with_our_controller() -> Self {
        Self {
            params: StabilityParameters::default(),
            controller: ControllerDesign::from_control_defaults(),
            encoder: Encoder::Motor,
            drive: Drive::Compliant,
            port: SensorPort::S,
        }
    }

    /// Continuous plant, state [θ_m, w_m, θ_s, w_s], input τ_m; and the row giving the sensor
    /// torque τ_s (torque of arm + leg on the drive output) from the state.
    /// Returns (A, B, τ_s row on the state, τ_s coefficient on the held torque, encoder index).
    fn plant(&self) -> (Mat, Mat, Vec<f64>, f64, usize) {
        let p = &self.params;
        if self.drive == Drive::Rigid {
            // J ẇ = u − b_h w − k_h θ; τ_s = −(I_arm + I_h) ẇ − b_h w − k_h θ (sensor behind I_s).
            let j = p.i_m + p.i_s + p.i_arm + p.i_h;
            let i_l = p.i_arm + p.i_h;
            let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, -p.k_h / j, -p.b_h / j]);
            let b = Mat::from_row_slice(2, 1, &[0.0, 1.0 / j]);
            // At port P only the leg's reaction is measured: τ_p = −I_h ẇ − b_h w − k_h θ.
            let i_meas = match self.port {
                SensorPort::S => i_l,
                SensorPort::P => p.i_h,
            };
            let tau = vec![
                -i_meas * (-p.k_h / j) - p.k_h,
                -i_meas * (-p.b_h / j) - p.b_h,
            ];
            return (a, b, tau, -i_meas / j, 0);
        }
        let k_c = p.k_c();
        let j_l = p.i_s + p.i_arm + p.i_h;
        let mut a = Mat::zeros(4, 4);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -k_c / p.i_m;
        a[(1, 1)] = -p.b_c / p.i_m;
        a[(1, 2)] = k_c / p.i_m;
        a[(1, 3)] = p.b_c / p.i_m;
        a[(2, 3)] = 1.0;
        // J_L ẇ_s = k_c (θ_m − θ_s) + b_c (w_m − w_s) − b_h w_s − k_h θ_s
        let acc = [
            k_c / j_l,
            p.b_c / j_l,
            (-k_c - p.k_h) / j_l,
            (-p.b_c - p.b_h) / j_l,
        ];
        for c in 0..4 {
            a[(3, c)] = acc[c];
        }
        let mut b = Mat::zeros(4, 1);
        b[(1, 0)] = 1.0 / p.i_m;
        // τ_s = I_s ẇ_s − k_c (θ_m − θ_s) − b_c (w_m − w_s)
        let spring = [k_c, p.b_c, -k_c, -p.b_c];
        let leg = [0.0, 0.0, p.k_h, p.b_h];
        let tau_s = (0..4)
            .map(|c| match self.port {
                SensorPort::S => p.i_s * acc[c] - spring[c],
                // τ_p = −I_h ẇ_s − b_h w_s − k_h θ_s
                SensorPort::P => -p.i_h * acc[c] - leg[c],
            })
            .collect();
        let y_idx = match self.encoder {
            Encoder::Motor => 0,
            Encoder::Output => 2,
        };
        (a, b, tau_s, 0.0, y_idx)
    }

    /// The one-tick closed-loop map for a compensator gain `ic`.
    pub fn closed_loop(&self, ic: f64) -> Result<Mat> {
        self.params.validate()?;
        if !ic.is_finite() {
            return Err(DesignError::Parameter(format!(
                "I_c must be finite, got {ic}"
            )));
        }
        let (a, b, tau_row, tau_u, y_idx) = self.plant();
        let (phi, gamma) = zoh(&a, &b, self.controller.dt)?;
        let np = a.nrows();
        let nc = self.controller.states();
        let n = np + nc;
        let mut m = Mat::zeros(n, n);
        for col in 0..n {
            let mut zv = vec![0.0; n];
            zv[col] = 1.0;
            let xp = &zv[..np];
            let y = xp[y_idx];
            // The sensor is sampled before this tick's torque is applied: it sees the held one.
            let u_held = zv[n - 1];
            let tau_s: f64 = (0..np).map(|i| tau_row[i] * xp[i]).sum::<f64>() + tau_u * u_held;
            let (xc_next, u) = self.controller.step(&zv[np..], y, tau_s, ic);
            for r in 0..np {
                m[(r, col)] = (0..np).map(|i| phi[(r, i)] * xp[i]).sum::<f64>() + gamma[(r, 0)] * u;
            }
            for (r, v) in xc_next.iter().enumerate() {
                m[(np + r, col)] = *v;
            }
        }
        Ok(m)
    }

    /// α_i of eq (20) for a compensator gain, with the inertia that is outside the loop at
    /// this sensor port (I_arm at S, Ī at P).
    pub fn alpha_for_ic(&self, ic: f64) -> f64 {
        match self.port {
            SensorPort::S => self.params.alpha_for_ic(ic),
            SensorPort::P => 1.0 + (ic + self.controller.virtual_inertia) / self.params.i_h,
        }
    }

    /// Spectral radius of the closed loop for `ic`.
    pub fn radius(&self, ic: f64) -> Result<f64> {
        spectral_radius(&self.closed_loop(ic)?)
    }
}

/// The α_i threshold of the detailed model.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AlphaThreshold {
    /// α_i at the stability boundary (eq (20)); `None` if the loop is unstable already at
    /// I_c = 0 or stays stable down to I_c = −10 (I_arm + I_h).
    pub alpha: Option<f64>,
    /// I_c at the boundary, kg m².
    pub ic: Option<f64>,
    /// Closed-loop spectral radius at I_c = 0 (baseline).
    pub radius_at_zero: f64,
    /// The closed-loop pole of largest modulus at I_c = 0, z-plane, [re, im].
    pub dominant_pole_at_zero: [f64; 2],
    /// Its frequency, Hz (angle of z over 2π dt).
    pub dominant_pole_hz: f64,
}

/// Finds where the detailed model loses stability as I_c goes from 0 to negative values.
pub fn alpha_threshold(model: &DetailedModel) -> Result<AlphaThreshold> {
    let poles = crate::matrix::eigenvalues(&model.closed_loop(0.0)?)?;
    let dominant = poles
        .iter()
        .copied()
        .fold(nalgebra::Complex::new(0.0, 0.0), |a, z| {
            if z.norm() > a.norm() { z } else { a }
        });
    let radius_at_zero = dominant.norm();
    let dominant_pole_at_zero = [dominant.re, dominant.im];
    let dominant_pole_hz =
        dominant.arg().abs() / (2.0 * std::f64::consts::PI * model.controller.dt);
    let none = AlphaThreshold {
        alpha: None,
        ic: None,
        radius_at_zero,
        dominant_pole_at_zero,
        dominant_pole_hz,
    };
    if radius_at_zero >= 1.0 {
        return Ok(none);
    }
    let p = &model.params;
    let step = 0.005 * (p.i_arm + p.i_h);
    let floor = -10.0 * (p.i_arm + p.i_h);
    let mut ic = 0.0;
    while ic > floor {
        let next = ic - step;
        if model.radius(next)? >= 1.0 {
            let boundary = bisect(next, ic, |x| Ok(model.radius(x)? < 1.0))?;
            return Ok(AlphaThreshold {
                alpha: Some(model.alpha_for_ic(boundary)),
                ic: Some(boundary),
                ..none
            });
        }
        ic = next;
    }
    Ok(none)
}
