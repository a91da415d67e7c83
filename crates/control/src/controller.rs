//! The controller: the one entry point called every tick.
//!
//! The tick pipeline (`docs/architecture.md`):
//!
//! 1. **input check** ([`crate::input`]): sequence, staleness, field validation and the
//!    plausibility checks ([`crate::plausibility`]) → which joints get the safe torque, and
//!    which faults to flag;
//! 2. **compensation** ([`crate::compensation`]): velocity/acceleration estimates and the
//!    impedance, admittance and inertia terms (`valid` = the joint's readings are valid,
//!    `enabled` = the joint is not on the safe torque);
//! 3. **task switch**: accepted only while the running sequence is in its safe phase
//!    (H-SWITCH-1);
//! 4. **sequence** of the task ([`crate::sequence`]) → joint modes, rectangular assist
//!    (through [`crate::ramp`], then faded before full extension and when the joint moves
//!    against it, [`crate::safety`]) or PD tracking;
//! 5. `requested = assist + tracking + impedance + admittance + inertia`;
//! 6. **safety envelope** ([`crate::safety`]) → the torque to command;
//! 7. **safety monitor** ([`crate::monitor`]): checks the invariants on that torque; once one is
//!    broken, the task's safe state (through the envelope again) is `commanded`, the torque
//!    frame, until the task is switched to standby.

use crate::compensation::{Compensation, CompensationInput, CompensationSink, Value};
use crate::config::{Config, ConfigError};
use crate::derived::Derived;
use crate::input::{InputMonitor, Verdict};
use crate::monitor::{Monitor, MonitorInput};
use crate::param_change::Transfer;
use crate::phase::SensorView;
use crate::plausibility::Plausibility;
use crate::ramp::Ramps;
use crate::safety::{Envelope, EnvelopeOutput, extension_fade, motion_gate};
use crate::sequence::{SequenceInput, Sequences};
use exo_frames::{
    DiagnosticsFrame, Fault, FaultFlags, JOINTS, JointMode, LEGS, Leg, MonitorCode, Phase,
    SensorFrame, Task, TorqueFrame, safety_bits,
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
/// let mut c = Controller::new(&Config::default()).expect("the defaults are valid");
/// let frame = SensorFrame { seq: 1, task: Task::Walk.code(), ..SensorFrame::default() };
/// let torque = c.step(&frame);
/// assert_eq!(torque.seq, 1);
/// assert_eq!(c.diagnostics().task, Task::Walk.code());
/// ```
#[derive(Clone, Debug)]
pub struct Controller {
    config: Config,
    /// The tick's constants of `config` ([`Derived::new`], the one place they are computed).
    derived: Derived,
    tick: u64,
    input: InputMonitor,
    plausibility: Plausibility,
    compensation: Compensation,
    /// The admittance model's reference angle and velocity per joint, from the last fresh
    /// tick (every other value of the compensation goes straight into `diagnostics`).
    compensation_reference: ([f32; JOINTS], [f32; JOINTS]),
    sequence: Sequences,
    ramps: Ramps,
    envelope: Envelope,
    monitor: Monitor,
    last: TorqueFrame,
    diagnostics: DiagnosticsFrame,
    transfer: Transfer,
}

impl Controller {
    /// Builds a controller from a configuration, which is validated first. The controller
    /// starts in [`Task::Standby`] at tick 0; the first frame's task request is accepted.
    ///
    /// Always inlined (the checks stay out of line): the caller's destination, such as the
    /// firmware's static, is then built in place instead of through a ~3 KB temporary on the
    /// stack.
    #[inline(always)]
    pub fn new(config: &Config) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config: *config,
            derived: Derived::new(config),
            tick: 0,
            input: InputMonitor::new(),
            plausibility: Plausibility::new(),
            compensation: Compensation::new(&config.compensation),
            compensation_reference: ([0.0; JOINTS], [0.0; JOINTS]),
            sequence: Sequences::enter(Task::Standby, config, &SequenceInput::default()),
            ramps: Ramps::default(),
            envelope: Envelope::default(),
            monitor: Monitor::default(),
            transfer: Transfer::new(),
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
        self.sequence.task()
    }

    /// True while the running sequence is in its safe phase, the phase from which a task
    /// switch (H-SWITCH-1) and a run-time parameter change (H-PARAM-3) are accepted.
    pub fn in_safe_phase(&self) -> bool {
        self.sequence.is_safe()
    }

    /// Each leg's phase.
    pub fn phases(&self) -> [Phase; LEGS] {
        Leg::ALL.map(|leg| self.sequence.phase(leg))
    }

    /// Replaces the configuration between two ticks, keeping every state (filters, observer,
    /// sequence, ramps, monitor), and starts the bumpless transfer of the requested torque
    /// (H-PARAM-4). Only [`Controller::apply_change`] calls it, after its checks.
    pub(crate) fn swap_config(&mut self, next: &Config) {
        self.config = *next;
        self.derived = Derived::new(next);
        self.transfer.start(self.config.ramp.assist_ticks);
    }

    /// Ticks since construction (one per `step` or `stale_tick`).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The internals of the last tick.
    pub fn diagnostics(&self) -> &DiagnosticsFrame {
        &self.diagnostics
    }

    /// The safety monitor's latched violation ([`MonitorCode::None`] if none).
    pub fn monitor(&self) -> MonitorCode {
        self.monitor.latched()
    }

    fn sequence_input(&self) -> SequenceInput {
        SequenceInput {
            view: *self.input.view(),
            velocity: self.diagnostics.velocity,
        }
    }

    /// One 1 ms tick with a new sensor frame: returns the torque frame to command.
    pub fn step(&mut self, sensors: &SensorFrame) -> TorqueFrame {
        self.tick = self.tick.wrapping_add(1);
        let implausible = self.plausibility.check(sensors, &self.config.plausibility);
        let verdict =
            self.input
                .on_frame_judged(sensors, &self.config, &self.derived.sensors, implausible);
        let mut faults = verdict.faults;
        if !implausible.is_empty() {
            faults.set(Fault::Implausible);
        }
        {
            // The diagnostics are written in place, each field once (`finish` writes the
            // rest): no frame-sized temporary to clear and copy.
            let d = &mut self.diagnostics;
            d.seq = sensors.seq;
            d.tick = self.tick;
            d.invalid_fields = verdict.invalid.0;
            d.requested_task = sensors.task;
        }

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
            self.compensation.step_with(
                &self.config.compensation,
                &self.derived.compensation,
                &input,
                &mut DiagnosticsSink {
                    d: &mut self.diagnostics,
                    reference: &mut self.compensation_reference,
                },
            );
        }

        let input = self.sequence_input();
        let requested = Task::from_code(sensors.task).filter(|_| verdict.fresh);
        if let Some(requested) = requested
            && requested != self.sequence.task()
        {
            if self.sequence.is_safe() {
                self.sequence.switch(requested, &self.config, &input);
                if requested == Task::Standby {
                    self.monitor.clear();
                }
            } else {
                faults.set(Fault::TaskSwitchRejected);
            }
        }

        // A sequence only runs on a trusted stream with every FRF valid; otherwise it is held
        // in its safe phase, from which it restarts when the input is good again.
        if verdict.fresh && verdict.stream_ok && verdict.frf_ok {
            self.sequence.step(&self.config, &input);
        } else {
            self.sequence.reset(&self.config, &input);
        }
        let measured = core::array::from_fn(|j| sensors.velocity_is_measured(j));
        self.finish(&verdict, &input, sensors, measured, faults)
    }

    /// One 1 ms tick in which no sensor frame arrived.
    ///
    /// Fewer than `Config::safety.stale_ticks` missing frames in a row hold the last command
    /// (through the envelope) and freeze the sequence; at the limit the input is stale:
    /// every joint goes to the safe torque and the sequence to its safe phase, and
    /// `recovery_frames` in-order frames are needed before assistance resumes.
    pub fn stale_tick(&mut self) -> TorqueFrame {
        self.tick = self.tick.wrapping_add(1);
        let verdict = self.input.on_missing(&self.config);
        let input = self.sequence_input();
        let view = input.view;
        if verdict.stream_ok {
            let last = self.last;
            let mut hold = last.torque;
            if self.monitor.latched() != MonitorCode::None {
                for (j, h) in hold.iter_mut().enumerate() {
                    *h = self.monitor.safe_request(
                        &self.config,
                        self.sequence.task(),
                        j,
                        view.angle[j],
                    );
                }
            }
            let out = self.envelope.apply_with(
                &self.config.safety,
                &self.derived.envelope,
                &hold,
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
            d.requested = hold;
            d.faults = out.faults.0;
            d.safety = out.bits;
            self.last = frame;
            return frame;
        }
        self.sequence.reset(&self.config, &input);
        {
            // As in `step`; `requested_task` keeps the last frame's request.
            let d = &mut self.diagnostics;
            d.seq = self.last.seq;
            d.tick = self.tick;
            d.invalid_fields = 0;
        }
        let none = SensorFrame::default();
        self.finish(&verdict, &input, &none, [false; JOINTS], verdict.faults)
    }

    /// Steps 5–7 of the pipeline and the diagnostics, shared by `step` and `stale_tick`.
    ///
    /// The caller has written `seq`, `tick`, `invalid_fields` and `requested_task` of
    /// `self.diagnostics`; every other field is written here, in place (`reserved` stays 0).
    ///
    /// Never inlined: it has two callers, and the STM32 images have no flash for two copies.
    #[inline(never)]
    fn finish(
        &mut self,
        verdict: &Verdict,
        input: &SequenceInput,
        sensors: &SensorFrame,
        velocity_measured: [bool; JOINTS],
        mut faults: FaultFlags,
    ) -> TorqueFrame {
        let d = &mut self.diagnostics;
        d.safety = [0; JOINTS];
        let view: &SensorView = &input.view;
        let task = self.sequence.task();
        let mut safe = [false; JOINTS];
        let mut mode = [JointMode::Free; JOINTS];
        let commands = self.sequence.commands(&self.config, input);
        for (j, mut cmd) in commands.into_iter().enumerate() {
            if verdict.safe(j) {
                safe[j] = true;
                cmd = crate::phase::JointCommand::without_assist(JointMode::Safe);
                self.ramps[j].reset();
                d.safety[j] |= if verdict.stream_ok {
                    safety_bits::SAFE_INVALID
                } else {
                    safety_bits::SAFE_STALE
                };
            }
            let ramped = self.ramps[j].update(cmd.assist, self.config.ramp.assist_ticks);
            let faded = extension_fade(&self.config.safety, j, ramped, view.angle[j]);
            let assist = motion_gate(&self.config.safety, faded, d.velocity[j]);
            mode[j] = cmd.mode;
            d.assist[j] = assist;
            d.tracking[j] = cmd.tracking;
            d.requested[j] =
                assist + cmd.tracking + d.impedance[j] + d.admittance[j] + d.inertia[j];
        }
        // After a run-time parameter change: from the old values' request to the new one's.
        self.transfer.apply(&mut d.requested);
        if !verdict.stream_ok {
            // Every tick of an untrusted stream (stale, or recovering after a gap/repeat).
            faults.set(Fault::StaleInput);
        }
        if safe.iter().any(|s| *s) && verdict.stream_ok {
            faults.set(Fault::InvalidInput);
        }
        let before = self.envelope;
        // Once the monitor has latched, its safe state replaces this tick's command whatever
        // the envelope makes of the request, and the monitor does not read that torque (see
        // `Monitor::check`): the envelope then runs once, on the safe state, below.
        let latched = self.monitor.latched() != MonitorCode::None;
        let mut out = if latched {
            EnvelopeOutput::default()
        } else {
            self.envelope.apply_with(
                &self.config.safety,
                &self.derived.envelope,
                &d.requested,
                &view.angle,
                &safe,
            )
        };

        let phase;
        (phase, d.phase_ticks) = self.sequence.phases();
        let code = self.monitor.check(
            &self.config,
            &MonitorInput {
                view,
                velocity: &sensors.velocity,
                velocity_measured,
                fresh: verdict.fresh,
                torque: &out.torque,
                mode: &mode,
                phase: &phase,
                task,
            },
        );
        if code != MonitorCode::None {
            // The task's safe state replaces this tick's command, from the last commanded
            // torque through the envelope's limits.
            self.envelope = before;
            let request: [f32; JOINTS] = core::array::from_fn(|j| {
                self.monitor
                    .safe_request(&self.config, task, j, view.angle[j])
            });
            out = self.envelope.apply_with(
                &self.config.safety,
                &self.derived.envelope,
                &request,
                &view.angle,
                &safe,
            );
            for (j, m) in mode.iter_mut().enumerate() {
                *m = JointMode::Safe;
                d.safety[j] |= safety_bits::MONITOR_SAFE;
                self.ramps[j].reset();
            }
            faults.set(Fault::MonitorViolation);
        }
        faults.0 |= out.faults.0;
        for j in 0..JOINTS {
            d.safety[j] |= out.bits[j];
        }

        // The compensation's values are in the frame already (`DiagnosticsSink`).
        d.commanded = out.torque;
        // The reference being tracked: the gait PD's in walking support, else the admittance
        // model's.
        (d.reference_angle, d.reference_velocity) = self
            .sequence
            .reference()
            .unwrap_or(self.compensation_reference);
        d.stale_ticks = self.input.stale_ticks();
        d.seq_gaps = self.input.seq_gaps();
        d.faults = faults.0;
        d.task = task.code();
        d.phase = phase.map(Phase::code);
        d.mode = mode.map(JointMode::code);
        d.monitor = code.code();

        let frame = TorqueFrame {
            seq: d.seq,
            tick: self.tick,
            torque: out.torque,
            faults: faults.0,
            task: task.code(),
            phase: d.phase,
            mode: d.mode,
            reserved: [0; 5],
        };
        self.last = frame;
        frame
    }
}

/// The controller's [`CompensationSink`]: each joint's values straight into the diagnostics
/// frame, where they are read (the sequences' velocity, the requested torque) and reported,
/// instead of into a [`crate::compensation::CompensationOutput`] copied into the frame every
/// tick. The frame's fields change only here, so between fresh ticks they keep the last fresh
/// tick's values, as the copies did. The admittance model's reference is kept apart: the frame
/// shows a tracking sequence's reference instead where there is one (`finish`).
struct DiagnosticsSink<'a> {
    d: &'a mut DiagnosticsFrame,
    reference: &'a mut ([f32; JOINTS], [f32; JOINTS]),
}

impl CompensationSink for DiagnosticsSink<'_> {
    #[inline(always)]
    fn put(&mut self, j: usize, value: Value, v: f32) {
        let d = &mut *self.d;
        let field = match value {
            Value::Velocity => &mut d.velocity,
            Value::Acceleration => &mut d.acceleration,
            Value::AccelerationFiltered => &mut d.acceleration_filtered,
            Value::Impedance => &mut d.impedance,
            Value::Admittance => &mut d.admittance,
            Value::Inertia => &mut d.inertia,
            Value::ObserverAngle => &mut d.observer_angle,
            Value::ObserverVelocity => &mut d.observer_velocity,
            Value::LqIntegral => &mut d.lq_integral,
            Value::ReferenceAngle => &mut self.reference.0,
            Value::ReferenceVelocity => &mut self.reference.1,
        };
        field[j] = v;
    }
}
