//! exo-runtime: the one owner of the 1 kHz tick, shared by the firmware, the host controller
//! process beside the simulator, and xtask's host reference of the QEMU proof.
//!
//! - [`driver`]: the tick driver. Each tick it calls exactly one of `Controller::step` (a frame
//!   arrived) or `Controller::stale_tick` (none did), passes the frame's `seq` through
//!   untouched (gaps, repeats and old frames are the controller's to judge), applies the
//!   overrun rules and hands the result to the adapter's torque output and telemetry. The
//!   hardware or transport is reached only through the small traits there.
//! - [`overrun`]: the overrun supervisor (what happens when a tick does not end before the
//!   next is due).
//! - [`replay_script`]: scripted runs: the frames of each tick plus injected faults
//!   (overruns, lost frames), with the one copy of the injection codes and their byte codec.
//! - [`synthetic`]: the one generator of synthetic sensor frames (standing, walking, stairs,
//!   standing up, supported walking, seated knee swing), used by the QEMU proof, the
//!   benchmarks, the controller's tests and the log's synthetic run.
//!
//! `no_std`, no heap, no `unsafe`; the `std` feature adds the host-side builders.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "controller")]
pub mod driver;
#[cfg(feature = "controller")]
pub mod overrun;
pub mod replay_script;
pub mod synthetic;

#[cfg(feature = "controller")]
pub use driver::{Acquired, SensorInput, Telemetry, TickDriver, TickOutcome, TorqueOutput};
#[cfg(feature = "controller")]
pub use overrun::OverrunSupervisor;
