//! The sensor frame: everything the controller reads in one tick.

use crate::joint::{JOINTS, LEGS};
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout};

/// One tick of sensor readings, published by the sensors (or the simulator) with `seq = k`.
///
/// Per-joint arrays follow [`crate::Joint::ALL`]; per-leg arrays follow [`crate::Leg::ALL`].
#[derive(Clone, Copy, Debug, Default, PartialEq, FromBytes, IntoBytes, KnownLayout, Immutable)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend))]
#[cfg_attr(feature = "iceoryx2", type_name("exo::SensorFrame"))]
#[repr(C)]
pub struct SensorFrame {
    /// Sequence number, one per published frame; gaps and repeats are faults.
    pub seq: u64,
    /// The sender's tick (1 ms each) at which the readings were taken.
    pub tick: u64,
    /// Joint angle from the encoder or potentiometer, rad (flexion positive).
    pub angle: [f32; JOINTS],
    /// Joint angular velocity, rad/s, where a sensor measures it (bit `j` of
    /// `velocity_measured`); otherwise ignored and estimated from the angle.
    pub velocity: [f32; JOINTS],
    /// Interaction torque between wearer and exoskeleton from the joint torque sensor, N m,
    /// positive when the wearer pushes the joint in the positive-angle direction.
    pub interaction_torque: [f32; JOINTS],
    /// Heel (rear) FRF per foot, N, compressive positive.
    pub frf_heel: [f32; LEGS],
    /// Toe (front) FRF per foot, N, compressive positive.
    pub frf_toe: [f32; LEGS],
    /// Bit `j` set: `velocity[j]` is measured.
    pub velocity_measured: u8,
    /// The task the wearer selected, a [`crate::Task`] code.
    pub task: u8,
    /// Reserved, zero; keeps the frame free of padding.
    pub reserved: [u8; 6],
}

const _: () = {
    use core::mem::{offset_of, size_of};
    assert!(size_of::<SensorFrame>() == 88);
    assert!(offset_of!(SensorFrame, seq) == 0);
    assert!(offset_of!(SensorFrame, tick) == 8);
    assert!(offset_of!(SensorFrame, angle) == 16);
    assert!(offset_of!(SensorFrame, velocity) == 32);
    assert!(offset_of!(SensorFrame, interaction_torque) == 48);
    assert!(offset_of!(SensorFrame, frf_heel) == 64);
    assert!(offset_of!(SensorFrame, frf_toe) == 72);
    assert!(offset_of!(SensorFrame, velocity_measured) == 80);
    assert!(offset_of!(SensorFrame, task) == 81);
    assert!(offset_of!(SensorFrame, reserved) == 82);
};

impl SensorFrame {
    /// True if joint `j`'s velocity comes from a sensor.
    pub const fn velocity_is_measured(&self, j: usize) -> bool {
        j < JOINTS && self.velocity_measured & (1 << j) != 0
    }

    /// Total FRF under one foot (heel + toe), N.
    pub fn foot_load(&self, leg: crate::Leg) -> f32 {
        self.frf_heel[leg as usize] + self.frf_toe[leg as usize]
    }
}
