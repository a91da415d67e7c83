//! `exo design lq`: the discrete LQ regulator gain, u = −K x, from the DARE.
//!
//! Used for the trajectory-tracking LQ controller of Aguirre-Ollinger et al. 2010 §7.1 (Fig. 10): the state is
//! the tracking error of [θ, θ̇, ξ] (eq (15)–(17), ξ = ∫θ gives the error-integral action).

use crate::error::Result;
use crate::matrix::{Mat, to_rows};
use crate::model_file::ModelFile;
use crate::riccati::{Dare, solve_dare};

/// An LQ design: the gain, the Riccati solution and how well it solves the DARE.
#[derive(Clone, Debug, PartialEq)]
pub struct LqDesign {
    /// The discrete A used (after ZOH when the model was continuous).
    pub a: Mat,
    /// The discrete B used.
    pub b: Mat,
    /// The Riccati solution.
    pub dare: Dare,
}

impl LqDesign {
    /// The gain as row-major rows (u = −K x).
    pub fn k_rows(&self) -> Vec<Vec<f64>> {
        to_rows(&self.dare.k)
    }
}

/// Designs the LQ gain for a model file with `a`, `b`, `q`, `r` (and optional `dt`).
pub fn design_lq(model: &ModelFile) -> Result<LqDesign> {
    let (a, b) = model.discrete_ab()?;
    let b = match b {
        Some(b) => b,
        None => model.require("b")?.clone(),
    };
    let q = model.require("q")?;
    let r = model.require("r")?;
    let dare = solve_dare(&a, &b, q, r)?;
    Ok(LqDesign { a, b, dare })
}
