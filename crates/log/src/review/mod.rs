//! The review of a run: what `exo review` prints, as data ([`Review`], serde-serialisable for
//! `--json`), and the side-by-side comparison of two runs ([`Comparison`]).
//!
//! Metric sources: the simulator-truth channel where the log has one (true angles and
//! velocities, the wearer's muscle torque); otherwise the sensor and diagnostics channels (a
//! real exoskeleton has no muscle-torque truth, so effort and activation are then absent and a
//! note says why).

mod compare;
pub mod metrics;
mod passes;
mod report;

pub use compare::{ActivationDelta, Comparison, Delta, Differences, compare};

use crate::error::LogError;
use crate::reader::{Channels, LogContents, Message, StreamSummary};
use crate::writer::ChannelCounts;
use exo_frames::{Joint, Phase};
use metrics::{OmegaSummary, Swing};
use passes::{Census, Passes, SeriesPass};
use std::collections::BTreeMap;
use std::path::Path;

/// Lockstep misses listed one by one (all are counted).
pub const MAX_LISTED_MISSES: usize = 20;

/// One fault's record over the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FaultSummary {
    /// Ticks (torque frames) on which the fault was set.
    pub ticks: u64,
    /// Times it became set (onsets, from [`derive_events`]).
    pub onsets: u64,
    /// First tick it was set.
    pub first_tick: u64,
}

/// One lockstep miss.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LockstepMissEntry {
    /// Tick.
    pub tick: u64,
    /// Sequence number expected.
    pub expected_seq: u64,
    /// Sequence number received, if any.
    pub got_seq: Option<u64>,
    /// Why.
    pub reason: String,
}

/// One phase transition.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct PhaseTransitionEntry {
    /// Tick of the first torque frame in the new phase.
    pub tick: u64,
    /// `left` / `right`.
    pub leg: String,
    /// Phase left (its log name, e.g. `phase1`, `swing`).
    pub from: String,
    /// Phase entered.
    pub to: String,
}

/// One stretch of a leg in one phase.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PhaseSegment {
    /// Phase name (`unknown_<code>` for a code that names none).
    pub phase: String,
    /// First tick.
    pub start_tick: u64,
    /// Last tick (inclusive).
    pub end_tick: u64,
    /// Length, s.
    pub duration_s: f64,
}

/// Ticks missing from the log (a damaged chunk the reader skipped, or a cut): the primary
/// channel jumps from `after_tick` to `next_tick`. Phases are not bridged across a gap: a
/// segment ends at `after_tick`, the next starts at `next_tick`, and a change of phase across
/// it is not reported as a transition (its tick is unknown).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Gap {
    /// Last tick before the gap.
    pub after_tick: u64,
    /// First tick after it.
    pub next_tick: u64,
    /// Ticks missing.
    pub ticks_lost: u64,
    /// Time missing, s.
    pub seconds_lost: f64,
}

impl std::fmt::Display for Gap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ticks {}..{} are missing ({} ticks, {:.3} s lost); phases are not bridged across \
             the gap",
            self.after_tick + 1,
            self.next_tick - 1,
            self.ticks_lost,
            self.seconds_lost
        )
    }
}

/// Activation level of Kawamoto & Sankai 2005 eq (1), A = (1/T_p) ∫_{t_s}^{t_s+T_p} E(t) dt, with the muscle
/// torque |τ_m| as the activation proxy E: for each occurrence of the phase the mean |τ_m| of
/// each joint of the leg, then averaged over the occurrences (Kawamoto & Sankai 2005 §4.2 averages 10 steps).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ActivationEntry {
    /// `left` / `right`.
    pub leg: String,
    /// Phase name.
    pub phase: String,
    /// Occurrences of the phase (including ones cut by the start or end of the log).
    pub occurrences: u64,
    /// Mean length of an occurrence, s.
    pub mean_duration_s: f64,
    /// A per joint of this leg, N m, keyed by joint name.
    pub joints: BTreeMap<String, f64>,
}

/// Which channel each metric came from.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Sources {
    /// `truth` or `sensor`, or `None` without either.
    pub angle: Option<String>,
    /// `truth`, `diagnostics` or `sensor`.
    pub velocity: Option<String>,
    /// `truth`, or `None` (no simulator truth in the log).
    pub muscle_torque: Option<String>,
}

/// Everything `exo review` reports about one log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Review {
    /// The log file, when the caller knows it ([`review`] leaves it `None`; `exo review` sets
    /// it).
    pub file: Option<String>,
    /// Scenario from the run metadata.
    pub scenario: Option<String>,
    /// Assistance from the run metadata.
    pub assist: Option<bool>,
    /// Seed from the run metadata.
    pub seed: Option<u64>,
    /// Ticks the run spans: last − first + 1 of the sensor frames (else truth, torque,
    /// diagnostics).
    pub ticks: u64,
    /// First tick of the sensor frames (else truth, torque, diagnostics).
    pub first_tick: Option<u64>,
    /// Last tick of the same channel.
    pub last_tick: Option<u64>,
    /// `ticks` × 1 ms, s.
    pub duration_s: f64,
    /// Messages read per channel.
    pub messages: ChannelCounts,
    /// What could not be read, if anything ([`LogContents::truncated`]).
    pub truncated: Option<String>,
    /// Stretches of ticks missing from the primary channel, in order.
    pub gaps: Vec<Gap>,
    /// Time missing in all gaps, s (`duration_s` spans them).
    pub lost_s: f64,
    /// Per fault name: ticks set, onsets, first tick. Faults never set are absent.
    pub faults: BTreeMap<String, FaultSummary>,
    /// Number of lockstep-miss events.
    pub lockstep_misses: u64,
    /// The first [`MAX_LISTED_MISSES`] of them.
    pub lockstep_miss_list: Vec<LockstepMissEntry>,
    /// Every run-time parameter change, applied or refused, in order (the audit trail).
    pub parameter_changes: Vec<crate::ParameterChange>,
    /// Every phase transition, in order.
    pub phase_transitions: Vec<PhaseTransitionEntry>,
    /// Per leg (`left`, `right`): the phase segments in order.
    pub phase_timeline: BTreeMap<String, Vec<PhaseSegment>>,
    /// Wearer effort J_τm per joint (Lee & Sankai 2005 eq (12)), N m; empty without truth.
    pub effort_nm: BTreeMap<String, f64>,
    /// Activation level per leg and phase (Kawamoto & Sankai 2005 eq (1)); empty without truth or phases.
    pub activation_nm: Vec<ActivationEntry>,
    /// Steady-state RMS angular velocity Ω_h per joint (Aguirre-Ollinger et al. 2010 eq (23), T = 0.15 s), rad/s.
    pub rms_angular_velocity: BTreeMap<String, f64>,
    /// Ω_h mean, steady-state and maximum per joint.
    pub rms_angular_velocity_detail: BTreeMap<String, OmegaSummary>,
    /// Steady-state swing frequency per joint, Hz (`null` where the joint does not swing).
    pub swing_frequency_hz: BTreeMap<String, Option<f64>>,
    /// Swing amplitude and cycle count per joint where it swings.
    pub swing_detail: BTreeMap<String, Swing>,
    /// First tick of the steady state (the second half of the run).
    pub steady_state_from_tick: Option<u64>,
    /// Which channel each metric came from.
    pub sources: Sources,
    /// Anything the reader of the review should know (missing channels, skipped samples).
    pub notes: Vec<String>,
}

/// Reviews one log held in memory. For a file, [`review_file`] streams it instead.
pub fn review(log: &LogContents) -> Review {
    review_passes(&mut InMemory(log)).unwrap_or_else(|e| match e {})
}

/// Reviews a log file in three passes over it ([`passes`]), so memory stays flat with its
/// length. A file with nothing readable is an error, as for [`crate::read`]; a truncated or
/// damaged one is reviewed as far as it reads, with [`Review::truncated`] saying what was not.
pub fn review_file(path: &Path) -> Result<Review, LogError> {
    review_passes(&mut OnDisk(path))
}

struct InMemory<'a>(&'a LogContents);

impl Passes for InMemory<'_> {
    type Error = std::convert::Infallible;

    fn pass(
        &mut self,
        channels: Channels,
        sink: &mut dyn FnMut(&Message),
    ) -> Result<StreamSummary, Self::Error> {
        let log = self.0;
        let wants = |c: Channels| channels.contains(c);
        // Channel by channel: every pass is indifferent to how channels interleave.
        if wants(Channels::SENSOR) {
            log.sensors.iter().for_each(|f| sink(&Message::Sensor(*f)));
        }
        if wants(Channels::TORQUE) {
            log.torques.iter().for_each(|f| sink(&Message::Torque(*f)));
        }
        if wants(Channels::DIAGNOSTICS) {
            log.diagnostics
                .iter()
                .for_each(|f| sink(&Message::Diagnostics(*f)));
        }
        if wants(Channels::TRUTH) {
            log.truths.iter().for_each(|f| sink(&Message::Truth(*f)));
        }
        if wants(Channels::EVENTS) {
            log.events
                .iter()
                .for_each(|e| sink(&Message::Event(e.clone())));
        }
        if wants(Channels::INPUTS) {
            log.inputs.iter().for_each(|i| sink(&Message::Input(*i)));
        }
        if let Some(u) = &log.robot_description
            && wants(Channels::ROBOT_DESCRIPTION)
        {
            sink(&Message::RobotDescription(u.clone()));
        }
        Ok(StreamSummary {
            metadata: log.metadata.clone(),
            start_unix_ns: log.start_unix_ns,
            profile: log.profile.clone(),
            viewer_messages: log.viewer_messages,
            other_messages: log.other_messages,
            truncated: log.truncated.clone(),
        })
    }
}

struct OnDisk<'a>(&'a Path);

impl Passes for OnDisk<'_> {
    type Error = LogError;

    fn pass(
        &mut self,
        channels: Channels,
        sink: &mut dyn FnMut(&Message),
    ) -> Result<StreamSummary, LogError> {
        crate::stream(self.0, channels, &mut |m| sink(&m))
    }
}

fn review_passes<P: Passes>(log: &mut P) -> Result<Review, P::Error> {
    let mut notes = Vec::new();
    let mut census = Census::default();
    let summary = log.pass(Channels::ALL, &mut |m| census.take(m))?;
    let first_tick = census.first_tick();
    let last_tick = census.last_tick();
    let ticks = match (first_tick, last_tick) {
        (Some(a), Some(b)) => b - a + 1,
        _ => 0,
    };
    let gaps = census.gaps();
    let lost_s = gaps.iter().map(|g| g.seconds_lost).sum();
    let phase_transitions = census.phase_transitions(&gaps);
    let phase_timeline = census.phase_timeline(&gaps);

    let plan = census.plan();
    if !plan.has_angle() {
        notes.push("no truth or sensor frames: no joint metrics".into());
    }
    let mut series = SeriesPass::new(plan);
    if plan.len > 0 {
        log.pass(plan.series_channels(), &mut |m| series.take(m))?;
    }
    series.notes(&mut notes);
    let mut swing = series.swing_pass();
    if swing.needed() {
        log.pass(plan.swing_channels(), &mut |m| swing.take(m))?;
    }

    let effort = series.effort();
    let mut effort_nm = BTreeMap::new();
    let mut omega = BTreeMap::new();
    let mut omega_detail = BTreeMap::new();
    let mut swing_hz = BTreeMap::new();
    let mut swing_detail = BTreeMap::new();
    for j in Joint::ALL {
        let name = j.name().to_string();
        if let Some(e) = effort {
            effort_nm.insert(name.clone(), e[j as usize]);
        }
        if let Some(s) = series.omega(j as usize) {
            omega.insert(name.clone(), s.steady_state_rad_s);
            omega_detail.insert(name.clone(), s);
        }
        let s = swing.crossings[j as usize].and_then(|c| c.finish());
        swing_hz.insert(name.clone(), s.map(|s| s.frequency_hz));
        if let Some(s) = s {
            swing_detail.insert(name, s);
        }
    }
    if !plan.has_muscle() {
        notes.push(
            "no simulator truth: wearer effort and activation levels are not available".into(),
        );
    }
    let meta = summary.metadata.as_ref();
    Ok(Review {
        file: None,
        scenario: meta.map(|m| m.scenario.clone()),
        assist: meta.map(|m| m.assist),
        seed: meta.map(|m| m.seed),
        ticks,
        first_tick,
        last_tick,
        duration_s: ticks as f64 / metrics::SAMPLE_RATE_HZ,
        messages: census.counts,
        truncated: summary.truncated.clone(),
        phase_timeline,
        gaps,
        lost_s,
        faults: std::mem::take(&mut census.faults),
        lockstep_misses: census.lockstep_misses,
        lockstep_miss_list: std::mem::take(&mut census.miss_list),
        parameter_changes: std::mem::take(&mut census.parameter_changes),
        phase_transitions,
        effort_nm,
        activation_nm: series.activation(),
        rms_angular_velocity: omega,
        rms_angular_velocity_detail: omega_detail,
        swing_frequency_hz: swing_hz,
        swing_detail,
        steady_state_from_tick: series.steady_state_from_tick,
        sources: plan.sources(),
        notes,
    })
}

pub(crate) fn phase_name(code: u8) -> String {
    Phase::from_code(code).map_or_else(|| format!("unknown_{code}"), |p| p.name().to_string())
}
