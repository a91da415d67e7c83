//! The replay itself: a log's controller inputs, checked to be complete, through the tick
//! driver (`exo_runtime::TickDriver`, the one the firmware and the host controller process
//! run), one step per input, in order.

use anyhow::anyhow;
use exo_control::{Config, Controller};
use exo_frames::{DiagnosticsFrame, IntoBytes, TorqueFrame};
use exo_log::{ControllerInput, LogContents, LoggedInput};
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
    if recorded.is_some_and(|v| v != exo_log::INPUTS_RECORDED)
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
    let sequence = exo_log::input_sequence(&log.sensors, &log.inputs)
        .map_err(|e| not_replayable(e.to_string()))?;
    let mut notes = Vec::new();
    if recorded.is_none() {
        notes.push(
            "the log does not record the controller's inputs (it is older than log format 4, or \
             not from exo sim): replayed as one step per /sensor frame, so stale ticks and \
             dropped, duplicated or delayed frames, if the run had any, are not reproduced"
                .into(),
        );
    }
    Ok(Inputs {
        ticks: log.sensors.len() as u64,
        sequence,
        notes,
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
}

/// Reads what a replay needs of a log, streaming: metadata, `/sensor`, `/input`, `/torque`
/// (the other channels, most of a log's bytes, are not kept).
pub fn read(path: &std::path::Path) -> Result<LogContents, exo_log::LogError> {
    let mut log = LogContents::default();
    let summary = exo_log::stream(path, &mut |m| match m {
        exo_log::Message::Sensor(f) => log.sensors.push(f),
        exo_log::Message::Torque(f) => log.torques.push(f),
        exo_log::Message::Input(i) => log.inputs.push(i),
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
    let seq = &inputs.sequence;
    for (i, input) in seq.iter().enumerate() {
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
    Ok(Replayed {
        steps,
        ticks,
        diagnostics,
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
}

/// Compares every logged torque frame with the replay's frame of the same step (the frame's
/// `tick` is the controller's step count, so a frame the transport duplicated, delayed or
/// dropped on its way back is matched with the step that made it).
pub fn check(log: &LogContents, inputs: &Inputs, replayed: &Replayed) -> Check {
    let mut compared = 0;
    for logged in &log.torques {
        let step = logged.tick.checked_sub(1).map(|s| s as usize);
        let replay = step.and_then(|s| replayed.steps.get(s));
        let same = replay.is_some_and(|r| r.as_bytes() == logged.as_bytes());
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
            };
        }
        compared += 1;
    }
    Check {
        compared,
        first_difference: None,
    }
}
