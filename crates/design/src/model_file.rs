//! The model file read by `exo design lq` and `exo design kalman`: plain TOML matrices,
//! row-major arrays of arrays, so a model can be written by hand, by a script or by exo-design.
//!
//! ```toml
//! name = "admittance tracker"      # optional, free text
//! description = "..."              # optional, free text
//! dt = 0.001                       # optional: if present, `a` and `b` are continuous-time
//!                                  # and are discretised by zero-order hold at this step
//! a = [[0.0, 1.0], [0.0, 0.0]]
//! b = [[0.0], [1.0]]               # LQ: input matrix
//! c = [[1.0, 0.0]]                 # Kalman: measurement matrix
//! q = [[1.0, 0.0], [0.0, 0.1]]     # LQ: state weight; Kalman: process-noise covariance
//! r = [[0.01]]                     # LQ: input weight; Kalman: measurement-noise covariance
//! ```
//!
//! `q` and `r` are always the weights (covariances) of the DISCRETE problem, also when `dt`
//! is given: one rule for both tools, and the one the runtime sees (it runs the discrete model).

use crate::discretize::zoh;
use crate::error::{DesignError, Result};
use crate::matrix::{Mat, from_rows};
use std::path::Path;

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: Option<String>,
    description: Option<String>,
    dt: Option<f64>,
    a: Option<Vec<Vec<f64>>>,
    b: Option<Vec<Vec<f64>>>,
    c: Option<Vec<Vec<f64>>>,
    q: Option<Vec<Vec<f64>>>,
    r: Option<Vec<Vec<f64>>>,
}

/// A parsed model file: the matrices that are present, and whether `a`/`b` are continuous.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelFile {
    /// Where the model came from, for messages.
    pub origin: String,
    /// Free-text name.
    pub name: Option<String>,
    /// Free-text description.
    pub description: Option<String>,
    /// Step for ZOH discretisation; `None` means `a`, `b` are already discrete.
    pub dt: Option<f64>,
    /// State matrix.
    pub a: Option<Mat>,
    /// Input matrix.
    pub b: Option<Mat>,
    /// Measurement matrix.
    pub c: Option<Mat>,
    /// State weight / process-noise covariance.
    pub q: Option<Mat>,
    /// Input weight / measurement-noise covariance.
    pub r: Option<Mat>,
}

impl ModelFile {
    /// Parses model TOML text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let raw: RawModel = toml::from_str(text).map_err(|e| DesignError::Model {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let conv = |name: &str, rows: Option<Vec<Vec<f64>>>| -> Result<Option<Mat>> {
            rows.map(|r| from_rows(name, &r)).transpose()
        };
        Ok(Self {
            origin: origin.to_owned(),
            name: raw.name,
            description: raw.description,
            dt: raw.dt,
            a: conv("a", raw.a)?,
            b: conv("b", raw.b)?,
            c: conv("c", raw.c)?,
            q: conv("q", raw.q)?,
            r: conv("r", raw.r)?,
        })
    }

    /// Reads and parses a model file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| DesignError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// A required matrix, or a clear error naming the file and key.
    pub fn require(&self, key: &str) -> Result<&Mat> {
        let m = match key {
            "a" => &self.a,
            "b" => &self.b,
            "c" => &self.c,
            "q" => &self.q,
            "r" => &self.r,
            _ => &None,
        };
        m.as_ref().ok_or_else(|| DesignError::Model {
            origin: self.origin.clone(),
            message: format!("missing key `{key}`"),
        })
    }

    /// The discrete (A, B): as given, or ZOH-discretised when `dt` is present. Without `b`
    /// (a Kalman model may have none) a zero-column B is used for the discretisation.
    pub fn discrete_ab(&self) -> Result<(Mat, Option<Mat>)> {
        let a = self.require("a")?;
        match self.dt {
            None => Ok((a.clone(), self.b.clone())),
            Some(dt) => {
                let b = self.b.clone().unwrap_or_else(|| Mat::zeros(a.nrows(), 0));
                let (phi, gamma) = zoh(a, &b, dt)?;
                Ok((phi, self.b.as_ref().map(|_| gamma)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_parses_and_missing_keys_are_named() {
        let m = ModelFile::from_toml_str("a = [[1.0]]\nb = [[0.5]]", "m.toml").expect("valid");
        assert_eq!(m.a.as_ref().map(|a| a[(0, 0)]), Some(1.0));
        let e = m.require("q").unwrap_err().to_string();
        assert!(e.contains("m.toml") && e.contains("`q`"), "{e}");
    }

    #[test]
    fn ragged_rows_unknown_keys_and_syntax_errors_are_errors() {
        for (text, needle) in [
            ("a = [[1.0, 2.0], [3.0]]", "row 1"),
            ("a = [[1.0]]\nzz = 1", "zz"),
            ("a = [[1.0]", "m.toml"),
            ("a = []", "no rows"),
        ] {
            let e = ModelFile::from_toml_str(text, "m.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
