//! The discrete algebraic Riccati equation (DARE) behind the LQ regulator and the steady-state
//! Kalman filter:
//!
//!   P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q.
//!
//! Solved by the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005), which
//! converges quadratically to the stabilising solution whenever one exists, followed by Newton
//! (Hewer) refinement steps so that the residual is at rounding level. Why not plain value
//! iteration: Aguirre-Ollinger et al. 2010 tracker has an integrator state (ξ = ∫θ) whose mode sits at z = 1,
//! where value iteration converges slowly; doubling does not care.
//!
//! Inputs are checked first (shapes, finiteness, symmetry and definiteness of Q and R, and the
//! PBH test for stabilisability), and the answer is checked after (residual, closed-loop
//! spectral radius < 1), so a bad model gives a clear error rather than a useless gain.

use crate::error::{DesignError, Result};
use crate::matrix::{
    Definiteness, Mat, check_finite, check_shape, check_weight, fmt_complex, inverse, max_abs,
    spectral_radius, unreachable_unstable_modes,
};

/// The stabilising solution of a DARE and the gain it gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Dare {
    /// The solution P (symmetric, positive semi-definite).
    pub p: Mat,
    /// K = (R + BᵀPB)⁻¹ BᵀPA; u = −K x is the optimal feedback.
    pub k: Mat,
    /// Max-abs entry of the DARE residual at P.
    pub residual: f64,
    /// Spectral radius of A − BK (< 1).
    pub closed_loop_radius: f64,
    /// Doubling iterations used.
    pub iterations: usize,
}

/// The DARE residual AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q − P, as its max-abs entry.
pub fn dare_residual(a: &Mat, b: &Mat, q: &Mat, r: &Mat, p: &Mat) -> Result<f64> {
    let s = r + b.transpose() * p * b;
    let s_inv = inverse("R + BᵀPB", &s)?;
    let atpb = a.transpose() * p * b;
    let res = a.transpose() * p * a - &atpb * s_inv * atpb.transpose() + q - p;
    Ok(max_abs(&res))
}

/// Checks the shapes and weights of a DARE problem; `what` is "LQ" or "Kalman" for messages,
/// and `names` are the user's names for A, B, Q, R (they differ for the dual Kalman problem).
fn check_problem(a: &Mat, b: &Mat, q: &Mat, r: &Mat, names: [&str; 4]) -> Result<()> {
    let [an, bn, qn, rn] = names;
    let n = a.nrows();
    if a.ncols() != n {
        return Err(DesignError::Dimension(format!(
            "`{an}` is {}x{}, must be square",
            n,
            a.ncols()
        )));
    }
    if b.nrows() != n {
        return Err(DesignError::Dimension(format!(
            "`{bn}` gives {} states, `{an}` has {n}",
            b.nrows()
        )));
    }
    let m = b.ncols();
    check_shape(qn, q, n, n)?;
    check_shape(rn, r, m, m)?;
    for (name, mat) in [(an, a), (bn, b), (qn, q), (rn, r)] {
        check_finite(name, mat)?;
    }
    check_weight(qn, q, Definiteness::SemiDefinite)?;
    check_weight(rn, r, Definiteness::Definite)?;
    Ok(())
}

/// Solves the control DARE for (A, B, Q, R). `names` name the matrices in errors.
pub fn solve_dare_named(a: &Mat, b: &Mat, q: &Mat, r: &Mat, names: [&str; 4]) -> Result<Dare> {
    check_problem(a, b, q, r, names)?;
    let bad = unreachable_unstable_modes(a, b)?;
    if let Some(mode) = bad.first() {
        return Err(DesignError::Unstabilisable(format!(
            "({}, {}) is not stabilisable: the mode λ = {} (|λ| = {:.6} ≥ 1) cannot be moved by any feedback",
            names[0],
            names[1],
            fmt_complex(*mode),
            mode.norm()
        )));
    }
    let n = a.nrows();
    let eye = Mat::identity(n, n);
    let r_inv = inverse(names[3], r)?;
    // SDA: A_k → 0, G_k → controllability-type Gramian, H_k → P.
    let mut ak = a.clone();
    let mut gk = b * &r_inv * b.transpose();
    let mut hk = q.clone();
    let mut iterations = 0;
    let mut converged = false;
    for _ in 0..200 {
        iterations += 1;
        let w = &eye + &gk * &hk;
        let w_inv = inverse("I + G H (doubling step)", &w)?;
        let a_next = &ak * &w_inv * &ak;
        let g_next = &gk + &ak * &w_inv * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w_inv * &ak;
        let change = max_abs(&(&h_next - &hk));
        let scale = max_abs(&h_next).max(1e-300);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if !max_abs(&hk).is_finite() || !max_abs(&ak).is_finite() {
            break;
        }
        if change <= 1e-15 * scale && max_abs(&ak) < 1e-12 {
            converged = true;
            break;
        }
    }
    if !converged || check_finite("P", &hk).is_err() {
        return Err(DesignError::NoSolution(format!(
            "the doubling iteration did not converge after {iterations} steps; a mode on the unit \
             circle is probably not weighted by `{}` (every marginally stable mode must be seen by the cost)",
            names[2]
        )));
    }
    let mut p = hk;
    // Newton (Hewer) refinement: P ← solution of P = A_kᵀ P A_k + Q + KᵀRK with A_k = A − BK.
    let mut residual = dare_residual(a, b, q, r, &p)?;
    for _ in 0..3 {
        let k = gain(a, b, r, &p)?;
        let acl = a - b * &k;
        let rhs = q + k.transpose() * r * &k;
        let Ok(p_new) = discrete_lyapunov(&acl, &rhs) else {
            break;
        };
        let res_new = dare_residual(a, b, q, r, &p_new)?;
        if res_new < residual {
            p = (&p_new + p_new.transpose()) * 0.5;
            residual = res_new;
        } else {
            break;
        }
    }
    let k = gain(a, b, r, &p)?;
    let closed_loop_radius = spectral_radius(&(a - b * &k))?;
    if closed_loop_radius.is_nan() || closed_loop_radius >= 1.0 {
        return Err(DesignError::Unstabilisable(format!(
            "the Riccati solution does not stabilise ({}, {}): closed-loop spectral radius {closed_loop_radius:.6} ≥ 1",
            names[0], names[1]
        )));
    }
    let scale = max_abs(&p).max(max_abs(q)).max(1.0);
    if residual > 1e-6 * scale {
        return Err(DesignError::NoSolution(format!(
            "residual {residual:e} is too large for a solution of size {scale:e}"
        )));
    }
    Ok(Dare {
        p,
        k,
        residual,
        closed_loop_radius,
        iterations,
    })
}

/// Solves the control DARE for (A, B, Q, R) with the usual names a, b, q, r.
pub fn solve_dare(a: &Mat, b: &Mat, q: &Mat, r: &Mat) -> Result<Dare> {
    solve_dare_named(a, b, q, r, ["a", "b", "q", "r"])
}

/// K = (R + BᵀPB)⁻¹ BᵀPA.
fn gain(a: &Mat, b: &Mat, r: &Mat, p: &Mat) -> Result<Mat> {
    let s = r + b.transpose() * p * b;
    let s_inv = inverse("R + BᵀPB", &s)?;
    Ok(s_inv * b.transpose() * p * a)
}

/// Solves X = Aᵀ X A + Q by the Kronecker form (I − Aᵀ⊗Aᵀ) vec X = vec Q. Used only for the
/// small models of a joint controller (n ≤ 20), where the n² system is cheap and exact.
pub fn discrete_lyapunov(a: &Mat, q: &Mat) -> Result<Mat> {
    let n = a.nrows();
    if n > 20 {
        return Err(DesignError::Dimension(format!(
            "Lyapunov solve limited to 20 states, got {n}"
        )));
    }
    let at = a.transpose();
    let mut big = Mat::identity(n * n, n * n);
    // vec(Aᵀ X A) = (Aᵀ ⊗ Aᵀ) vec X with column-major vec.
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for l in 0..n {
                    big[(i + j * n, k + l * n)] -= at[(i, k)] * at[(j, l)];
                }
            }
        }
    }
    let rhs = nalgebra::DVector::from_iterator(n * n, q.iter().copied());
    let x = big
        .lu()
        .solve(&rhs)
        .ok_or_else(|| DesignError::NoSolution("Lyapunov equation is singular".to_owned()))?;
    Ok(Mat::from_column_slice(n, n, x.as_slice()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scalar_dare_matches_the_quadratic_formula() {
        // p = a²p − a²p²b²/(r + b²p) + q with a = 1.2, b = 1, q = 1, r = 1:
        // p² − a²p... closed form: p = (q + (a²−1) r + sqrt((q + (a²−1)r)² + 4 q r)) / 2 for b = 1.
        let (a, q, r): (f64, f64, f64) = (1.2, 1.0, 1.0);
        let s = q + (a * a - 1.0) * r;
        let p_exact = (s + (s * s + 4.0 * q * r).sqrt()) / 2.0;
        let d = solve_dare(
            &Mat::from_element(1, 1, a),
            &Mat::from_element(1, 1, 1.0),
            &Mat::from_element(1, 1, q),
            &Mat::from_element(1, 1, r),
        )
        .expect("solvable");
        assert!(
            (d.p[(0, 0)] - p_exact).abs() < 1e-12,
            "{} vs {p_exact}",
            d.p[(0, 0)]
        );
        assert!(d.closed_loop_radius < 1.0);
    }

    #[test]
    fn lyapunov_solution_satisfies_its_equation() {
        let a = Mat::from_row_slice(2, 2, &[0.5, 0.2, -0.1, 0.7]);
        let q = Mat::identity(2, 2);
        let x = discrete_lyapunov(&a, &q).expect("stable");
        let res = a.transpose() * &x * &a + &q - &x;
        assert!(max_abs(&res) < 1e-12);
    }
}
