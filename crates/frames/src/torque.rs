//! The torque frame: what the controller commands in one tick.

use crate::codes::FaultFlags;
use crate::joint::{JOINTS, LEGS};
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout};

/// The controller's answer to the sensor frame with the same `seq`.
#[derive(Clone, Copy, Debug, Default, PartialEq, FromBytes, IntoBytes, KnownLayout, Immutable)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend))]
#[cfg_attr(feature = "iceoryx2", type_name("exo::TorqueFrame"))]
#[repr(C)]
pub struct TorqueFrame {
    /// The `seq` of the sensor frame this answers.
    pub seq: u64,
    /// The controller's own tick count (1 ms each) when it was computed.
    pub tick: u64,
    /// Commanded actuator torque per joint, N m, after the safety envelope.
    pub torque: [f32; JOINTS],
    /// [`FaultFlags`] bits of this tick.
    pub faults: u32,
    /// The active task, a [`crate::Task`] code.
    pub task: u8,
    /// Phase per leg, [`crate::Phase`] codes.
    pub phase: [u8; LEGS],
    /// Mode per joint, [`crate::JointMode`] codes.
    pub mode: [u8; JOINTS],
    /// Reserved, zero; keeps the frame free of padding.
    pub reserved: [u8; 5],
}

const _: () = {
    use core::mem::{offset_of, size_of};
    assert!(size_of::<TorqueFrame>() == 48);
    assert!(offset_of!(TorqueFrame, seq) == 0);
    assert!(offset_of!(TorqueFrame, tick) == 8);
    assert!(offset_of!(TorqueFrame, torque) == 16);
    assert!(offset_of!(TorqueFrame, faults) == 32);
    assert!(offset_of!(TorqueFrame, task) == 36);
    assert!(offset_of!(TorqueFrame, phase) == 37);
    assert!(offset_of!(TorqueFrame, mode) == 39);
    assert!(offset_of!(TorqueFrame, reserved) == 43);
};

impl TorqueFrame {
    /// The fault set of this frame.
    pub const fn fault_flags(&self) -> FaultFlags {
        FaultFlags(self.faults)
    }
}
