//! The exo host simulator: a rapier3d model of a wearer in the exoskeleton, a virtual wearer
//! whose muscles follow each task's standard motion, the scenarios, and the iceoryx2 lockstep
//! transport to the host controller process (`exo-controller`).
//!
//! See `docs/simulator.md` for the model, its sources and the transport's fault handling.

// Per-joint arrays indexed by the joint index read like the equations (as in rapier itself).
#![allow(clippy::needless_range_loop)]

pub mod controller_process;
pub mod foxglove;
pub mod model;
pub mod pil;
pub mod run;
pub mod scenario;
pub mod scratch;
pub mod signals;
pub mod transport;
pub mod wearer;
