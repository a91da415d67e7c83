//! A strict reader for the numeric CSV files the design tools take (identification data,
//! calibration trials): a header line naming the columns, then one row of numbers per sample.
//!
//! Strict because a silently skipped row or a NaN would bias an identification without anyone
//! noticing: every malformed value of a column the tool uses is an error naming the line and
//! column, and a row with the wrong number of fields is an error. Columns the tool does not use
//! are ignored, whatever they hold (a text column of notes, a trial label). Blank lines and
//! lines starting with `#` are skipped (comments); a UTF-8 byte-order mark is accepted.
//! Values are comma-separated with a decimal point: a semicolon- or tab-separated export (the
//! spreadsheet default in many locales) is named as such, not reported as a missing column.

use crate::error::{DesignError, Result};
use std::path::Path;

/// A table of named numeric columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Where the table came from, for messages.
    pub origin: String,
    /// Column names from the header, trimmed.
    pub names: Vec<String>,
    /// Columns of values, one Vec per name, all the same length (NaN where a cell is not a
    /// finite number; [`Table::column`] refuses such a column and names the cell).
    pub columns: Vec<Vec<f64>>,
    /// Per column, the first cell that is not a finite number: (file line, its text).
    bad: Vec<Option<(usize, String)>>,
    /// The file line number of each row (1-based), for messages.
    pub lines: Vec<usize>,
}

impl Table {
    /// Reads a CSV file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| DesignError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses CSV text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        let err = |message: String| DesignError::Data {
            origin: origin.to_owned(),
            message,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((_, header)) = rows.next() else {
            return Err(err("empty file: expected a header line".to_owned()));
        };
        if !header.contains(',') {
            for (sep, what) in [(';', "semicolons"), ('\t', "tabs")] {
                if header.contains(sep) {
                    return Err(err(format!(
                        "the header is separated by {what}, not commas: this reader takes \
                         comma-separated values with a decimal point (export as CSV with `,` \
                         between fields and `.` in numbers)"
                    )));
                }
            }
        }
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_owned()).collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(err(format!("header column {} has no name", i + 1)));
            }
            if n.parse::<f64>().is_ok() {
                return Err(err(format!(
                    "the first line must be a header of column names, found the number `{n}`"
                )));
            }
            if names[..i].contains(n) {
                return Err(err(format!("header names column `{n}` twice")));
            }
        }
        let mut columns = vec![Vec::new(); names.len()];
        let mut bad: Vec<Option<(usize, String)>> = vec![None; names.len()];
        let mut lines = Vec::new();
        for (line, row) in rows {
            let fields: Vec<&str> = row.split(',').collect();
            if fields.len() != names.len() {
                return Err(err(format!(
                    "line {line}: {} fields, the header has {}",
                    fields.len(),
                    names.len()
                )));
            }
            for ((field, col), first_bad) in fields.iter().zip(columns.iter_mut()).zip(&mut bad) {
                let field = field.trim();
                let v = field.parse::<f64>().ok().filter(|v| v.is_finite());
                if v.is_none() && first_bad.is_none() {
                    *first_bad = Some((line, field.to_owned()));
                }
                col.push(v.unwrap_or(f64::NAN));
            }
            lines.push(line);
        }
        Ok(Self {
            origin: origin.to_owned(),
            names,
            columns,
            bad,
            lines,
        })
    }

    /// The column named `name`: an error that lists what the file has if it is missing, or
    /// names the first cell that is not a finite number.
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        let err = |message: String| DesignError::Data {
            origin: self.origin.clone(),
            message,
        };
        let i = self.names.iter().position(|n| n == name).ok_or_else(|| {
            err(format!(
                "missing column `{name}` (the header has: {})",
                self.names.join(", ")
            ))
        })?;
        if let Some((line, text)) = &self.bad[i] {
            let what = if text.parse::<f64>().is_ok() {
                "is not a finite number"
            } else {
                "is not a number"
            };
            return Err(err(format!(
                "line {line}, column `{name}`: `{text}` {what}"
            )));
        }
        Ok(&self.columns[i])
    }

    /// Checks that all of `names` are present, naming every missing one at once.
    pub fn require(&self, names: &[&str]) -> Result<()> {
        let missing: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| !self.names.iter().any(|h| h == n))
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(DesignError::Data {
                origin: self.origin.clone(),
                message: format!(
                    "missing column{} {} (the header has: {})",
                    if missing.len() > 1 { "s" } else { "" },
                    missing
                        .iter()
                        .map(|m| format!("`{m}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    self.names.join(", ")
                ),
            })
        }
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True if the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// Checks that `t` is strictly increasing with a uniform step (each step within 1 % of the
/// median) and returns that step. `lines` gives file line numbers for the message.
pub fn uniform_step(t: &[f64], lines: &[usize], origin: &str) -> Result<f64> {
    let err = |message: String| DesignError::Data {
        origin: origin.to_owned(),
        message,
    };
    if t.len() < 2 {
        return Err(err(
            "need at least two samples to know the time step".to_owned()
        ));
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for (i, s) in steps.iter().enumerate() {
        if *s <= 0.0 {
            return Err(err(format!(
                "time does not increase at line {} (t = {} after {})",
                lines.get(i + 1).copied().unwrap_or(0),
                t[i + 1],
                t[i]
            )));
        }
    }
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    for (i, s) in steps.iter_mut().enumerate() {
        if (*s - median).abs() > 0.01 * median {
            return Err(err(format!(
                "non-uniform time step at line {}: {:.6} s where the median step is {:.6} s \
                 (resample the data to a fixed rate first)",
                lines.get(i + 1).copied().unwrap_or(0),
                *s,
                median
            )));
        }
    }
    // The mean step is more precise than the median of rounded printed times.
    Ok((t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_parses_with_comments_and_blank_lines() {
        let t = Table::parse("# c\nt, x\n0, 1\n\n0.5, 2\n", "f.csv").expect("valid");
        assert_eq!(t.column("x").expect("x"), &[1.0, 2.0]);
        assert_eq!(t.lines, vec![3, 5]);
    }

    #[test]
    fn malformed_tables_name_line_and_column() {
        for (text, needle) in [
            ("", "empty"),
            ("1,2\n3,4", "header"),
            ("t,x\n0,1,2", "line 2"),
            ("t,t\n0,1", "twice"),
        ] {
            let e = Table::parse(text, "f.csv").unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        for (text, needle) in [
            (
                "t,x\n0,1\n1,abc",
                "line 3, column `x`: `abc` is not a number",
            ),
            ("t,x\n0,NaN", "`NaN` is not a finite number"),
        ] {
            let t = Table::parse(text, "f.csv").expect("parses");
            let e = t.column("x").unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        let t = Table::parse("t,x\n0,1", "f.csv").expect("valid");
        let e = t
            .require(&["t", "angle", "torque"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`angle`, `torque`"), "{e}");
    }

    #[test]
    fn issue_11_a_bom_is_accepted_and_an_unused_text_column_ignored() {
        let t = Table::parse("\u{feff}t,x,note\n0,1,start\n1,2,end of trial\n", "f.csv")
            .expect("valid");
        assert_eq!(t.names[0], "t", "the BOM is not part of the first name");
        assert_eq!(t.column("x").expect("x"), &[1.0, 2.0]);
        let e = t.column("note").unwrap_err().to_string();
        assert!(e.contains("line 2, column `note`: `start`"), "{e}");
    }

    #[test]
    fn issue_11_a_semicolon_or_tab_separated_file_is_named_as_such() {
        for (text, what) in [
            ("t;angle;torque\n0;0,1;1\n", "semicolons"),
            ("t\tx\n0\t1\n", "tabs"),
        ] {
            let e = Table::parse(text, "f.csv").unwrap_err().to_string();
            assert!(e.contains(what) && e.contains("comma"), "{e}");
        }
    }

    #[test]
    fn time_must_be_uniform_and_increasing() {
        let lines: Vec<usize> = (2..8).collect();
        let ok = [0.0, 0.001, 0.002, 0.003, 0.004, 0.005];
        assert!((uniform_step(&ok, &lines, "f").expect("uniform") - 0.001).abs() < 1e-12);
        let gap = [0.0, 0.001, 0.002, 0.004, 0.005, 0.006];
        assert!(
            uniform_step(&gap, &lines, "f")
                .unwrap_err()
                .to_string()
                .contains("line 5")
        );
        let back = [0.0, 0.001, 0.0005, 0.002, 0.003, 0.004];
        assert!(
            uniform_step(&back, &lines, "f")
                .unwrap_err()
                .to_string()
                .contains("increase")
        );
    }
}
