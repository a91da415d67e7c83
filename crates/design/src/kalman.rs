//! `exo design kalman`: the steady-state Kalman filter of the state observer of Aguirre-Ollinger et al. 2010 §7.1
//! (Fig. 10, "a state observer with a Kalman filter").
//!
//! Model: x[k+1] = A x[k] + B u[k] + w, y[k] = C x[k] + v, cov(w) = Q, cov(v) = R. The a-priori
//! error covariance P (of x[k] given y up to k − 1) solves the filter DARE, the dual of the LQ
//! one with (Aᵀ, Cᵀ):
//!
//!   P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q,
//!
//! and the measurement-update gain is L = P Cᵀ (C P Cᵀ + R)⁻¹ (x̂⁺ = x̂⁻ + L (y − C x̂⁻)).
//! The a-priori error then evolves by A (I − L C), whose spectral radius is reported (< 1).

use crate::error::{DesignError, Result};
use crate::matrix::{Mat, fmt_complex, inverse, spectral_radius, unreachable_unstable_modes};
use crate::model_file::ModelFile;
use crate::riccati::solve_dare_named;

/// A steady-state Kalman design.
#[derive(Clone, Debug, PartialEq)]
pub struct KalmanDesign {
    /// The discrete A used.
    pub a: Mat,
    /// The measurement matrix.
    pub c: Mat,
    /// Measurement-update gain L = P Cᵀ (C P Cᵀ + R)⁻¹.
    pub l: Mat,
    /// A-priori error covariance.
    pub p: Mat,
    /// Max-abs residual of the filter DARE.
    pub residual: f64,
    /// Spectral radius of A (I − L C).
    pub error_radius: f64,
}

/// Designs the steady-state Kalman filter for (A, C, Q, R).
pub fn design_kalman_matrices(a: &Mat, c: &Mat, q: &Mat, r: &Mat) -> Result<KalmanDesign> {
    if c.ncols() != a.nrows() {
        return Err(DesignError::Dimension(format!(
            "`c` has {} columns, `a` has {} states",
            c.ncols(),
            a.nrows()
        )));
    }
    let at = a.transpose();
    let ct = c.transpose();
    if a.nrows() == a.ncols()
        && let Some(mode) = unreachable_unstable_modes(&at, &ct)?.first()
    {
        return Err(DesignError::Unstabilisable(format!(
            "(a, c) is not detectable: the mode λ = {} (|λ| = {:.6} ≥ 1) is not seen by the measurement `c`",
            fmt_complex(*mode),
            mode.norm()
        )));
    }
    let dare = solve_dare_named(&at, &ct, q, r, ["a", "c", "q", "r"])?;
    let p = dare.p;
    let s = c * &p * &ct + r;
    let l = &p * &ct * inverse("C P Cᵀ + R", &s)?;
    let n = a.nrows();
    let error_radius = spectral_radius(&(a * (Mat::identity(n, n) - &l * c)))?;
    Ok(KalmanDesign {
        a: a.clone(),
        c: c.clone(),
        l,
        p,
        residual: dare.residual,
        error_radius,
    })
}

/// Designs the Kalman filter for a model file with `a`, `c`, `q`, `r` (and optional `dt`).
pub fn design_kalman(model: &ModelFile) -> Result<KalmanDesign> {
    let (a, _) = model.discrete_ab()?;
    let c = model.require("c")?;
    let q = model.require("q")?;
    let r = model.require("r")?;
    design_kalman_matrices(&a, c, q, r)
}
