//! Emulated inertia compensation, Aguirre-Ollinger et al. 2010, eq (11) and Fig. 10, and the
//! stability bound its gain is validated against (eq (13), evaluated on our controller).
//!
//! The acceleration estimate goes through the low-pass `H_lo` (default 4th-order Butterworth at
//! 4 Hz, two sections) and is multiplied by the negative gain `I_c`. In our torque convention
//! (torque positive in the positive-angle direction) the compensator torque is
//! `τ_ic = −I_c · H_lo(θ̈)`: for `I_c < 0` it pushes along the acceleration, so the wearer feels
//! the load inertia reduced by `|I_c|` below the filter's cutoff (eq (12): `H_i` adds to the load
//! impedance `Z_L`). The paper's eq (11) is the first-order version of the same filter.
//!
//! `I_c` is bounded by where the coupled loop of exoskeleton, controller and leg loses
//! stability (docs/control/stability.md): the bound depends on where the torque sensor sits
//! (`device.torque_sensor`) and on the wearer's own damping, of which the profile states a
//! lower bound (`min_wearer_damping`); the paper's eq (13) bound (−0.451 kg m²) holds only for
//! an ideal velocity loop and is far looser than our loop's (H-COMP-1).

use super::biquad::Cascade;
use super::config::InertiaConfig;
use crate::config::TorqueSensorLocation;

/// The fraction of the stability threshold that `I_c` may reach: a 20 % margin.
pub const INERTIA_GAIN_MARGIN: f32 = 0.8;

/// Wearer knee damping b_h of the threshold table, N m s/rad.
const TABLE_DAMPING: [f32; 4] = [0.25, 0.5, 1.0, 2.0];
/// `I_c` at which the coupled loop loses stability, kg m², for each [`TABLE_DAMPING`], with the
/// torque sensor between drive and arm (port S), and at the cuff (port P): `exo design stability
/// --torque-sensor drive-side|cuff --b-h B --i-h 0.2`, exo-control's default admittance design
/// on the compliant drive of Aguirre-Ollinger et al. 2010, §7.3, with the smallest adult
/// shank-and-foot inertia we design for, I_h = 0.2 kg m² (a smaller limb inertia has the smaller
/// threshold). Rounded toward zero. `crates/design/tests/stability.rs` recomputes every entry.
const THRESHOLD_DRIVE_SIDE: [f32; 4] = [-0.0801, -0.1395, -0.2253, -0.3405];
/// See [`THRESHOLD_DRIVE_SIDE`].
const THRESHOLD_CUFF: [f32; 4] = [-0.0454, -0.0805, -0.1357, -0.2217];

/// The `I_c` at which the loop loses stability for a wearer damping of at least `damping`, from
/// the table above: linear between its points (the threshold is concave in b_h, so this is on
/// the safe side), through 0 at b_h = 0, and held at the last point above it.
pub fn inertia_gain_threshold(location: TorqueSensorLocation, damping: f32) -> f32 {
    let table = match location {
        TorqueSensorLocation::DriveSide => &THRESHOLD_DRIVE_SIDE,
        TorqueSensorLocation::Cuff => &THRESHOLD_CUFF,
    };
    if damping.is_nan() || damping <= 0.0 {
        return 0.0;
    }
    let (mut b0, mut t0) = (0.0, 0.0);
    for (b1, t1) in TABLE_DAMPING.iter().zip(table) {
        if damping <= *b1 {
            return t0 + (t1 - t0) * (damping - b0) / (b1 - b0);
        }
        (b0, t0) = (*b1, *t1);
    }
    t0
}

/// The most negative `I_c` the controller accepts: [`INERTIA_GAIN_MARGIN`] of the threshold.
pub fn inertia_gain_bound(location: TorqueSensorLocation, damping: f32) -> f32 {
    INERTIA_GAIN_MARGIN * inertia_gain_threshold(location, damping)
}

/// The compensator state of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InertiaCompensator {
    lowpass: Cascade<2>,
    filtered: f32,
}

impl InertiaCompensator {
    /// One tick: returns `(H_lo(θ̈), τ_ic)`.
    pub fn step(&mut self, c: &InertiaConfig, acceleration: f32) -> (f32, f32) {
        self.filtered = self.lowpass.step(&c.sos, acceleration);
        (self.filtered, -c.gain * self.filtered)
    }

    /// Back to rest (zero filter state and output): the compensator is off in the config.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Last filtered acceleration, rad/s².
    pub fn filtered(&self) -> f32 {
        self.filtered
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.filtered.is_finite() && self.lowpass.is_finite()
    }

    /// The sum of every state [`Self::is_finite`] checks: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.filtered + self.lowpass.state_sum()
    }
}
