//! The independent safety monitor: a second line of defence after the safety envelope.
//!
//! The monitor shares no state with the task sequences. Each tick it sees what a reviewer
//! would: the sensor readings, the torque the controller is about to command (the *whole*
//! torque: assist, tracking and compensation, after the envelope), and the joint modes and
//! phases the controller reports, and checks invariants that must hold whatever the sequences
//! do (docs/safety/hazards.md, "Safety monitor"):
//!
//! - **M1** no hip flexion torque above `standing_torque_limit` on a hip that is upright
//!   or flexed while the wearer stands still on both feet (both loaded, both knees nearly
//!   straight) for more than `still_ticks`;
//! - **M2** no extension torque above `extension_limit` within `extension_epsilon` of full
//!   extension;
//! - **M3** in an active mode, no torque above `opposing_torque` against the joint's motion for
//!   more than `opposing_ticks`;
//! - **M4** no assisting phase longer than `max_phase_ticks`;
//! - **M5** no active-mode (rectangular assist) torque above `standing_torque_limit` on a wearer
//!   standing still on both feet for more than `still_ticks`.
//!
//! It must never trip in normal use (H-MON-1).
//!
//! A violation latches: from that tick the task's *safe state* replaces the controller's
//! command, until the task is switched to standby. The safe state is zero torque, except in
//! walking support, where the wearer depends on the device: there it is a hold of the posture
//! at the violation, with the support gains and at most `safe_hold_limit` (a latched zero torque
//! would buckle a paraplegic wearer's stance knee, H-SUPPORT-2). The envelope's rate limit still
//! applies.
//!
//! Velocities come from the monitor's own backward difference of the angles (or the measured
//! velocity where a sensor gives it), low-passed at ≈ 16 Hz, not from the controller's
//! estimators.

use crate::config::{Config, MonitorConfig};
use crate::phase::SensorView;
use exo_frames::{JOINTS, Joint, JointMode, LEGS, Leg, MonitorCode, Phase, Task};

/// Smoothing of the monitor's velocity estimate per tick (first order, τ ≈ 10 ms).
const VELOCITY_ALPHA: f32 = 0.1;

/// What the monitor reads each tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonitorInput<'a> {
    /// The last valid readings.
    pub view: &'a SensorView,
    /// Measured joint velocity, where `velocity_measured[j]`.
    pub velocity: &'a [f32; JOINTS],
    /// Which velocities are measured.
    pub velocity_measured: [bool; JOINTS],
    /// The frame brought new readings this tick.
    pub fresh: bool,
    /// The torque about to be commanded, N m (after the envelope).
    pub torque: &'a [f32; JOINTS],
    /// The joint modes reported with it.
    pub mode: &'a [JointMode; JOINTS],
    /// The phase per leg reported with it.
    pub phase: &'a [Phase; LEGS],
    /// The running task.
    pub task: Task,
}

/// The monitor's state: its own estimates and timers, and the latch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Monitor {
    last_angle: Option<[f32; JOINTS]>,
    velocity: [f32; JOINTS],
    still_ticks: u32,
    opposing_ticks: [u32; JOINTS],
    phase_ticks: [u32; LEGS],
    last_phase: [Option<Phase>; LEGS],
    latched: MonitorCode,
    hold: [f32; JOINTS],
}

impl Default for Monitor {
    fn default() -> Self {
        Self {
            last_angle: None,
            velocity: [0.0; JOINTS],
            still_ticks: 0,
            opposing_ticks: [0; JOINTS],
            phase_ticks: [0; LEGS],
            last_phase: [None; LEGS],
            latched: MonitorCode::None,
            hold: [0.0; JOINTS],
        }
    }
}

impl Monitor {
    /// The latched violation ([`MonitorCode::None`] if none).
    pub fn latched(&self) -> MonitorCode {
        self.latched
    }

    /// The monitor's velocity estimate, rad/s.
    pub fn velocity(&self) -> &[f32; JOINTS] {
        &self.velocity
    }

    /// Clears the latch (the task was switched to standby) and the timers.
    pub fn clear(&mut self) {
        *self = Self {
            last_angle: self.last_angle,
            velocity: self.velocity,
            ..Self::default()
        };
    }

    /// One tick: updates the estimates and timers, checks every invariant, and latches the
    /// first one broken. Returns the latched code (also on later ticks).
    ///
    /// Once latched, only the velocity estimate is updated (the safe state's hold reads it):
    /// the invariants are not checked again, because nothing they could find changes the
    /// outcome. The latch holds until [`Self::clear`], which also resets every timer the checks
    /// keep, so skipping them leaves every later verdict as it was; `input.torque` is then not
    /// read (the controller does not compute the torque the safe state replaces).
    pub fn check(&mut self, config: &Config, input: &MonitorInput) -> MonitorCode {
        let m = &config.monitor;
        self.estimate(input);
        if self.latched != MonitorCode::None {
            return self.latched;
        }
        let code = self.violation(config, m, input);
        if code != MonitorCode::None {
            self.latched = code;
            self.hold = input.view.angle;
        }
        self.latched
    }

    fn estimate(&mut self, input: &MonitorInput) {
        if !input.fresh {
            return;
        }
        let angle = input.view.angle;
        let mut next = [0.0; JOINTS];
        for (j, next) in next.iter_mut().enumerate() {
            let raw = if input.velocity_measured[j] {
                input.velocity[j]
            } else if let Some(last) = self.last_angle {
                (angle[j] - last[j]) / crate::DT
            } else {
                0.0
            };
            *next = self.velocity[j] + VELOCITY_ALPHA * (raw - self.velocity[j]);
        }
        // A non-finite estimate is 0. One sum clears the usual case (finite only if every
        // estimate is; an overflow of finite ones takes the joint-by-joint check).
        if next.iter().sum::<f32>().is_finite() {
            self.velocity = next;
        } else {
            self.velocity = next.map(|v| if v.is_finite() { v } else { 0.0 });
        }
        self.last_angle = Some(angle);
    }

    /// The first invariant broken this tick.
    // Every joint index reads five per-joint arrays at once.
    #[allow(clippy::needless_range_loop)]
    fn violation(
        &mut self,
        config: &Config,
        m: &MonitorConfig,
        input: &MonitorInput,
    ) -> MonitorCode {
        let s = input.view;
        let tau = input.torque;

        // M1: standing still on both feet.
        let on_both_feet = Leg::ALL.iter().all(|l| {
            s.foot_load(*l) > m.standing_load && s.angle[l.knee() as usize] < m.standing_knee
        });
        // Stillness is looked at only on both feet, and a count of zero is never standing.
        let standing = if on_both_feet && self.velocity.iter().all(|v| v.abs() < m.still_velocity) {
            self.still_ticks = self.still_ticks.saturating_add(1);
            self.still_ticks > m.still_ticks
        } else {
            self.still_ticks = 0;
            false
        };
        let mut code = MonitorCode::None;
        for hip in [Joint::LeftHip, Joint::RightHip] {
            let j = hip as usize;
            if standing && s.angle[j] >= m.upright_hip && tau[j] > m.standing_torque_limit {
                code = MonitorCode::StandingHipFlexion;
            }
        }
        for j in 0..JOINTS {
            if standing
                && input.mode[j] == JointMode::Active
                && tau[j].abs() > m.standing_torque_limit
            {
                code = first(code, MonitorCode::StandingAssist);
            }
        }

        for j in 0..JOINTS {
            // M2: extension torque at full extension.
            let full = config.safety.full_extension[j];
            if s.angle[j] <= full + m.extension_epsilon && tau[j] < -m.extension_limit {
                code = first(code, MonitorCode::ExtensionAtFullExtension);
            }
            // M3: active torque against the motion.
            let v = self.velocity[j];
            let opposing = input.mode[j] == JointMode::Active
                && v.abs() > m.opposing_velocity
                && tau[j].abs() > m.opposing_torque
                && tau[j] * v < 0.0;
            // A count of zero never exceeds the (unsigned) limit, so only a running count is
            // compared.
            if opposing {
                self.opposing_ticks[j] = self.opposing_ticks[j].saturating_add(1);
                if self.opposing_ticks[j] > m.opposing_ticks {
                    code = first(code, MonitorCode::OpposingMotion);
                }
            } else {
                self.opposing_ticks[j] = 0;
            }
        }

        // M4: an assisting phase that lasts too long. A leg's phase is assisting while one of
        // its joints is in active mode with torque.
        for leg in Leg::ALL {
            let l = leg as usize;
            let assisting = [leg.hip(), leg.knee()]
                .iter()
                .any(|j| input.mode[*j as usize] == JointMode::Active && tau[*j as usize] != 0.0);
            let same = self.last_phase[l] == Some(input.phase[l]);
            self.last_phase[l] = Some(input.phase[l]);
            if assisting && same {
                self.phase_ticks[l] = self.phase_ticks[l].saturating_add(1);
                if self.phase_ticks[l] > m.max_phase_ticks {
                    code = first(code, MonitorCode::AssistTooLong);
                }
            } else {
                self.phase_ticks[l] = 0;
            }
        }
        code
    }

    /// The task's safe-state torque request for joint `j` (zero, or walking support's limited
    /// hold of the posture at the violation); the envelope then applies its limits.
    pub fn safe_request(&self, config: &Config, task: Task, j: usize, angle: f32) -> f32 {
        if task != Task::WalkSupport {
            return 0.0;
        }
        let g = &config.walk_support.support_gains;
        let limit = config.monitor.safe_hold_limit;
        let torque = g.k[j] * (self.hold[j] - angle) - g.k_hat[j] * self.velocity[j];
        crate::safety::clamp_or(torque, -limit, limit, 0.0)
    }
}

/// The first code of a tick, in invariant order.
fn first(seen: MonitorCode, new: MonitorCode) -> MonitorCode {
    if seen == MonitorCode::None { new } else { seen }
}
