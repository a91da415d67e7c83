//! The controller: the one entry point called every tick.
//!
//! The tick pipeline (`docs/architecture.md`):
//!
//! 1. **input check** ([`crate::input`]): sequence, staleness, field validation → which
//!    joints get the safe torque, and which faults to flag;
//! 2. **compensation** ([`crate::compensation`]): velocity/acceleration estimates and the
//!    impedance, admittance and inertia terms (`valid` = the joint's readings are valid,
//!    `enabled` = the joint is not on the safe torque);
//! 3. **task switch**: accepted only while the running sequence is in its safe phase;
//! 4. **state machine** of the task ([`crate::phase`], [`crate::support`]) → joint modes,
//!    rectangular assist (through [`crate::ramp`]) or PD tracking;
//! 5. `requested = assist + tracking + impedance + admittance + inertia`;
//! 6. **safety envelope** ([`crate::safety`]) → `commanded`, the torque frame.

use crate::compensation::{Compensation, CompensationInput, CompensationOutput};
use crate::config::{Config, ConfigError};
use crate::input::{InputMonitor, Verdict};
use crate::phase::stairs::Stairs;
use crate::phase::stand_up::StandUp;
use crate::phase::walking::Walking;
use crate::phase::{JointCommand, SensorView};
use crate::ramp::Ramps;
use crate::safety::Envelope;
use crate::support::intention::Intention;
use crate::support::tracking::{Tracking, TrackingOutput};
use exo_frames::{
    DiagnosticsFrame, Fault, FaultFlags, JOINTS, Joint, JointMode, LEGS, Leg, Phase, SensorFrame,
    Task, TorqueFrame, safety_bits,
};

/// The exo controller for both legs.
///
/// Call exactly one of [`Controller::step`] (a sensor frame arrived this tick) or
/// [`Controller::stale_tick`] (none arrived) every 1 ms tick; read
/// [`Controller::diagnostics`] afterwards. No method allocates or panics, whatever the input.
///
/// ```
/// use exo_control::{Config, Controller};
/// use exo_control::frames::{SensorFrame, Task};
///
/// let mut c = Controller::new(&Config::default()).expect("the seed defaults are valid");
/// let frame = SensorFrame { seq: 1, task: Task::Walk.code(), ..SensorFrame::default() };
/// let torque = c.step(&frame);
/// assert_eq!(torque.seq, 1);
/// assert_eq!(c.diagnostics().task, Task::Walk.code());
/// ```
#[derive(Clone, Debug)]
pub struct Controller {
    config: Config,
    tick: u64,
    task: Task,
    input: InputMonitor,
    compensation: Compensation,
    compensation_out: CompensationOutput,
    walking: Walking,
    stand_up: StandUp,
    stairs: Stairs,
    intention: Intention,
    tracking: Tracking,
    ramps: Ramps,
    envelope: Envelope,
    last: TorqueFrame,
    diagnostics: DiagnosticsFrame,
}

impl Controller {
    /// Builds a controller from a configuration, which is validated first. The controller
    /// starts in [`Task::Standby`] at tick 0; the first frame's task request is accepted.
    pub fn new(config: &Config) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            tick: 0,
            task: Task::Standby,
            input: InputMonitor::new(),
            compensation: Compensation::new(&config.compensation),
            compensation_out: CompensationOutput::default(),
            walking: Walking::new(),
            stand_up: StandUp::default(),
            stairs: Stairs::new(),
            intention: Intention::new(0),
            tracking: Tracking::default(),
            ramps: Ramps::default(),
            envelope: Envelope::default(),
            last: TorqueFrame::default(),
            diagnostics: DiagnosticsFrame::default(),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The running task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// Ticks since construction (one per `step` or `stale_tick`).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The internals of the last tick.
    pub fn diagnostics(&self) -> &DiagnosticsFrame {
        &self.diagnostics
    }

    /// One 1 ms tick with a new sensor frame: returns the torque frame to command.
    pub fn step(&mut self, sensors: &SensorFrame) -> TorqueFrame {
        self.tick = self.tick.wrapping_add(1);
        let verdict = self.input.on_frame(sensors, &self.config);
        let mut faults = verdict.faults;
        let mut d = DiagnosticsFrame {
            seq: sensors.seq,
            tick: self.tick,
            invalid_fields: verdict.invalid.0,
            requested_task: sensors.task,
            ..DiagnosticsFrame::default()
        };

        if verdict.fresh {
            let mut enabled = [false; JOINTS];
            for (j, e) in enabled.iter_mut().enumerate() {
                *e = !verdict.safe(j);
            }
            let input = CompensationInput {
                angle: sensors.angle,
                velocity: sensors.velocity,
                velocity_measured: sensors.velocity_measured,
                interaction_torque: sensors.interaction_torque,
                valid: verdict.joint_valid,
                enabled,
            };
            self.compensation.step(
                &self.config.compensation,
                &input,
                &mut self.compensation_out,
            );
        }

        let view = *self.input.view();
        let requested = Task::from_code(sensors.task).filter(|_| verdict.fresh);
        if let Some(requested) = requested
            && requested != self.task
        {
            if self.sequence_safe() {
                self.task = requested;
                self.reset_sequence(&view);
            } else {
                faults.set(Fault::TaskSwitchRejected);
            }
        }

        // A sequence only runs on a trusted stream with every FRF valid; otherwise it is held
        // in its safe phase, from which it restarts when the input is good again.
        let sequences_ok = verdict.fresh && verdict.stream_ok && verdict.frf_ok;
        let mut tracking = TrackingOutput::default();
        if sequences_ok {
            self.step_sequence(&view);
            if self.task == Task::WalkSupport {
                tracking = self.tracking.step(
                    &self.config,
                    &self.intention,
                    &view.angle,
                    &self.compensation_out.velocity,
                );
            }
        } else {
            self.reset_sequence(&view);
        }

        self.finish(&verdict, &view, &tracking, faults, &mut d)
    }

    /// One 1 ms tick in which no sensor frame arrived.
    ///
    /// Fewer than `Config::safety.stale_ticks` missing frames in a row hold the last command
    /// (through the envelope) and freeze the state machines; at the limit the input is stale:
    /// every joint goes to the safe torque and the sequence to its safe phase, and
    /// `recovery_frames` in-order frames are needed before assistance resumes.
    pub fn stale_tick(&mut self) -> TorqueFrame {
        self.tick = self.tick.wrapping_add(1);
        let verdict = self.input.on_missing(&self.config);
        let view = *self.input.view();
        if verdict.stream_ok {
            let last = self.last;
            let out = self.envelope.apply(
                &self.config.safety,
                &last.torque,
                &view.angle,
                &[false; JOINTS],
            );
            let mut frame = TorqueFrame {
                tick: self.tick,
                torque: out.torque,
                faults: out.faults.0,
                ..last
            };
            frame.reserved = [0; 5];
            let d = &mut self.diagnostics;
            d.tick = self.tick;
            d.stale_ticks = self.input.stale_ticks();
            d.commanded = out.torque;
            d.requested = last.torque;
            d.faults = out.faults.0;
            d.safety = out.bits;
            self.last = frame;
            return frame;
        }
        self.reset_sequence(&view);
        let mut d = DiagnosticsFrame {
            seq: self.last.seq,
            tick: self.tick,
            requested_task: self.diagnostics.requested_task,
            ..DiagnosticsFrame::default()
        };
        self.finish(
            &verdict,
            &view,
            &TrackingOutput::default(),
            verdict.faults,
            &mut d,
        )
    }

    /// True if the running sequence is in its safe phase (a task switch is allowed).
    fn sequence_safe(&self) -> bool {
        match self.task {
            Task::Standby => true,
            Task::Walk => self.walking.is_safe(),
            Task::StandUp => self.stand_up.is_safe(),
            Task::Stairs => self.stairs.is_safe(),
            Task::WalkSupport => self.intention.is_safe(),
        }
    }

    fn reset_sequence(&mut self, view: &SensorView) {
        match self.task {
            Task::Standby => {}
            Task::Walk => self.walking.reset(),
            Task::StandUp => self.stand_up.reset(&self.config, view),
            Task::Stairs => self.stairs.reset(),
            Task::WalkSupport => {
                self.intention.reset(self.tick);
                self.tracking.reset(&view.angle);
            }
        }
    }

    fn step_sequence(&mut self, view: &SensorView) {
        match self.task {
            Task::Standby => {}
            Task::Walk => self.walking.step(&self.config, view),
            Task::StandUp => self.stand_up.step(&self.config, view),
            Task::Stairs => self.stairs.step(&self.config, view),
            Task::WalkSupport => self.intention.step(&self.config, view, self.tick),
        }
    }

    fn leg_phase(&self, leg: Leg) -> (Phase, u32) {
        match self.task {
            Task::Standby => (Phase::Idle, 0),
            Task::Walk => (self.walking.phase(leg), self.walking.phase_ticks(leg)),
            Task::StandUp => (self.stand_up.phase(), self.stand_up.phase_ticks()),
            Task::Stairs => (self.stairs.phase(leg), self.stairs.phase_ticks(leg)),
            Task::WalkSupport => (self.intention.phase(leg), self.intention.phase_ticks(leg)),
        }
    }

    fn joint_command(&self, joint: Joint) -> JointCommand {
        let c = &self.config;
        match self.task {
            Task::Standby => JointCommand::without_assist(JointMode::Free),
            Task::Walk => self.walking.command(&c.walk, joint),
            Task::StandUp => self.stand_up.command(&c.stand_up, joint),
            Task::Stairs => self.stairs.command(&c.stairs, joint),
            Task::WalkSupport => match self.intention.phase(joint.leg()) {
                Phase::Swing => JointCommand::without_assist(JointMode::Tracking),
                _ => JointCommand::without_assist(JointMode::Hold),
            },
        }
    }

    /// Steps 5–6 of the pipeline and the diagnostics, shared by `step` and `stale_tick`.
    fn finish(
        &mut self,
        verdict: &Verdict,
        view: &SensorView,
        tracking: &TrackingOutput,
        mut faults: FaultFlags,
        d: &mut DiagnosticsFrame,
    ) -> TorqueFrame {
        let comp = self.compensation_out;
        let mut safe = [false; JOINTS];
        let mut mode = [0u8; JOINTS];
        for joint in Joint::ALL {
            let j = joint as usize;
            let mut cmd = self.joint_command(joint);
            let mut track = tracking.torque[j];
            if verdict.safe(j) {
                safe[j] = true;
                cmd = JointCommand::without_assist(JointMode::Safe);
                track = 0.0;
                self.ramps[j].reset();
                d.safety[j] |= if verdict.stream_ok {
                    safety_bits::SAFE_INVALID
                } else {
                    safety_bits::SAFE_STALE
                };
            }
            let assist = self.ramps[j].update(cmd.assist, self.config.ramp.assist_ticks);
            mode[j] = cmd.mode.code();
            d.assist[j] = assist;
            d.tracking[j] = track;
            d.requested[j] =
                assist + track + comp.impedance[j] + comp.admittance[j] + comp.inertia[j];
        }
        if !verdict.stream_ok {
            // Every tick of an untrusted stream (stale, or recovering after a gap/repeat).
            faults.set(Fault::StaleInput);
        }
        if safe.iter().any(|s| *s) && verdict.stream_ok {
            faults.set(Fault::InvalidInput);
        }
        let out = self
            .envelope
            .apply(&self.config.safety, &d.requested, &view.angle, &safe);
        faults.0 |= out.faults.0;
        for j in 0..JOINTS {
            d.safety[j] |= out.bits[j];
        }

        let mut phase = [0u8; LEGS];
        for leg in Leg::ALL {
            let (p, ticks) = self.leg_phase(leg);
            phase[leg as usize] = p.code();
            d.phase_ticks[leg as usize] = ticks;
        }
        d.impedance = comp.impedance;
        d.admittance = comp.admittance;
        d.inertia = comp.inertia;
        d.commanded = out.torque;
        d.velocity = comp.velocity;
        d.acceleration = comp.acceleration;
        d.acceleration_filtered = comp.acceleration_filtered;
        d.observer_angle = comp.observer_angle;
        d.observer_velocity = comp.observer_velocity;
        d.lq_integral = comp.lq_integral;
        // The reference being tracked: the gait PD's in walking support, else the admittance
        // model's.
        if self.task == Task::WalkSupport {
            d.reference_angle = tracking.reference_angle;
            d.reference_velocity = tracking.reference_velocity;
        } else {
            d.reference_angle = comp.reference_angle;
            d.reference_velocity = comp.reference_velocity;
        }
        d.stale_ticks = self.input.stale_ticks();
        d.seq_gaps = self.input.seq_gaps();
        d.faults = faults.0;
        d.task = self.task.code();
        d.phase = phase;
        d.mode = mode;
        self.diagnostics = *d;

        let frame = TorqueFrame {
            seq: d.seq,
            tick: self.tick,
            torque: out.torque,
            faults: faults.0,
            task: self.task.code(),
            phase,
            mode,
            reserved: [0; 5],
        };
        self.last = frame;
        frame
    }
}
