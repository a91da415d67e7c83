//! `exo design stability`: the coupled-stability analyses of Aguirre-Ollinger et al. 2010 (Aguirre-Ollinger et
//! al.), each on the model its figure belongs to.
//!
//! **Simplified model** (Aguirre-Ollinger et al. 2010 Fig. 6–8): the drive is the motor inertia I_m coupled by the
//! cable (stiffness k_c, damping b_c) to the output inertia I_s; the torque sensor sits between
//! I_s and the load I_arm + I_h (eq (7)); the minimal admittance controller is a pure-inertia
//! model Ȳ = 1/(Ī s) (eq (4)) followed by proportional velocity tracking τ_m = k_p (w_ref − w_m)
//! (eq (5)); emulated inertia compensation is H_i(s) = I_c ω_lo s / (s + ω_lo) (eq (11)) on the
//! output-shaft velocity, in parallel with the load (eq (12)). From it:
//! - the minimum stable virtual inertia, eq (9) (and its approximation eq (10), Ī ≥ I_m), both
//!   in closed form and found numerically from the closed-loop poles;
//! - the lower bound on I_c, eq (13), in closed form and numerically (Appendix B sets Ī = I_m);
//! - the gain of Y_e^h (eq (14)) at 1 Hz for I_c = −0.8 (I_arm + I_h) relative to I_c = 0
//!   (Fig. 9), from the two-port admittance of the drive, eq (3) and (6).
//!
//! **Detailed model** (Aguirre-Ollinger et al. 2010 Fig. 10, §7.3): the same physical drive and arm, coupled to the
//! leg Z_h = (I_h s² + b_h s + k_h)/s (eq (19)), under OUR controller as exo-control runs it:
//! see [`detailed`]. The threshold α_i of eq (20) is where its closed-loop poles leave the unit
//! circle.

pub mod detailed;
pub mod simplified;

pub use detailed::{DetailedModel, SensorPort, alpha_threshold};
pub use simplified::SimplifiedModel;

use exo_control::compensation::inertia::{inertia_gain_bound, inertia_gain_threshold};
use exo_control::config::TorqueSensorLocation;

/// The smallest shank-and-foot inertia about the knee the controller's bound is designed for,
/// kg m² (the threshold shrinks with the limb inertia, so the smallest adult limb is the worst
/// case; docs/control/stability.md).
pub const BOUND_LIMB_INERTIA: f64 = 0.2;

/// The bound exo-control enforces on `I_c` for a torque-sensor location and a least wearer
/// damping, beside the analysis it comes from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ControllerBound {
    /// Where the torque sensor sits (`device.torque_sensor`).
    pub location: &'static str,
    /// The least wearer damping stated (`inertia.min_wearer_damping`), N m s/rad.
    pub min_wearer_damping: f64,
    /// The limb inertia of the analysis, kg m².
    pub limb_inertia: f64,
    /// The threshold exo-control's table gives (interpolated), kg m².
    pub table_threshold: f64,
    /// The threshold of the detailed-model analysis at that damping (none: stable down to the
    /// search's end, or unstable at I_c = 0), kg m².
    pub analysis_threshold: Option<f64>,
    /// What exo-control accepts: `I_c` in [bound, 0], kg m².
    pub bound: f64,
}

/// The detailed model with the sensor at `location`, the leg of `b_h` damping and
/// [`BOUND_LIMB_INERTIA`]: the model of the controller's bound table.
pub fn bound_model(location: TorqueSensorLocation, b_h: f64) -> DetailedModel {
    let mut d = DetailedModel::seed_with_our_controller();
    d.port = match location {
        TorqueSensorLocation::DriveSide => SensorPort::S,
        TorqueSensorLocation::Cuff => SensorPort::P,
    };
    d.params.b_h = b_h;
    d.params.i_h = BOUND_LIMB_INERTIA;
    d
}

/// exo-control's bound on `I_c` for `location` and `min_wearer_damping`, and the analysis at
/// that damping, so `exo design stability` reports what the controller enforces.
pub fn controller_bound(
    location: TorqueSensorLocation,
    min_wearer_damping: f64,
) -> crate::Result<ControllerBound> {
    if !(min_wearer_damping.is_finite() && min_wearer_damping >= 0.0) {
        return Err(crate::DesignError::Parameter(format!(
            "the least wearer damping must be a non-negative number, got {min_wearer_damping}"
        )));
    }
    let analysis_threshold = if min_wearer_damping > 0.0 {
        alpha_threshold(&bound_model(location, min_wearer_damping))?.ic
    } else {
        Some(0.0)
    };
    let b = min_wearer_damping as f32;
    Ok(ControllerBound {
        location: location.name(),
        min_wearer_damping,
        limb_inertia: BOUND_LIMB_INERTIA,
        table_threshold: f64::from(inertia_gain_threshold(location, b)),
        analysis_threshold,
        bound: f64::from(inertia_gain_bound(location, b)),
    })
}

/// Aguirre-Ollinger et al. 2010 §7.3 parameters of the physical exoskeleton and the human limb.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StabilityParameters {
    /// Motor inertia reflected on the output shaft, kg m².
    pub i_m: f64,
    /// Output drive inertia (cable to torque sensor), kg m².
    pub i_s: f64,
    /// Exoskeleton arm inertia, kg m².
    pub i_arm: f64,
    /// Natural frequency of the drive, eq (33), rad/s.
    pub omega_ne: f64,
    /// Inertia compensator low-pass cutoff, rad/s (4 Hz).
    pub omega_lo: f64,
    /// Cable damping b_c, N m s/rad (the paper neglects it: 0).
    pub b_c: f64,
    /// Human limb inertia, kg m².
    pub i_h: f64,
    /// Human limb damping, N m s/rad.
    pub b_h: f64,
    /// Human limb stiffness, N m/rad.
    pub k_h: f64,
}

impl Default for StabilityParameters {
    fn default() -> Self {
        Self {
            i_m: 0.0059,
            i_s: 0.0091,
            i_arm: 0.185,
            omega_ne: 1131.0,
            omega_lo: 25.1,
            b_c: 0.0,
            i_h: 0.26,
            b_h: 2.0,
            k_h: 11.0,
        }
    }
}

impl StabilityParameters {
    /// Cable stiffness from eq (33): k_c = ω_n,e² I_m I_s / (I_m + I_s).
    pub fn k_c(&self) -> f64 {
        self.omega_ne * self.omega_ne * self.i_m * self.i_s / (self.i_m + self.i_s)
    }

    /// Eq (9): the smallest virtual inertia for which the simplified coupled system is stable.
    pub fn min_virtual_inertia(&self) -> f64 {
        let load = self.i_arm + self.i_h;
        self.i_m * load / (self.i_s + load)
    }

    /// Eq (13): I_c ≥ −(I_h + I_arm + I_m).
    pub fn ic_lower_bound(&self) -> f64 {
        -(self.i_h + self.i_arm + self.i_m)
    }

    /// Eq (20): the compensator gain that scales the leg inertia by α_i.
    pub fn ic_for_alpha(&self, alpha: f64) -> f64 {
        (alpha - 1.0) * self.i_h - self.i_arm
    }

    /// Eq (20) solved for α_i.
    pub fn alpha_for_ic(&self, ic: f64) -> f64 {
        1.0 + (ic + self.i_arm) / self.i_h
    }

    /// Checks that every parameter is finite and physical.
    pub fn validate(&self) -> crate::Result<()> {
        let positive = [
            ("i_m", self.i_m),
            ("i_s", self.i_s),
            ("i_arm", self.i_arm),
            ("omega_ne", self.omega_ne),
            ("omega_lo", self.omega_lo),
            ("i_h", self.i_h),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::DesignError::Parameter(format!(
                    "{name} must be a positive number, got {v}"
                )));
            }
        }
        for (name, v) in [("b_c", self.b_c), ("b_h", self.b_h), ("k_h", self.k_h)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(crate::DesignError::Parameter(format!(
                    "{name} must be a non-negative number, got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// Finds, by bisection on [lo, hi], the boundary between `stable(lo)` and `stable(hi)`, which
/// must differ. Returns the boundary to a relative width of 1e-10.
pub fn bisect(
    mut lo: f64,
    mut hi: f64,
    stable: impl Fn(f64) -> crate::Result<bool>,
) -> crate::Result<f64> {
    let s_lo = stable(lo)?;
    let s_hi = stable(hi)?;
    if s_lo == s_hi {
        return Err(crate::DesignError::NoSolution(format!(
            "no stability boundary between {lo} and {hi} (both {})",
            if s_lo { "stable" } else { "unstable" }
        )));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (hi - lo).abs() <= 1e-10 * mid.abs().max(1e-12) {
            break;
        }
        if stable(mid)? == s_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}
