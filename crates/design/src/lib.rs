//! exo-design: what exo computes off-line, so that nothing is solved on the MCU.
//!
//! - [`identify`]: least-squares identification of the joint model, Lee & Sankai 2005 eq (1)–(8).
//! - [`lq`] and [`kalman`]: discrete LQ and steady-state Kalman gains from the discrete
//!   algebraic Riccati equation ([`riccati`]), on models read from TOML ([`model_file`]),
//!   continuous ones discretised by zero-order hold ([`discretize`]).
//! - [`butterworth`]: low-pass filters as second-order sections (Aguirre-Ollinger et al. 2010 §7.2).
//! - [`stability`]: the coupled-stability analyses of Aguirre-Ollinger et al. 2010 (eq (9), (10), (13), Fig. 9,
//!   and the α_i threshold of §7.3 on our own controller design).
//! - [`calibrate`]: per-subject phase-sequence thresholds from an unassisted trial
//!   (Kawamoto & Sankai 2005 §3.3, §4.1), written as a subject profile.
//!
//! Everything is `f64` (design precision); the controller receives `f32` copies.

pub mod butterworth;
pub mod calibrate;
pub mod compensation_profile;
pub mod csv;
pub mod discretize;
pub mod error;
pub mod identify;
pub mod kalman;
pub mod log_input;
pub mod lq;
pub mod matrix;
pub mod model_file;
pub mod riccati;
pub mod stability;

pub use error::{DesignError, Result};
