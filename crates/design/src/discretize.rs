//! Exact zero-order-hold discretisation of a continuous linear model, as the controller runs it
//! at a fixed step: with the input held constant over each step,
//! x[k+1] = Φ x[k] + Γ u[k], where Φ = e^{A dt} and Γ = ∫₀^dt e^{A s} ds B.
//!
//! Both come from one matrix exponential of the augmented matrix [[A, B], [0, 0]]·dt
//! (Van Loan's construction), whose top blocks are Φ and Γ. This is exact even when A is
//! singular (an integrator state such as ξ = ∫θ of Aguirre-Ollinger et al. 2010 eq (15)), where the textbook
//! A⁻¹(Φ − I)B is not defined.

use crate::error::{DesignError, Result};
use crate::matrix::{Mat, check_finite};

/// ZOH discretisation of (A, B) at step `dt` seconds: returns (Φ, Γ).
pub fn zoh(a: &Mat, b: &Mat, dt: f64) -> Result<(Mat, Mat)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(DesignError::Parameter(format!(
            "`dt` must be a positive number of seconds, got {dt}"
        )));
    }
    let n = a.nrows();
    if a.ncols() != n {
        return Err(DesignError::Dimension(format!(
            "`a` is {}x{}, must be square",
            n,
            a.ncols()
        )));
    }
    if b.nrows() != n {
        return Err(DesignError::Dimension(format!(
            "`b` has {} rows, `a` has {n}",
            b.nrows()
        )));
    }
    let m = b.ncols();
    let mut aug = Mat::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gamma = e.view((0, n), (n, m)).into_owned();
    check_finite("e^(A dt)", &phi)?;
    check_finite("Γ", &gamma)?;
    Ok((phi, gamma))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_double_integrator_matches_the_closed_form() {
        let a = Mat::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = Mat::from_row_slice(2, 1, &[0.0, 1.0]);
        let dt = 0.001;
        let (phi, gamma) = zoh(&a, &b, dt).expect("valid");
        assert!((phi[(0, 1)] - dt).abs() < 1e-15);
        assert!((gamma[(0, 0)] - dt * dt / 2.0).abs() < 1e-15);
        assert!((gamma[(1, 0)] - dt).abs() < 1e-15);
    }

    #[test]
    fn a_first_order_lag_matches_the_closed_form() {
        let a = Mat::from_row_slice(1, 1, &[-3.0]);
        let b = Mat::from_row_slice(1, 1, &[2.0]);
        let (phi, gamma) = zoh(&a, &b, 0.1).expect("valid");
        let e = (-0.3_f64).exp();
        assert!((phi[(0, 0)] - e).abs() < 1e-14);
        assert!((gamma[(0, 0)] - 2.0 / 3.0 * (1.0 - e)).abs() < 1e-14);
    }

    #[test]
    fn bad_steps_and_shapes_are_errors() {
        let a = Mat::identity(2, 2);
        let b = Mat::zeros(3, 1);
        assert!(zoh(&a, &b, 0.001).is_err());
        assert!(zoh(&a, &Mat::zeros(2, 1), 0.0).is_err());
        assert!(zoh(&a, &Mat::zeros(2, 1), f64::NAN).is_err());
    }
}
