//! Running trials: each is one `exo sim … --json` child of the pool ([`crate::pool`]), whose
//! log goes to `DIR/trials/<ID>.mcap` and whose row is written to `DIR/trials/<ID>.json` the
//! moment it ends. `exo sweep` and `exo tune` both run their trials here.

use super::grid::Trial;
use super::row::{self, Row};
use std::ffi::OsString;
use std::path::Path;

/// What every trial of a study shares.
#[derive(Clone, Debug)]
pub struct Study<'a> {
    /// The output directory.
    pub dir: &'a Path,
    /// The scenario.
    pub scenario: &'a str,
    /// Simulated duration, s (`None`: the scenario's own).
    pub duration: Option<f32>,
    /// The fixed `--set PATH=VALUE` of every trial.
    pub sets: &'a [String],
    /// The children's `--peer-timeout-ms`.
    pub peer_timeout_ms: u64,
}

impl Study<'_> {
    /// The `exo` arguments of a trial.
    pub fn argv(&self, t: &Trial) -> Vec<OsString> {
        let mut a: Vec<OsString> = vec![
            "sim".into(),
            self.scenario.into(),
            "--seed".into(),
            t.seed.to_string().into(),
            "--out".into(),
            row::log_path(self.dir, &t.id).into(),
            "--force".into(),
            "--json".into(),
            "--peer-timeout-ms".into(),
            self.peer_timeout_ms.to_string().into(),
        ];
        if let Some(d) = self.duration {
            a.push("--duration".into());
            a.push(format!("{d}").into());
        }
        for s in self.sets {
            a.push("--set".into());
            a.push(s.into());
        }
        for (p, v) in &t.values {
            a.push("--set".into());
            a.push(format!("{p}={v}").into());
        }
        a
    }

    /// Runs `trials`, `jobs` at a time with a progress bar of `what`, writing each row as its
    /// trial ends; returns the rows in the order of `trials`.
    pub fn run(&self, trials: &[Trial], jobs: usize, what: &str) -> anyhow::Result<Vec<Row>> {
        std::fs::create_dir_all(self.dir.join("trials"))?;
        let argv: Vec<Vec<OsString>> = trials.iter().map(|t| self.argv(t)).collect();
        let mut rows: Vec<Option<Row>> = vec![None; trials.len()];
        let template =
            format!("{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} trials, eta {{eta}}");
        crate::pool::run(&argv, jobs, &template, |i, f| {
            let t = &trials[i];
            let r = row::from_child(&t.id, self.scenario, t.params_json(), t.seed, &f);
            row::write(self.dir, &r)?;
            rows[i] = Some(r);
            Ok(())
        })?;
        Ok(rows.into_iter().flatten().collect())
    }
}
