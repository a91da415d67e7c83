//! The diagnostics frame: every controller internal of one tick, for logs and review.

use crate::joint::{JOINTS, LEGS};
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout};

/// Per-joint safety-action bits in [`DiagnosticsFrame::safety`].
pub mod safety_bits {
    /// The torque was clipped to the joint's torque limit.
    pub const TORQUE_LIMITED: u8 = 1 << 0;
    /// The torque change was clipped to the rate limit.
    pub const RATE_LIMITED: u8 = 1 << 1;
    /// Assist toward an angle limit was faded.
    pub const ANGLE_FADE: u8 = 1 << 2;
    /// The joint's input was invalid: safe torque.
    pub const SAFE_INVALID: u8 = 1 << 3;
    /// The input was stale: safe torque.
    pub const SAFE_STALE: u8 = 1 << 4;
    /// Extension torque near full extension was capped toward the holding limit.
    pub const EXTENSION_CAP: u8 = 1 << 5;
    /// The safety monitor's latched safe state commands this joint.
    pub const MONITOR_SAFE: u8 = 1 << 6;
}

/// The controller internals of one tick. Each torque term is what that stage added, so
/// `requested = assist + tracking + impedance + admittance + inertia` (before the safety
/// envelope) and `commanded` is what went out in the [`crate::TorqueFrame`].
#[derive(Clone, Copy, Debug, Default, PartialEq, FromBytes, IntoBytes, KnownLayout, Immutable)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend))]
#[cfg_attr(feature = "iceoryx2", type_name("exo::DiagnosticsFrame"))]
#[repr(C)]
pub struct DiagnosticsFrame {
    /// The `seq` of the sensor frame of this tick.
    pub seq: u64,
    /// The controller's tick count.
    pub tick: u64,
    /// Phase-sequence rectangular assist after its ramp (Kawamoto & Sankai 2005 §4.1), N m.
    pub assist: [f32; JOINTS],
    /// Walking-support PD tracking / constant-value control (Suzuki et al. 2007 eq (11)–(12)), N m.
    pub tracking: [f32; JOINTS],
    /// Virtual impedance compensation (Lee & Sankai 2005 eq (10)), N m.
    pub impedance: [f32; JOINTS],
    /// Admittance LQ tracker output (Aguirre-Ollinger et al. 2010 §7.1), N m.
    pub admittance: [f32; JOINTS],
    /// Emulated inertia compensation (Aguirre-Ollinger et al. 2010 eq (11)), N m.
    pub inertia: [f32; JOINTS],
    /// Sum of the terms above, before the safety envelope, N m.
    pub requested: [f32; JOINTS],
    /// Torque after the safety envelope, N m.
    pub commanded: [f32; JOINTS],
    /// Angular velocity used by the controller (measured or estimated), rad/s.
    pub velocity: [f32; JOINTS],
    /// Angular acceleration estimate, rad/s².
    pub acceleration: [f32; JOINTS],
    /// Acceleration after the inertia compensator's low-pass, rad/s² (0 on a joint whose
    /// inertia compensation is off in the config: its low-pass is not run).
    pub acceleration_filtered: [f32; JOINTS],
    /// Kalman observer angle estimate, rad (the measured angle on a joint where no
    /// compensation stage reads the observer: it is not run there).
    pub observer_angle: [f32; JOINTS],
    /// Kalman observer velocity estimate, rad/s (the velocity estimate where no stage reads
    /// the observer).
    pub observer_velocity: [f32; JOINTS],
    /// Reference angle being tracked (gait table, hold value or admittance model), rad.
    pub reference_angle: [f32; JOINTS],
    /// Reference velocity being tracked, rad/s.
    pub reference_velocity: [f32; JOINTS],
    /// LQ tracker error integral, rad s.
    pub lq_integral: [f32; JOINTS],
    /// Ticks spent in the current phase, per leg.
    pub phase_ticks: [u32; LEGS],
    /// Consecutive ticks without a new sensor frame.
    pub stale_ticks: u32,
    /// Frames lost to sequence gaps since start.
    pub seq_gaps: u32,
    /// [`crate::FaultFlags`] bits of this tick.
    pub faults: u32,
    /// [`crate::InvalidFields`] bits of this tick's sensor frame.
    pub invalid_fields: u32,
    /// Per-joint [`safety_bits`].
    pub safety: [u8; JOINTS],
    /// The active task code.
    pub task: u8,
    /// The task code the sensor frame asked for.
    pub requested_task: u8,
    /// Phase per leg, [`crate::Phase`] codes.
    pub phase: [u8; LEGS],
    /// Mode per joint, [`crate::JointMode`] codes.
    pub mode: [u8; JOINTS],
    /// The safety monitor's latched violation, a [`crate::MonitorCode`] (0: none).
    pub monitor: u8,
    /// Reserved, zero; keeps the frame free of padding.
    pub reserved: [u8; 3],
}

const _: () = {
    use core::mem::{offset_of, size_of};
    assert!(size_of::<DiagnosticsFrame>() == 296);
    assert!(offset_of!(DiagnosticsFrame, assist) == 16);
    assert!(offset_of!(DiagnosticsFrame, lq_integral) == 240);
    assert!(offset_of!(DiagnosticsFrame, phase_ticks) == 256);
    assert!(offset_of!(DiagnosticsFrame, stale_ticks) == 264);
    assert!(offset_of!(DiagnosticsFrame, seq_gaps) == 268);
    assert!(offset_of!(DiagnosticsFrame, faults) == 272);
    assert!(offset_of!(DiagnosticsFrame, invalid_fields) == 276);
    assert!(offset_of!(DiagnosticsFrame, safety) == 280);
    assert!(offset_of!(DiagnosticsFrame, task) == 284);
    assert!(offset_of!(DiagnosticsFrame, requested_task) == 285);
    assert!(offset_of!(DiagnosticsFrame, phase) == 286);
    assert!(offset_of!(DiagnosticsFrame, mode) == 288);
    assert!(offset_of!(DiagnosticsFrame, monitor) == 292);
    assert!(offset_of!(DiagnosticsFrame, reserved) == 293);
};
