//! HAL-5 intention-based walking support (Suzuki et al. 2007, §4.2–4.3): the FRF intention
//! estimator that allocates phases to the legs, and the PD tracking / constant-value control
//! that turns each leg's phase into torque.

pub mod intention;
pub mod tracking;

use crate::config::Config;
use crate::phase::JointCommand;
use crate::sequence::{Sequence, SequenceInput};
use exo_frames::{JOINTS, Joint, JointMode, Leg, Phase};
use intention::Intention;
use tracking::{Tracking, TrackingOutput};

/// Walking support as a task sequence: the intention estimator and the tracking it drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkSupport {
    intention: Intention,
    tracking: Tracking,
    out: TrackingOutput,
}

impl WalkSupport {
    /// Both legs standing, the reference at zero: [`Sequence::enter`] before its angles.
    pub const STANDING: Self = Self {
        intention: Intention::new(),
        tracking: Tracking::IDLE,
        out: TrackingOutput::ZERO,
    };

    /// The reference of a [`Self::STANDING`] support set to the measured angles: with it,
    /// [`crate::sequence::Sequences::switch`] builds walking support in place, from a constant
    /// and four stores, instead of building it aside and copying it in (which the compiler did
    /// byte-wise for its fields at odd offsets: ≈ 460 instructions on the switch's tick).
    pub fn start_at(&mut self, input: &SequenceInput) {
        self.tracking.start_at(&input.view.angle);
    }

    /// The intention estimator.
    pub fn intention(&self) -> &Intention {
        &self.intention
    }

    /// The reference tracked this tick, angle and velocity per joint.
    pub fn reference(&self) -> ([f32; JOINTS], [f32; JOINTS]) {
        (self.out.reference_angle, self.out.reference_velocity)
    }
}

impl Sequence for WalkSupport {
    /// Both legs standing; the reference starts at the measured angles.
    fn enter(_: &Config, input: &SequenceInput) -> Self {
        let mut s = Self::STANDING;
        s.start_at(input);
        s
    }

    fn step(&mut self, config: &Config, input: &SequenceInput) {
        self.intention.step(config, &input.view);
        self.tracking.step(
            config,
            &self.intention,
            &input.view.angle,
            &input.velocity,
            &mut self.out,
        );
    }

    /// True when both legs stand.
    fn is_safe(&self) -> bool {
        self.intention.is_safe()
    }

    fn phase(&self, leg: Leg) -> Phase {
        self.intention.phase(leg)
    }

    fn phase_ticks(&self, leg: Leg) -> u32 {
        self.intention.phase_ticks(leg)
    }

    /// Tracking in swing, constant-value control (hold) otherwise, Suzuki et al. 2007, §4.3.
    fn command(&self, _: &Config, _: &SequenceInput, joint: Joint) -> JointCommand {
        let mode = match self.intention.phase(joint.leg()) {
            Phase::Swing => JointMode::Tracking,
            _ => JointMode::Hold,
        };
        JointCommand::tracking(mode, self.out.torque[joint as usize])
    }
}
