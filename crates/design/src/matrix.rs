//! Small dense-matrix helpers shared by the design tools (nalgebra `DMatrix<f64>`): checks of
//! finiteness, symmetry and definiteness with messages that name the matrix, eigenvalue
//! moduli, and the PBH rank test used for stabilisability and detectability.

use crate::error::{DesignError, Result};
use nalgebra::{Complex, DMatrix};

/// A dense real matrix.
pub type Mat = DMatrix<f64>;

/// Builds a matrix from row-major rows; `name` is used in errors (ragged or empty rows).
pub fn from_rows(name: &str, rows: &[Vec<f64>]) -> Result<Mat> {
    let n = rows.len();
    if n == 0 {
        return Err(DesignError::Dimension(format!("`{name}` has no rows")));
    }
    let m = rows[0].len();
    if m == 0 {
        return Err(DesignError::Dimension(format!(
            "`{name}` has an empty first row"
        )));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != m {
            return Err(DesignError::Dimension(format!(
                "`{name}` row {i} has {} entries, row 0 has {m}",
                r.len()
            )));
        }
    }
    let out = Mat::from_fn(n, m, |i, j| rows[i][j]);
    check_finite(name, &out)?;
    Ok(out)
}

/// Row-major rows of a matrix (for JSON and TOML output).
pub fn to_rows(m: &Mat) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Errors if any entry is NaN or infinite.
pub fn check_finite(name: &str, m: &Mat) -> Result<()> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            if !m[(i, j)].is_finite() {
                return Err(DesignError::NonFinite(format!(
                    "`{name}`[{i}][{j}] = {}",
                    m[(i, j)]
                )));
            }
        }
    }
    Ok(())
}

/// Errors unless `m` is `rows` x `cols`.
pub fn check_shape(name: &str, m: &Mat, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(DesignError::Dimension(format!(
            "`{name}` is {}x{}, expected {rows}x{cols}",
            m.nrows(),
            m.ncols()
        )));
    }
    Ok(())
}

/// Largest absolute entry.
pub fn max_abs(m: &Mat) -> f64 {
    m.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()))
}

/// What a weight matrix must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Definiteness {
    /// Symmetric positive semi-definite (state weights, process noise).
    SemiDefinite,
    /// Symmetric positive definite (input weights, measurement noise).
    Definite,
}

/// Errors unless `m` is square, symmetric (to 1e-9 relative) and (semi-)definite.
///
/// Why relative tolerances: weights are often written with a few digits in TOML; a matrix
/// symmetric to its printed precision must pass, an asymmetric one (a typo) must not.
pub fn check_weight(name: &str, m: &Mat, need: Definiteness) -> Result<()> {
    if m.nrows() != m.ncols() {
        return Err(DesignError::Dimension(format!(
            "`{name}` is {}x{}, must be square",
            m.nrows(),
            m.ncols()
        )));
    }
    let scale = max_abs(m).max(f64::MIN_POSITIVE);
    let asym = max_abs(&(m - m.transpose()));
    if asym > 1e-9 * scale {
        return Err(DesignError::Weight(format!(
            "`{name}` is not symmetric (max |{name} - {name}ᵀ| = {asym:e})"
        )));
    }
    let sym = (m + m.transpose()) * 0.5;
    let eig = sym.symmetric_eigenvalues();
    let min = eig.iter().copied().fold(f64::INFINITY, f64::min);
    match need {
        Definiteness::SemiDefinite if min < -1e-12 * scale => Err(DesignError::Weight(format!(
            "`{name}` is indefinite (smallest eigenvalue {min:e}); it must be positive semi-definite"
        ))),
        Definiteness::Definite if min <= 1e-12 * scale || scale == f64::MIN_POSITIVE => {
            Err(DesignError::Weight(format!(
                "`{name}` is not positive definite (smallest eigenvalue {min:e})"
            )))
        }
        _ => Ok(()),
    }
}

/// Eigenvalues of a square real matrix (complex in general).
pub fn eigenvalues(m: &Mat) -> Result<Vec<Complex<f64>>> {
    let schur = nalgebra::linalg::Schur::try_new(m.clone(), 1e-14, 10_000).ok_or_else(|| {
        DesignError::NoSolution("eigenvalue iteration did not converge".to_owned())
    })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Spectral radius (largest eigenvalue modulus) of a square real matrix.
pub fn spectral_radius(m: &Mat) -> Result<f64> {
    Ok(eigenvalues(m)?.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// The modes of `a` with modulus ≥ 1 (within 1e-9) that `b` cannot reach (PBH test:
/// rank [A − λI, B] < n). Empty means (A, B) is stabilisable.
pub fn unreachable_unstable_modes(a: &Mat, b: &Mat) -> Result<Vec<Complex<f64>>> {
    let n = a.nrows();
    let scale = max_abs(a).max(max_abs(b)).max(1.0);
    let mut bad = Vec::new();
    for lambda in eigenvalues(a)? {
        if lambda.norm() < 1.0 - 1e-9 {
            continue;
        }
        let mut pbh = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        for i in 0..n {
            for j in 0..n {
                pbh[(i, j)] = Complex::new(a[(i, j)], 0.0);
            }
            pbh[(i, i)] -= lambda;
            for j in 0..b.ncols() {
                pbh[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let sv = pbh.singular_values();
        let smallest = sv.iter().copied().fold(f64::INFINITY, f64::min);
        if smallest < 1e-9 * scale {
            bad.push(lambda);
        }
    }
    Ok(bad)
}

/// Inverse of a square matrix, with a clear error when it is (numerically) singular.
pub fn inverse(name: &str, m: &Mat) -> Result<Mat> {
    let lu = m.clone().lu();
    let inv = lu
        .try_inverse()
        .ok_or_else(|| DesignError::NoSolution(format!("`{name}` is singular")))?;
    check_finite(name, &inv)?;
    Ok(inv)
}

/// Formats a complex number compactly for messages.
pub fn fmt_complex(z: Complex<f64>) -> String {
    if z.im.abs() < 1e-12 {
        format!("{:.6}", z.re)
    } else {
        format!("{:.6}{:+.6}i", z.re, z.im)
    }
}
