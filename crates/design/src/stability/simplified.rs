//! The simplified model of Aguirre-Ollinger et al. 2010 Fig. 6–8 (see the parent module): closed-loop poles for
//! eq (9) and (13), and the frequency response Y_e^h of eq (14) for Fig. 9.

use super::StabilityParameters;
use crate::Result;
use crate::error::DesignError;
use crate::matrix::{Mat, eigenvalues};
use nalgebra::{Complex, Matrix2};

/// The simplified coupled system of Fig. 8 with its controller settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimplifiedModel {
    /// Physical parameters (§7.3).
    pub params: StabilityParameters,
    /// Velocity-tracking gain k_p of eq (5), N m s/rad. The paper gives no value (its stability
    /// results do not depend on it); the default 1.0 puts the velocity loop at
    /// k_p / I_m ≈ 170 rad/s, well below the 1131 rad/s drive resonance.
    pub k_p: f64,
    /// Virtual inertia Ī of eq (4), kg m².
    pub virtual_inertia: f64,
    /// Emulated inertia compensator gain I_c of eq (11), kg m².
    pub ic: f64,
}

impl SimplifiedModel {
    /// The model with §7.3 parameters, k_p = 1, Ī = I_m (the limit case of Appendix B) and I_c.
    pub fn new(params: StabilityParameters, ic: f64) -> Self {
        Self {
            params,
            k_p: 1.0,
            virtual_inertia: params.i_m,
            ic,
        }
    }

    /// Closed-loop state matrix with state [Δ = θ_m − θ_s, w_m, w_s, w_ref, a_f] (τ_h = 0).
    ///
    /// Motor: I_m ẇ_m = τ_m − k_c Δ − b_c (w_m − w_s), τ_m = k_p (w_ref − w_m) (eq (5)).
    /// Output and load, rigidly coupled through the sensor: (I_s + I_L) ẇ_s = k_c Δ + b_c(w_m − w_s);
    /// the sensor torque on the drive is τ_s = I_s ẇ_s − k_c Δ − b_c (w_m − w_s) = −I_L ẇ_s.
    /// Admittance model (eq (4)) with the compensator (eq (11), (12)): Ī ẇ_ref = τ_s − I_c a_f,
    /// ȧ_f = ω_lo (ẇ_s − a_f), i.e. I_c a_f = H_i(s) w_s.
    pub fn state_matrix(&self) -> Mat {
        let p = &self.params;
        let k_c = p.k_c();
        let i_l = p.i_arm + p.i_h;
        let j_out = p.i_s + i_l;
        let (kp, ib, ic) = (self.k_p, self.virtual_inertia, self.ic);
        // ẇ_s row as coefficients of [Δ, w_m, w_s, w_ref, a_f].
        let acc_s = [k_c / j_out, p.b_c / j_out, -p.b_c / j_out, 0.0, 0.0];
        let mut a = Mat::zeros(5, 5);
        a[(0, 1)] = 1.0;
        a[(0, 2)] = -1.0;
        a[(1, 0)] = -k_c / p.i_m;
        a[(1, 1)] = (-kp - p.b_c) / p.i_m;
        a[(1, 2)] = p.b_c / p.i_m;
        a[(1, 3)] = kp / p.i_m;
        for c in 0..5 {
            a[(2, c)] = acc_s[c];
            // τ_s = −I_L ẇ_s
            a[(3, c)] = -i_l * acc_s[c] / ib;
            a[(4, c)] = p.omega_lo * acc_s[c];
        }
        a[(3, 4)] -= ic / ib;
        a[(4, 4)] -= p.omega_lo;
        a
    }

    /// Closed-loop poles other than the one at s = 0. That one is the free motion of the
    /// coupled inertia (a pure inertia has a pole at the origin, Y = 1/(I s)); the paper's
    /// characteristic equation 1 + G(s) = 0 excludes it too.
    pub fn poles(&self) -> Result<Vec<Complex<f64>>> {
        let mut eig = eigenvalues(&self.state_matrix())?;
        let scale = eig.iter().map(|z| z.norm()).fold(0.0, f64::max).max(1.0);
        let (idx, smallest) = eig.iter().enumerate().map(|(i, z)| (i, z.norm())).fold(
            (0, f64::INFINITY),
            |acc, x| if x.1 < acc.1 { x } else { acc },
        );
        if smallest > 1e-7 * scale {
            return Err(DesignError::NoSolution(format!(
                "expected the free-motion pole at s = 0, smallest pole has |s| = {smallest:e}"
            )));
        }
        eig.remove(idx);
        Ok(eig)
    }

    /// True if every pole (but the free-motion one) has a negative real part.
    pub fn is_stable(&self) -> Result<bool> {
        let poles = self.poles()?;
        Ok(poles.iter().all(|z| z.re < -1e-9))
    }

    /// Two-port admittance of the drive, eq (3): [w_s; w_m] = Y_e [τ_s; τ_m] at s.
    pub fn drive_admittance(&self, s: Complex<f64>) -> Matrix2<Complex<f64>> {
        let p = &self.params;
        let zc = Complex::new(p.k_c(), 0.0) / s + p.b_c;
        let z = Matrix2::new(s * p.i_s + zc, -zc, -zc, s * p.i_m + zc);
        // 2x2 inverse by hand (nalgebra's needs a real field for the generic path).
        let det = z[(0, 0)] * z[(1, 1)] - z[(0, 1)] * z[(1, 0)];
        Matrix2::new(
            z[(1, 1)] / det,
            -z[(0, 1)] / det,
            -z[(1, 0)] / det,
            z[(0, 0)] / det,
        )
    }

    /// Closed-loop drive admittance at the sensor port, eq (6).
    pub fn sensor_admittance(&self, s: Complex<f64>) -> Complex<f64> {
        let y = self.drive_admittance(s);
        let yd = Complex::new(1.0, 0.0) / (s * self.virtual_inertia);
        y[(0, 0)] + y[(0, 1)] * self.k_p * (yd - y[(1, 0)]) / (y[(1, 1)] * self.k_p + 1.0)
    }

    /// Y_e^h(s) = Y_e^s / (1 + [H_i + Z_L] Y_e^s), eq (14), with H_i of eq (11), Z_L of eq (7).
    pub fn human_admittance(&self, s: Complex<f64>) -> Complex<f64> {
        let p = &self.params;
        let ys = self.sensor_admittance(s);
        let hi = s * (self.ic * p.omega_lo) / (s + p.omega_lo);
        let zl = s * (p.i_arm + p.i_h);
        ys / ((hi + zl) * ys + 1.0)
    }
}

/// Fig. 9: 20 log10 |Y_e^h(j 2π f)| for I_c relative to I_c = 0, on the simplified model.
pub fn admittance_gain_db(base: &SimplifiedModel, ic: f64, freq_hz: f64) -> f64 {
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * freq_hz);
    let with = SimplifiedModel { ic, ..*base }.human_admittance(s).norm();
    let without = SimplifiedModel { ic: 0.0, ..*base }
        .human_admittance(s)
        .norm();
    20.0 * (with / without).log10()
}

/// Eq (9) found numerically: the smallest Ī with a stable coupled system (I_c = 0).
pub fn numeric_min_virtual_inertia(base: &SimplifiedModel) -> Result<f64> {
    let analytic = base.params.min_virtual_inertia();
    super::bisect(analytic * 0.01, analytic * 100.0, |ib| {
        SimplifiedModel {
            virtual_inertia: ib,
            ic: 0.0,
            ..*base
        }
        .is_stable()
    })
}

/// Eq (13) found numerically: the most negative I_c with a stable coupled system (Ī as given).
pub fn numeric_ic_lower_bound(base: &SimplifiedModel) -> Result<f64> {
    let analytic = base.params.ic_lower_bound();
    super::bisect(analytic * 3.0, 0.0, |ic| {
        SimplifiedModel { ic, ..*base }.is_stable()
    })
}
