//! HAL-5 intention-based walking support (seed 001 §4.2–4.3): the FRF intention estimator
//! that allocates phases to the legs, and the PD tracking / constant-value control that
//! turns each leg's phase into torque.

pub mod intention;
pub mod tracking;
