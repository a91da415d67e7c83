//! An identification becomes a compensation profile: the identified I, D, Mgl, C of a joint
//! (Lee & Sankai 2005 eq (1), `exo design identify`) written into that joint's impedance
//! compensation (eq (10)), with the virtual impedance in the proportions of the defaults'
//! criteria (§4–5 of the paper: 20 % of the inertia, 25 % of the viscous friction, no Coulomb
//! friction, the gravity moment kept).

use crate::error::{DesignError, Result};
use crate::identify::Identified;
use exo_control::Config;
use exo_control::compensation::{ImpedanceConfig, JointKind};
use exo_frames::Joint;

/// Virtual inertia as a share of the identified one.
pub const VIRTUAL_INERTIA_SHARE: f64 = 0.2;
/// Virtual viscous friction as a share of the identified one.
pub const VIRTUAL_VISCOUS_SHARE: f64 = 0.25;

/// `base` with `joint`'s impedance-compensation parameters set from `x`. The result is
/// validated: an identification that gives a non-physical value (a negative inertia, say) is an
/// error naming the field, not a profile.
pub fn with_identified(base: &Config, joint: Joint, x: &Identified) -> Result<Config> {
    let mut c = *base;
    let (i, d, g, co) = (
        x.inertia as f32,
        x.viscous as f32,
        x.gravity as f32,
        x.coulomb as f32,
    );
    fn set<K: JointKind>(imp: &mut ImpedanceConfig<K>, p: [f32; 4]) {
        let [i, d, g, co] = p;
        imp.inertia = i;
        imp.viscous = d;
        imp.gravity = g;
        imp.coulomb = co;
        imp.virtual_inertia = VIRTUAL_INERTIA_SHARE as f32 * i;
        imp.virtual_viscous = VIRTUAL_VISCOUS_SHARE as f32 * d;
        imp.virtual_gravity = g;
        imp.virtual_coulomb = 0.0;
    }
    let p = [i, d, g, co];
    match joint {
        Joint::LeftHip => set(&mut c.compensation.left_hip.impedance, p),
        Joint::LeftKnee => set(&mut c.compensation.left_knee.impedance, p),
        Joint::RightHip => set(&mut c.compensation.right_hip.impedance, p),
        Joint::RightKnee => set(&mut c.compensation.right_knee.impedance, p),
    }
    c.validate().map_err(|e| {
        DesignError::Parameter(format!(
            "the identified parameters of {} do not make a valid profile: {e}",
            joint.name()
        ))
    })?;
    Ok(c)
}
