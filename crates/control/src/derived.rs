//! The constants of the tick that depend only on the configuration, computed once.
//!
//! [`Derived::new`] is the one place they are computed: the controller calls it when it is built
//! and must call it again whenever its configuration is replaced, so they never disagree with the
//! configuration in use. Each is computed with exactly the `f32` operations the tick used to
//! perform on the configuration every tick, so every result is the same bit for bit.

use crate::compensation::{JointConstants, joint_constants};
use crate::config::Config;
use crate::safety::EnvelopeLimits;
use exo_frames::{JOINTS, PreparedLimits};

/// Everything derived from a [`Config`] for the tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Derived {
    /// The safety envelope's per-joint rate steps and extension caps.
    pub envelope: EnvelopeLimits,
    /// The compensation's per-joint constants: eq (10)'s coefficients (Lee & Sankai 2005),
    /// which stages read the Kalman observer.
    pub compensation: [JointConstants; JOINTS],
    /// The input checks' sensor limits, prepared so the range comparisons alone also reject
    /// non-finite readings.
    pub sensors: PreparedLimits,
}

impl Derived {
    /// The constants of `config` (a validated one; nothing here can fail or panic).
    pub fn new(config: &Config) -> Self {
        Self {
            envelope: EnvelopeLimits::new(&config.safety),
            compensation: joint_constants(&config.compensation),
            sensors: PreparedLimits::new(&config.sensors),
        }
    }
}
