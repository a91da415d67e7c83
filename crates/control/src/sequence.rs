//! The task sequences behind one trait, dispatched through an enum (no `dyn`, no heap).
//!
//! Each task of the wearer is a [`Sequence`]: HAL-3 walking, standing up and going up stairs
//! (Kawamoto & Sankai 2005, §3.3), HAL-5 walking support (Suzuki et al. 2007, §4), and
//! standby. A sequence owns its phase logic and says, per joint, what the phase asks for (a
//! [`JointCommand`]); the controller owns everything around it (input checks, compensation,
//! ramps, the safety envelope and the monitor). So a sequence, the hazards it must avoid and
//! its tests sit together, and adding one means one variant of [`Sequences`].
//!
//! The contract every sequence keeps (checked by `tests/exploration.rs` over every reachable
//! state, docs/safety/hazards.md):
//! - [`Sequence::enter`] returns a *safe* (non-assisting) phase, whatever the posture;
//! - every assisting phase is time-bounded (its timeout is at most
//!   [`crate::config::MAX_ASSIST_TICKS`]) and leaves to a non-assisting phase;
//! - assist re-arms only through the posture or event the sequence names (a seated posture for
//!   standing up, a step for walking and stairs), never by a timeout or a reset.

use crate::config::Config;
use crate::phase::stairs::Stairs;
use crate::phase::stand_up::StandUp;
use crate::phase::walking::Walking;
use crate::phase::{JointCommand, SensorView};
use crate::support::WalkSupport;
use exo_frames::{JOINTS, Joint, JointMode, LEGS, Leg, Phase, Task};

/// What a sequence reads each tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SequenceInput {
    /// The last valid readings.
    pub view: SensorView,
    /// Joint velocity, rad/s (measured, or the compensation's estimate).
    pub velocity: [f32; JOINTS],
}

/// A task's phase sequence.
pub trait Sequence: Sized {
    /// The sequence on entering its task (or after a fault): always a non-assisting phase.
    fn enter(config: &Config, input: &SequenceInput) -> Self;
    /// One tick.
    fn step(&mut self, config: &Config, input: &SequenceInput);
    /// True in the phase from which a task switch is allowed.
    fn is_safe(&self) -> bool;
    /// The phase of a leg.
    fn phase(&self, leg: Leg) -> Phase;
    /// Ticks the leg has spent in its phase.
    fn phase_ticks(&self, leg: Leg) -> u32;
    /// What the phase asks of a joint this tick.
    fn command(&self, config: &Config, input: &SequenceInput, joint: Joint) -> JointCommand;
}

/// No sequence: every joint free (joint-level compensation alone acts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Standby;

impl Sequence for Standby {
    fn enter(_: &Config, _: &SequenceInput) -> Self {
        Standby
    }
    fn step(&mut self, _: &Config, _: &SequenceInput) {}
    fn is_safe(&self) -> bool {
        true
    }
    fn phase(&self, _: Leg) -> Phase {
        Phase::Idle
    }
    fn phase_ticks(&self, _: Leg) -> u32 {
        0
    }
    fn command(&self, _: &Config, _: &SequenceInput, _: Joint) -> JointCommand {
        JointCommand::without_assist(JointMode::Free)
    }
}

/// The running task's sequence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sequences {
    /// [`Task::Standby`].
    Standby(Standby),
    /// [`Task::Walk`].
    Walk(Walking),
    /// [`Task::StandUp`].
    StandUp(StandUp),
    /// [`Task::Stairs`].
    Stairs(Stairs),
    /// [`Task::WalkSupport`].
    WalkSupport(WalkSupport),
}

/// Runs `$body` with `$s` bound to the running sequence, whatever its type.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            Sequences::Standby($s) => $body,
            Sequences::Walk($s) => $body,
            Sequences::StandUp($s) => $body,
            Sequences::Stairs($s) => $body,
            Sequences::WalkSupport($s) => $body,
        }
    };
}

impl Sequences {
    /// The sequence of `task`, entered now.
    pub fn enter(task: Task, config: &Config, input: &SequenceInput) -> Self {
        let mut s = Sequences::Standby(Standby);
        s.switch(task, config, input);
        s
    }

    /// The task this sequence runs.
    pub fn task(&self) -> Task {
        match self {
            Sequences::Standby(_) => Task::Standby,
            Sequences::Walk(_) => Task::Walk,
            Sequences::StandUp(_) => Task::StandUp,
            Sequences::Stairs(_) => Task::Stairs,
            Sequences::WalkSupport(_) => Task::WalkSupport,
        }
    }

    /// Back to the safe phase of the same task.
    pub fn reset(&mut self, config: &Config, input: &SequenceInput) {
        self.switch(self.task(), config, input);
    }

    /// Enters `task`'s sequence in place (a task switch, a reset, and [`Self::enter`]): only
    /// the entered variant is built and stored, instead of a whole enum built aside and copied
    /// over (a copy of the largest variant, done byte-wise where its fields sit at odd
    /// offsets: ≈ 500 instructions on a task switch).
    pub fn switch(&mut self, task: Task, config: &Config, input: &SequenceInput) {
        match task {
            Task::Standby => *self = Sequences::Standby(Standby::enter(config, input)),
            Task::Walk => *self = Sequences::Walk(Walking::enter(config, input)),
            Task::StandUp => *self = Sequences::StandUp(StandUp::enter(config, input)),
            Task::Stairs => *self = Sequences::Stairs(Stairs::enter(config, input)),
            Task::WalkSupport => {
                *self = Sequences::WalkSupport(WalkSupport::STANDING);
                if let Sequences::WalkSupport(w) = self {
                    w.start_at(input);
                }
            }
        }
    }

    /// One tick.
    pub fn step(&mut self, config: &Config, input: &SequenceInput) {
        each!(self, s => s.step(config, input))
    }

    /// True in the phase from which a task switch is allowed.
    pub fn is_safe(&self) -> bool {
        each!(self, s => s.is_safe())
    }

    /// The phase of a leg.
    pub fn phase(&self, leg: Leg) -> Phase {
        each!(self, s => s.phase(leg))
    }

    /// Ticks the leg has spent in its phase.
    pub fn phase_ticks(&self, leg: Leg) -> u32 {
        each!(self, s => s.phase_ticks(leg))
    }

    /// What the phase asks of a joint this tick.
    pub fn command(&self, config: &Config, input: &SequenceInput, joint: Joint) -> JointCommand {
        each!(self, s => s.command(config, input, joint))
    }

    /// What the phase asks of every joint this tick, in joint order: [`Self::command`] for
    /// each, with one dispatch on the running sequence instead of one a joint.
    pub fn commands(&self, config: &Config, input: &SequenceInput) -> [JointCommand; JOINTS] {
        each!(self, s => Joint::ALL.map(|joint| s.command(config, input, joint)))
    }

    /// Each leg's phase and the ticks it has spent in it ([`Self::phase`] and
    /// [`Self::phase_ticks`]), with one dispatch.
    pub fn phases(&self) -> ([Phase; LEGS], [u32; LEGS]) {
        each!(self, s => (Leg::ALL.map(|leg| s.phase(leg)), Leg::ALL.map(|leg| s.phase_ticks(leg))))
    }

    /// The reference being tracked, angle and velocity per joint, if the sequence tracks one.
    pub fn reference(&self) -> Option<([f32; JOINTS], [f32; JOINTS])> {
        match self {
            Sequences::WalkSupport(w) => Some(w.reference()),
            _ => None,
        }
    }
}
