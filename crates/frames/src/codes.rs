//! The enumerations that travel as `u8` codes, and the fault bit set.
//!
//! Codes are explicit and stable: they are written into logs, so a code never changes meaning.
//! Decoding is total: `from_code` returns `None` for a byte that names no variant.

macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident { $( $(#[$vmeta:meta])* $variant:ident = $code:literal => $text:literal, )+ }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum $name { $( $(#[$vmeta])* $variant = $code, )+ }

        impl $name {
            /// Every variant, in code order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The variant with this wire code, or `None` if the byte names none.
            pub const fn from_code(code: u8) -> Option<Self> {
                match code {
                    $( $code => Some($name::$variant), )+
                    _ => None,
                }
            }

            /// The wire code.
            pub const fn code(self) -> u8 {
                self as u8
            }

            /// Snake-case name used in logs and reports.
            pub const fn name(self) -> &'static str {
                match self { $( $name::$variant => $text, )+ }
            }
        }
    };
}

wire_enum! {
    /// The task the wearer selected (the `task` field of a [`crate::SensorFrame`]).
    ///
    /// Kawamoto & Sankai 2005 (HAL-3) gives walking, standing up and going up stairs; Suzuki et al. 2007 (HAL-5) gives
    /// intention-based walking support. `Standby` runs no phase sequence: only the joint-level
    /// compensation (impedance, admittance) acts, which is also the seated knee-swing task.
    pub enum Task {
        /// No phase sequence; joint-level compensation only.
        Standby = 0 => "standby",
        /// HAL-3 walking, Kawamoto & Sankai 2005 §3.3.1.
        Walk = 1 => "walk",
        /// HAL-3 standing up, Kawamoto & Sankai 2005 §3.3.2.
        StandUp = 2 => "stand_up",
        /// HAL-3 going up stairs, Kawamoto & Sankai 2005 §3.3.3.
        Stairs = 3 => "stairs",
        /// HAL-5 intention-based walking support, Suzuki et al. 2007 §4.
        WalkSupport = 4 => "walk_support",
    }
}

wire_enum! {
    /// The phase of one leg. HAL-3 tasks number their phases 1–4 (Kawamoto & Sankai 2005 Fig. 6–7);
    /// walking support names its own (Suzuki et al. 2007 §4.2–4.3).
    pub enum Phase {
        /// No phase sequence runs (standby, or a fault holds the leg safe).
        Idle = 0 => "idle",
        /// HAL-3 phase 1.
        P1 = 1 => "phase1",
        /// HAL-3 phase 2.
        P2 = 2 => "phase2",
        /// HAL-3 phase 3.
        P3 = 3 => "phase3",
        /// HAL-3 phase 4.
        P4 = 4 => "phase4",
        /// Walking support: both feet down, standing posture held.
        Standing = 10 => "standing",
        /// Walking support: the leg swings along the reference gait (PD tracking).
        Swing = 11 => "swing",
        /// Walking support: swing finished, constant-value control until heel-on.
        Landing = 12 => "landing",
        /// Walking support: the leg carries weight, constant-value control.
        Support = 13 => "support",
    }
}

wire_enum! {
    /// How a joint is driven in the current phase (Kawamoto & Sankai 2005 §3.1, Fig. 6; Suzuki et al. 2007 §4.3).
    pub enum JointMode {
        /// The wearer moves the joint; the exoskeleton adds no assist (compensation still acts).
        Free = 0 => "free",
        /// The joint is moved by external forces (the body's weight); no assist.
        Passive = 1 => "passive",
        /// Rectangular assist torque in the phase's direction (Kawamoto & Sankai 2005 §4.1).
        Active = 2 => "active",
        /// Posture held (Kawamoto & Sankai 2005 standing-up phases 1 and 4).
        Static = 3 => "static",
        /// PD tracking of the reference gait (Suzuki et al. 2007 eq (11)–(12), swing phase).
        Tracking = 4 => "tracking",
        /// Constant-value control (Suzuki et al. 2007 §4.3, landing and support phases).
        Hold = 5 => "hold",
        /// The safety envelope commands the safe torque.
        Safe = 6 => "safe",
    }
}

wire_enum! {
    /// The invariant the safety monitor saw broken (docs/safety/hazards.md, "Safety monitor").
    pub enum MonitorCode {
        /// No violation.
        None = 0 => "none",
        /// Hip flexion torque on a wearer standing still on both feet.
        StandingHipFlexion = 1 => "standing_hip_flexion",
        /// Extension torque above the holding limit at full extension.
        ExtensionAtFullExtension = 2 => "extension_at_full_extension",
        /// Active-mode torque opposing the joint's motion for longer than the window.
        OpposingMotion = 3 => "opposing_motion",
        /// An assisting phase lasted longer than the longest assist allowed.
        AssistTooLong = 4 => "assist_too_long",
        /// Active-mode (rectangular) assist on a wearer standing still on both feet.
        StandingAssist = 5 => "standing_assist",
    }
}

/// One fault or safety action; its bit in [`FaultFlags`] is `1 << code`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Fault {
    /// A sensor field was non-finite or out of range (see [`crate::validate`]).
    InvalidInput = 0,
    /// No new frame for the configured number of ticks.
    StaleInput = 1,
    /// The sequence number skipped forward (frames were lost).
    SeqGap = 2,
    /// The sequence number repeated or went backwards.
    SeqRepeat = 3,
    /// A torque was clipped to its limit.
    TorqueLimited = 4,
    /// A torque change was clipped to the rate limit.
    RateLimited = 5,
    /// Assist was faded near a joint angle limit.
    AngleLimit = 6,
    /// A task switch was requested outside a safe phase and refused.
    TaskSwitchRejected = 7,
    /// The task code named no task.
    InvalidTask = 8,
    /// Firmware: a tick overran its deadline.
    Overrun = 9,
    /// Firmware: consecutive overruns forced the safe torque.
    OverrunSafe = 10,
    /// Lockstep transport: a torque frame was missing or late.
    LockstepMiss = 11,
    /// The independent safety monitor saw an invariant broken and latched the task's safe
    /// state (which invariant: `DiagnosticsFrame::monitor`, a [`MonitorCode`]).
    MonitorViolation = 12,
    /// A reading valid on its own was judged implausible (a stuck load cell, a frozen encoder
    /// or stream): it is treated as invalid (which: `DiagnosticsFrame::invalid_fields`).
    Implausible = 13,
}

impl Fault {
    /// Every fault, in bit order.
    pub const ALL: [Fault; 14] = [
        Fault::InvalidInput,
        Fault::StaleInput,
        Fault::SeqGap,
        Fault::SeqRepeat,
        Fault::TorqueLimited,
        Fault::RateLimited,
        Fault::AngleLimit,
        Fault::TaskSwitchRejected,
        Fault::InvalidTask,
        Fault::Overrun,
        Fault::OverrunSafe,
        Fault::LockstepMiss,
        Fault::MonitorViolation,
        Fault::Implausible,
    ];

    /// The bit of this fault in [`FaultFlags`].
    pub const fn bit(self) -> u32 {
        1 << (self as u8)
    }

    /// Snake-case name used in logs and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Fault::InvalidInput => "invalid_input",
            Fault::StaleInput => "stale_input",
            Fault::SeqGap => "seq_gap",
            Fault::SeqRepeat => "seq_repeat",
            Fault::TorqueLimited => "torque_limited",
            Fault::RateLimited => "rate_limited",
            Fault::AngleLimit => "angle_limit",
            Fault::TaskSwitchRejected => "task_switch_rejected",
            Fault::InvalidTask => "invalid_task",
            Fault::Overrun => "overrun",
            Fault::OverrunSafe => "overrun_safe",
            Fault::LockstepMiss => "lockstep_miss",
            Fault::MonitorViolation => "monitor_violation",
            Fault::Implausible => "implausible_input",
        }
    }

    /// True for faults that put a joint on the safe torque (as opposed to limiting actions).
    pub const fn forces_safe_torque(self) -> bool {
        matches!(
            self,
            Fault::InvalidInput
                | Fault::StaleInput
                | Fault::SeqGap
                | Fault::SeqRepeat
                | Fault::InvalidTask
                | Fault::OverrunSafe
                | Fault::LockstepMiss
                | Fault::MonitorViolation
                | Fault::Implausible
        )
    }
}

/// A set of [`Fault`]s, as carried in the `faults: u32` field of the frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FaultFlags(pub u32);

impl FaultFlags {
    /// No fault.
    pub const NONE: FaultFlags = FaultFlags(0);

    /// Adds a fault.
    pub fn set(&mut self, fault: Fault) {
        self.0 |= fault.bit();
    }

    /// True if the fault is in the set.
    pub const fn contains(self, fault: Fault) -> bool {
        self.0 & fault.bit() != 0
    }

    /// True if no fault is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The faults in the set, in bit order (bits that name no fault are skipped).
    pub fn iter(self) -> impl Iterator<Item = Fault> {
        Fault::ALL.into_iter().filter(move |f| self.contains(*f))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_unknown_bytes_decode_to_none() {
        for t in Task::ALL {
            assert_eq!(Task::from_code(t.code()), Some(*t));
        }
        for p in Phase::ALL {
            assert_eq!(Phase::from_code(p.code()), Some(*p));
        }
        for m in JointMode::ALL {
            assert_eq!(JointMode::from_code(m.code()), Some(*m));
        }
        assert_eq!(Task::from_code(200), None);
        assert_eq!(Phase::from_code(5), None);
        assert_eq!(JointMode::from_code(7), None);
    }

    #[test]
    fn fault_bits_are_distinct() {
        let mut all = FaultFlags::NONE;
        for f in Fault::ALL {
            assert!(!all.contains(f));
            all.set(f);
        }
        assert_eq!(all.iter().count(), Fault::ALL.len());
        assert_eq!(FaultFlags(1 << 31).iter().count(), 0);
    }
}
