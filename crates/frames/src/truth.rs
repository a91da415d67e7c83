//! The simulator-truth frame: what really happened in the simulated world, for logs and review.

use crate::joint::{JOINTS, LEGS};
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout};

/// Ground truth of one simulated tick. The controller never sees it; review metrics
/// (wearer effort, Lee & Sankai 2005 eq (12)) are computed from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, FromBytes, IntoBytes, KnownLayout, Immutable)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend))]
#[cfg_attr(feature = "iceoryx2", type_name("exo::TruthFrame"))]
#[repr(C)]
pub struct TruthFrame {
    /// The `seq` of the sensor frame published this tick.
    pub seq: u64,
    /// Simulator tick (1 ms each).
    pub tick: u64,
    /// True joint angle, rad.
    pub angle: [f32; JOINTS],
    /// True joint velocity, rad/s.
    pub velocity: [f32; JOINTS],
    /// The virtual wearer's muscle torque per joint, N m.
    pub muscle_torque: [f32; JOINTS],
    /// Exoskeleton actuator torque actually applied, N m.
    pub applied_torque: [f32; JOINTS],
    /// Exoskeleton joint friction and gravity moment acting, N m.
    pub exo_passive_torque: [f32; JOINTS],
    /// True heel contact normal force per foot, N.
    pub contact_heel: [f32; LEGS],
    /// True toe contact normal force per foot, N.
    pub contact_toe: [f32; LEGS],
    /// Stabiliser (harness / walking frame) force on the trunk, N: forward, up.
    pub stabiliser_force: [f32; 2],
    /// Pelvis position in the sagittal plane, m: forward, up.
    pub pelvis_position: [f32; 2],
    /// Trunk pitch, rad (forward lean positive).
    pub trunk_pitch: f32,
    /// Stabiliser torque on the trunk about the lateral axis, N m.
    pub stabiliser_torque: f32,
    /// The wearer's ankle angle per leg, rad (dorsiflexion positive; log format 3).
    pub ankle_angle: [f32; LEGS],
    /// The wearer's ankle velocity per leg, rad/s.
    pub ankle_velocity: [f32; LEGS],
    /// The wearer's ankle muscle torque per leg, N m (dorsiflexion positive).
    pub ankle_torque: [f32; LEGS],
    /// Activation (0–1) of the flexors of each hip and knee: the muscle activation level of
    /// Kawamoto & Sankai 2005 eq (1).
    pub activation_flexor: [f32; JOINTS],
    /// Activation (0–1) of the extensors of each hip and knee.
    pub activation_extensor: [f32; JOINTS],
    /// Activation (0–1) of each ankle's dorsiflexors.
    pub ankle_activation_dorsiflexor: [f32; LEGS],
    /// Activation (0–1) of each ankle's plantarflexors.
    pub ankle_activation_plantarflexor: [f32; LEGS],
    /// The wearer's passive tissue torque at each hip and knee, N m.
    pub passive_torque: [f32; JOINTS],
    /// The wearer's passive tissue torque at each ankle, N m.
    pub ankle_passive_torque: [f32; LEGS],
}

const _: () = {
    use core::mem::{offset_of, size_of};
    assert!(size_of::<TruthFrame>() == 232);
    assert!(offset_of!(TruthFrame, angle) == 16);
    assert!(offset_of!(TruthFrame, muscle_torque) == 48);
    assert!(offset_of!(TruthFrame, contact_heel) == 96);
    assert!(offset_of!(TruthFrame, stabiliser_force) == 112);
    assert!(offset_of!(TruthFrame, pelvis_position) == 120);
    assert!(offset_of!(TruthFrame, trunk_pitch) == 128);
    assert!(offset_of!(TruthFrame, stabiliser_torque) == 132);
    assert!(offset_of!(TruthFrame, ankle_angle) == 136);
    assert!(offset_of!(TruthFrame, ankle_torque) == 152);
    assert!(offset_of!(TruthFrame, activation_flexor) == 160);
    assert!(offset_of!(TruthFrame, activation_extensor) == 176);
    assert!(offset_of!(TruthFrame, ankle_activation_dorsiflexor) == 192);
    assert!(offset_of!(TruthFrame, ankle_activation_plantarflexor) == 200);
    assert!(offset_of!(TruthFrame, passive_torque) == 208);
    assert!(offset_of!(TruthFrame, ankle_passive_torque) == 224);
};
