//! `exo sim --set`: `PATH=VALUE` changes the run's profile; `PATH=VALUE@SECONDS` is a run-time
//! parameter set, sent to the controller at that time through the simulator's schedule
//! (docs/control/parameters.md). Everything that can be known before the run is checked here
//! and is a usage error naming the field: the syntax, the path, a fixed section, the time.
//! Whether a run-time value obeys the rules depends on the configuration at that time, so the
//! controller decides, and a refusal is an audit event in the log.

use crate::exit::usage;
use exo_control::Config;
use exo_control::config::params::{self, PathError};
use exo_control::param_change::{Interlock, is_fixed};
use exo_frames::ParamValue;
use exo_sim::run::schedule::{ParamSet, SetParams, Timed};

/// `--set-interlock`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum InterlockArg {
    /// Only while the running sequence is in its safe phase.
    SafePhase,
    /// In any phase; the change is ramped.
    Any,
}

impl From<InterlockArg> for Interlock {
    fn from(a: InterlockArg) -> Self {
        match a {
            InterlockArg::SafePhase => Interlock::SafePhase,
            InterlockArg::Any => Interlock::Any,
        }
    }
}

/// The `--set` arguments of a run, sorted into profile changes and timed sets.
#[derive(Clone, Debug, Default)]
pub struct SetArgs {
    profile: Vec<(String, ParamValue)>,
    /// Sets by time (s), in time order; entries in the order given.
    timed: Vec<(f32, Vec<(String, ParamValue)>)>,
    interlock: Interlock,
}

impl SetArgs {
    /// Parses every `--set`; `duration` bounds the times.
    pub fn parse(
        args: &[String],
        interlock: InterlockArg,
        duration: f32,
    ) -> anyhow::Result<SetArgs> {
        let mut out = SetArgs {
            interlock: interlock.into(),
            ..SetArgs::default()
        };
        for text in args {
            let (change, at) = match text.rsplit_once('@') {
                Some((c, t)) => (c, Some(t)),
                None => (text.as_str(), None),
            };
            let (path, value) = exo_profile::parse_override(change)
                .map_err(|e| usage(format_args!("--set {e}")))?;
            let Some(at) = at else {
                out.profile.push((path, value));
                continue;
            };
            let t: f32 = at
                .trim()
                .parse()
                .ok()
                .filter(|t: &f32| t.is_finite() && *t >= 0.0)
                .ok_or_else(|| {
                    usage(format_args!(
                        "--set {text}: the time {at:?} is not a number of seconds ≥ 0"
                    ))
                })?;
            if t >= duration {
                return Err(usage(format_args!(
                    "--set {text}: {t} s is not within the run ({duration} s)"
                )));
            }
            check_runtime_path(&path).map_err(|why| usage(format_args!("--set {text}: {why}")))?;
            match out.timed.iter_mut().find(|(at, _)| *at == t) {
                Some((_, set)) => set.push((path, value)),
                None => out.timed.push((t, vec![(path, value)])),
            }
        }
        out.timed.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(out)
    }

    /// The `PATH=VALUE` changes of the run's profile, in the order given (the run applies them
    /// on top of the scenario's condition and validates the whole: `exo_sim::run::run_config`).
    pub fn overrides(&self) -> &[(String, ParamValue)] {
        &self.profile
    }

    /// The run-time sets, as events of the simulator's schedule.
    pub fn timed(&self) -> Vec<Timed> {
        self.timed
            .iter()
            .map(|(t, entries)| {
                Timed::new(
                    *t,
                    None,
                    SetParams {
                        set: ParamSet {
                            entries: entries.clone(),
                            interlock: self.interlock,
                            source: "script",
                        },
                        sent: false,
                    },
                )
            })
            .collect()
    }
}

/// A run-time path must name a parameter outside the fixed sections.
fn check_runtime_path(path: &str) -> Result<(), String> {
    if is_fixed(path) {
        return Err(format!(
            "{path} is in a section that never changes at run time (safety, monitor, \
             plausibility, sensors, device, wearer: H-PARAM-2); give it without @SECONDS to \
             change the run's profile"
        ));
    }
    match params::get(&Config::default(), path) {
        Ok(_) => Ok(()),
        Err(PathError::NotAParameter) => Err(format!("{path}: {}", PathError::NotAParameter)),
        Err(e) => Err(format!("{path}: {e}")),
    }
}
