//! The replay itself: a log's controller inputs, checked to be complete, through the tick
//! driver (`exo_runtime::TickDriver`, the one the firmware and the host controller process
//! run), one step per input, in order.

use anyhow::anyhow;
use exo_control::config::params;
use exo_control::param_change::Interlock;
use exo_control::{Config, Controller};
use exo_frames::ParamValue;
use exo_frames::{DiagnosticsFrame, IntoBytes, TorqueFrame};
use exo_log::{ControllerInput, Event, LogContents, LoggedInput, ParameterChange};
use exo_runtime::TickDriver;

/// A log's inputs, ready to replay.
#[derive(Debug)]
pub struct Inputs {
    /// Every input the controller took, in order.
    pub sequence: Vec<LoggedInput>,
    /// Ticks of the run.
    pub ticks: u64,
    /// Said on stderr before the replay (an old log that does not record the inputs).
    pub notes: Vec<String>,
    /// The run-time parameter changes asked for during the run, in order: each is asked again
    /// before the first input of its tick, as the simulator sent it ahead of that tick's frame.
    pub changes: Vec<ParameterChange>,
    /// The inputs are the controller's own report (a realtime run): its last steps, taken
    /// after the simulator's last tick, may be missing, so the torque frames they made are not
    /// compared.
    pub reported: bool,
}

/// A log that cannot be replayed is bad input (status 3).
fn not_replayable(why: String) -> anyhow::Error {
    crate::exit::tag(crate::exit::Status::BadInput, anyhow!("{why}"))
}

/// Whether the log can be replayed, and its input sequence if so.
pub fn inputs(log: &LogContents) -> anyhow::Result<Inputs> {
    let meta = log
        .metadata
        .as_ref()
        .ok_or_else(|| not_replayable("the log has no run metadata (`exo.run`)".into()))?;
    let extra = |k: &str| meta.extra.iter().find(|(x, _)| x == k).map(|(_, v)| v);
    if let Some(d) = extra("decimation").filter(|d| d.as_str() != "1") {
        return Err(not_replayable(format!(
            "the log is decimated (telemetry of one tick in {d}): the controller's input of the \
             other ticks is not in it, so it cannot be replayed (record with --decimate 1)"
        )));
    }
    let recorded = extra(exo_log::CONTROLLER_INPUTS);
    let reported = recorded.is_some_and(|v| v == exo_log::INPUTS_REPORTED);
    if (recorded.is_some_and(|v| v != exo_log::INPUTS_RECORDED) && !reported)
        || (recorded.is_none() && extra("realtime").is_some_and(|v| v == "true"))
    {
        return Err(not_replayable(
            "the run was realtime: the controller's stale ticks came from its own clock and are \
             not in the log, so its inputs cannot be rebuilt (replay a lockstep run: exo sim \
             without --realtime)"
                .into(),
        ));
    }
    if log.sensors.is_empty() {
        return Err(not_replayable("the log has no /sensor frame".into()));
    }
    // A realtime run's `/input` is every input, as the controller reported it; otherwise it
    // holds the ticks whose inputs were not their `/sensor` frame.
    let sequence = if reported {
        if log.inputs.is_empty() {
            return Err(not_replayable(
                "the realtime run's log has no /input record of the controller's steps".into(),
            ));
        }
        log.inputs.clone()
    } else {
        exo_log::input_sequence(&log.sensors, &log.inputs)
            .map_err(|e| not_replayable(e.to_string()))?
    };
    let mut notes = Vec::new();
    if recorded.is_none() {
        notes.push(
            "the log does not record the controller's inputs (it is older than log format 4, or \
             not from exo sim): replayed as one step per /sensor frame, so stale ticks and \
             dropped, duplicated or delayed frames, if the run had any, are not reproduced"
                .into(),
        );
    }
    let mut changes: Vec<ParameterChange> = log.parameter_changes().cloned().collect();
    changes.sort_by_key(|c| c.requested_tick);
    Ok(Inputs {
        ticks: log.sensors.len() as u64,
        sequence,
        notes,
        changes,
        reported,
    })
}

/// What the controller did on the inputs.
#[derive(Debug)]
pub struct Replayed {
    /// The torque frame of every step (one per input).
    pub steps: Vec<TorqueFrame>,
    /// Per tick of the run: the torque frame of the tick's last step (the frame the simulator
    /// applies and logs).
    pub ticks: Vec<TorqueFrame>,
    /// Per tick, the diagnostics of that step, if asked for (for a log; 0.4 kB a tick).
    pub diagnostics: Vec<DiagnosticsFrame>,
    /// What became of each parameter change of the inputs, in their order.
    pub changes: Vec<ChangeOutcome>,
}

/// What became of one run-time parameter change in a replay.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ChangeOutcome {
    /// The run's tick at which it was asked.
    pub requested_tick: u64,
    /// The paths it sets.
    pub paths: Vec<String>,
    /// Each field's value before it was asked, in this replay's configuration.
    pub old: Vec<f64>,
    /// The controller tick of the first frame with the new values; `None` if refused.
    pub applied_tick: Option<u64>,
    /// Why it was refused.
    pub refused: Option<String>,
}

/// A logged change as the controller's entries: each value in its field's type (the log keeps
/// values as doubles, exact for every f32, count and switch).
fn entries(config: &Config, c: &ParameterChange) -> Vec<(String, ParamValue)> {
    c.fields
        .iter()
        .map(|f| {
            let v = match params::get(config, &f.path) {
                Ok(ParamValue::U32(_)) => ParamValue::U32(f.new as u32),
                Ok(ParamValue::Bool(_)) => ParamValue::Bool(f.new != 0.0),
                _ => ParamValue::F32(f.new as f32),
            };
            (f.path.clone(), v)
        })
        .collect()
}

/// Asks a logged change again of the controller, between two ticks, as the controller process
/// does (prepare, then swap).
fn change(driver: &mut TickDriver, c: &ParameterChange) -> ChangeOutcome {
    let interlock = if c.interlock == Interlock::Any.name() {
        Interlock::Any
    } else {
        Interlock::SafePhase
    };
    let set = entries(driver.controller().config(), c);
    let old = set
        .iter()
        .map(|(p, _)| {
            params::get(driver.controller().config(), p).map_or(f64::NAN, |v| match v {
                ParamValue::F32(x) => f64::from(x),
                ParamValue::U32(n) => f64::from(n),
                ParamValue::Bool(b) => f64::from(u8::from(b)),
            })
        })
        .collect();
    let outcome = driver
        .controller()
        .prepare_change(set.iter().map(|(p, v)| (p.as_str(), *v)), interlock)
        .and_then(|next| driver.apply_change(&next, interlock));
    let refused = outcome.err().map(|r| match r.entry() {
        Some(i) => format!(
            "{}: {r}",
            set.get(usize::from(i)).map_or("?", |(p, _)| p.as_str())
        ),
        None => r.to_string(),
    });
    ChangeOutcome {
        requested_tick: c.requested_tick,
        paths: set.into_iter().map(|(p, _)| p).collect(),
        old,
        applied_tick: outcome.ok(),
        refused,
    }
}

/// The channels a replay reads: the others are not decoded.
const REPLAYED: exo_log::Channels = exo_log::Channels::SENSOR
    .union(exo_log::Channels::TORQUE)
    .union(exo_log::Channels::INPUTS)
    .union(exo_log::Channels::EVENTS);

/// Reads what a replay needs of a log, streaming: metadata, `/sensor`, `/input`, `/torque`
/// (the other channels, most of a log's bytes, are not kept).
pub fn read(path: &std::path::Path) -> Result<LogContents, exo_log::LogError> {
    let mut log = LogContents::default();
    let summary = exo_log::stream(path, REPLAYED, &mut |m| match m {
        exo_log::Message::Sensor(f) => log.sensors.push(f),
        exo_log::Message::Torque(f) => log.torques.push(f),
        exo_log::Message::Input(i) => log.inputs.push(i),
        exo_log::Message::Event(e @ Event::ParameterChange(_)) => log.events.push(e),
        _ => {}
    })?;
    log.metadata = summary.metadata;
    log.start_unix_ns = summary.start_unix_ns;
    log.profile = summary.profile;
    log.truncated = summary.truncated;
    Ok(log)
}

/// Runs the controller with `config` on the inputs: each input one tick of the driver
/// (`step` on a frame, `stale_tick` without one), never overrun (a lockstep run has none).
pub fn run(config: &Config, inputs: &Inputs, keep_diagnostics: bool) -> anyhow::Result<Replayed> {
    let controller = Controller::new(config)
        .map_err(|e| anyhow!("the profile's configuration is invalid: {e}"))?;
    let mut driver = TickDriver::new(controller);
    let mut steps = Vec::with_capacity(inputs.sequence.len());
    let mut ticks = Vec::with_capacity(inputs.ticks as usize);
    let mut diagnostics = Vec::new();
    let mut changes = Vec::with_capacity(inputs.changes.len());
    let mut pending = inputs.changes.iter().peekable();
    let seq = &inputs.sequence;
    for (i, input) in seq.iter().enumerate() {
        while let Some(c) = pending.next_if(|c| c.requested_tick <= input.tick) {
            changes.push(change(&mut driver, c));
        }
        let torque = match &input.input {
            ControllerInput::Frame(f) => driver.compute(Some(f)),
            ControllerInput::StaleTick => driver.compute(None),
        };
        driver.end_tick(false);
        steps.push(torque);
        if seq.get(i + 1).is_none_or(|n| n.tick != input.tick) {
            ticks.push(torque);
            if keep_diagnostics {
                diagnostics.push(*driver.controller().diagnostics());
            }
        }
    }
    // Asked after the last input (the run ended first): refused in the log too.
    changes.extend(pending.map(|c| ChangeOutcome {
        requested_tick: c.requested_tick,
        paths: c.fields.iter().map(|f| f.path.clone()).collect(),
        old: c.fields.iter().map(|f| f.old).collect(),
        applied_tick: None,
        refused: Some("no input of the controller after it was asked".into()),
    }));
    Ok(Replayed {
        steps,
        ticks,
        diagnostics,
        changes,
    })
}

/// The first logged torque frame the replay does not reproduce.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Difference {
    /// The run's tick of the step (the log time of its input).
    pub tick: u64,
    /// The controller's tick count in the frame (1 for the first step).
    pub controller_tick: u64,
    /// The frame's sequence number (the run's tick of the sensor frame it answers).
    pub seq: u64,
    /// The torques logged, N m.
    pub logged_torque: [f32; exo_frames::JOINTS],
    /// The torques replayed, N m (`None`: the replay has no such step).
    pub replayed_torque: Option<[f32; exo_frames::JOINTS]>,
    /// The fault bits logged and replayed.
    pub faults: (u32, Option<u32>),
}

/// How the replay compares with the logged torque frames.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Check {
    /// Logged torque frames compared, bit for bit, with the replay's frame of the same step.
    pub compared: u64,
    /// The first that differs, if any.
    pub first_difference: Option<Difference>,
    /// Logged parameter changes whose outcome (applied at the same tick, or refused) the
    /// replay reproduces.
    pub changes_reproduced: u64,
    /// The first logged parameter change whose outcome the replay does not reproduce.
    pub first_change_difference: Option<ChangeOutcome>,
}

impl Check {
    /// True when every torque frame and every parameter change's outcome is reproduced.
    pub fn identical(&self) -> bool {
        self.first_difference.is_none() && self.first_change_difference.is_none()
    }
}

/// The first logged change whose outcome the replay does not reproduce, and how many did.
fn check_changes(inputs: &Inputs, replayed: &Replayed) -> (u64, Option<ChangeOutcome>) {
    let mut same = 0;
    for (logged, again) in inputs.changes.iter().zip(&replayed.changes) {
        if logged.applied_tick != again.applied_tick {
            return (same, Some(again.clone()));
        }
        same += 1;
    }
    (same, None)
}

/// A torque frame's bytes without the overrun supervisor's mark (`Fault::Overrun`).
fn without_overrun_mark(f: &TorqueFrame) -> Vec<u8> {
    let mut f = *f;
    f.faults &= !exo_frames::Fault::Overrun.bit();
    f.as_bytes().to_vec()
}

/// Compares every logged torque frame with the replay's frame of the same step (the frame's
/// `tick` is the controller's step count, so a frame the transport duplicated, delayed or
/// dropped on its way back is matched with the step that made it).
pub fn check(log: &LogContents, inputs: &Inputs, replayed: &Replayed) -> Check {
    let (changes_reproduced, first_change_difference) = check_changes(inputs, replayed);
    let mut compared = 0;
    for logged in &log.torques {
        let step = logged.tick.checked_sub(1).map(|s| s as usize);
        let replay = step.and_then(|s| replayed.steps.get(s));
        let same = if inputs.reported {
            // A realtime run: the controller's last steps may come after the log's end, and
            // its overrun supervisor acted on its own wall clock, after the controller, which
            // replay does not see. So a step past the inputs and a frame the supervisor made
            // safe are not compared, and its overrun mark is masked on both sides.
            if replay.is_none() || logged.faults & exo_frames::Fault::OverrunSafe.bit() != 0 {
                continue;
            }
            replay.is_some_and(|r| without_overrun_mark(r) == without_overrun_mark(logged))
        } else {
            replay.is_some_and(|r| r.as_bytes() == logged.as_bytes())
        };
        if !same {
            let tick = step
                .and_then(|s| inputs.sequence.get(s))
                .map_or(logged.seq, |i| i.tick);
            return Check {
                compared,
                first_difference: Some(Difference {
                    tick,
                    controller_tick: logged.tick,
                    seq: logged.seq,
                    logged_torque: logged.torque,
                    replayed_torque: replay.map(|r| r.torque),
                    faults: (logged.faults, replay.map(|r| r.faults)),
                }),
                changes_reproduced,
                first_change_difference,
            };
        }
        compared += 1;
    }
    Check {
        compared,
        first_difference: None,
        changes_reproduced,
        first_change_difference,
    }
}
