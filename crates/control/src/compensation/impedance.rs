//! Virtual impedance compensation, Lee & Sankai 2005 eq (10):
//!
//! ```text
//! τ_a = (I_h − I_v) θ̈ + (D_h − D_v) θ̇ + (M_h − M_v) g l_h · s · sin φ + (C_a − C_v) tanh(θ̇ / ε)
//! ```
//!
//! Substituted into the joint model eq (9) it leaves the wearer moving the virtual joint of
//! eq (11). `φ` is the segment's angle from its hanging position and `s = gravity_sign` its
//! sign relative to θ (see [`ImpedanceConfig`]); `sign θ̇` is replaced by `tanh(θ̇ / ε)`, which
//! equals it to within 2 % for |θ̇| > 2.3 ε but is continuous through zero, so velocity noise
//! around a reversal does not make the Coulomb term chatter between ±(C_a − C_v).

use super::config::{EstimateSource, ImpedanceConfig, JointKind};

/// The compensating torque of eq (10), N m. `hip_angle` is the same leg's hip angle (used only
/// through `gravity_hip_coupling`).
pub fn impedance_torque<K: JointKind>(
    c: &ImpedanceConfig<K>,
    angle: f32,
    hip_angle: f32,
    velocity: f32,
    acceleration: f32,
) -> f32 {
    torque_with(
        &ImpedanceCoefficients::new(c),
        angle,
        hip_angle,
        velocity,
        acceleration,
    )
}

/// The coefficients of eq (10)'s four terms, computed from the configuration once (in
/// [`crate::derived::Derived::new`]) with the very `f32` operations the tick performed, so
/// the torque is the same bit for bit; with the rest of the joint's [`ImpedanceConfig`] the tick
/// reads, copied, so the tick needs no joint-kind-specific configuration (one body for hips and
/// knees, inlined into the compensation's loop over the joints).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImpedanceCoefficients {
    /// `I_h − I_v`, kg m².
    pub inertia: f32,
    /// `D_h − D_v`, N m s/rad.
    pub viscous: f32,
    /// `(M_h − M_v) g l_h · s`, N m.
    pub gravity: f32,
    /// `C_a − C_v`, N m.
    pub coulomb: f32,
    /// [`ImpedanceConfig::enabled`].
    pub enabled: bool,
    /// [`ImpedanceConfig::gravity_sign`].
    pub gravity_sign: f32,
    /// [`ImpedanceConfig::gravity_hip_coupling`].
    pub gravity_hip_coupling: f32,
    /// [`ImpedanceConfig::gravity_offset`].
    pub gravity_offset: f32,
    /// [`ImpedanceConfig::coulomb_smoothing`].
    pub coulomb_smoothing: f32,
    /// [`ImpedanceConfig::source`].
    pub source: EstimateSource,
}

impl ImpedanceCoefficients {
    /// The coefficients of `c`.
    pub fn new<K: JointKind>(c: &ImpedanceConfig<K>) -> Self {
        Self {
            inertia: c.inertia - c.virtual_inertia,
            viscous: c.viscous - c.virtual_viscous,
            gravity: (c.gravity - c.virtual_gravity) * c.gravity_sign,
            coulomb: c.coulomb - c.virtual_coulomb,
            enabled: c.enabled,
            gravity_sign: c.gravity_sign,
            gravity_hip_coupling: c.gravity_hip_coupling,
            gravity_offset: c.gravity_offset,
            coulomb_smoothing: c.coulomb_smoothing,
            source: c.source,
        }
    }
}

/// [`impedance_torque`] with the coefficients computed beforehand (`k` must be
/// `ImpedanceCoefficients::new(c)`).
#[inline]
pub fn torque_with(
    k: &ImpedanceCoefficients,
    angle: f32,
    hip_angle: f32,
    velocity: f32,
    acceleration: f32,
) -> f32 {
    let phi = k.gravity_sign * angle + k.gravity_hip_coupling * hip_angle + k.gravity_offset;
    k.inertia * acceleration
        + k.viscous * velocity
        + k.gravity * super::sine::sin(phi)
        + k.coulomb * super::tanh::tanh(velocity / k.coulomb_smoothing)
}
