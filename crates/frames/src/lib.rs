//! The exo wire: the frames that travel between sensors, controller, actuators and logs.
//!
//! Every frame is `#[repr(C)]`, `Copy`, fixed size and free of padding bytes (checked by the
//! `zerocopy` derives and by the const asserts beside each type), so the very same bytes go over
//! iceoryx2 shared memory, a UART, or into an MCAP log, on the host and on the Cortex-M4F alike.
//!
//! Enumerations travel as raw `u8` codes, never as Rust enums: a byte off the wire may hold any
//! value, and [`validate`] reports the ones that name no variant instead of invoking UB.
//!
//! Conventions (see `docs/conventions.md`, the one place they are written): SI units; joint
//! order [`Joint::ALL`] = left hip, left knee, right hip, right knee; hip flexion and knee flexion
//! positive, torque positive in the positive-angle direction; per foot a heel (rear) and a toe
//! (front) floor-reaction-force (FRF) sensor, in newtons, compressive positive.
#![no_std]
#![deny(unsafe_code)]

mod codes;
mod diagnostics;
mod joint;
mod param;
mod sensor;
mod torque;
mod truth;
mod validate;

pub use codes::{Fault, FaultFlags, JointMode, MonitorCode, Phase, Task};
pub use diagnostics::{DiagnosticsFrame, safety_bits};
pub use joint::{JOINTS, Joint, LEGS, Leg};
pub use param::ParamValue;
pub use sensor::SensorFrame;
pub use torque::TorqueFrame;
pub use truth::TruthFrame;
pub use validate::{
    FieldId, InvalidFields, PreparedLimits, SensorLimits, validate, validate_prepared,
};

/// Re-exported so users can view frames as bytes without naming zerocopy themselves.
pub use zerocopy::{FromBytes, IntoBytes};
