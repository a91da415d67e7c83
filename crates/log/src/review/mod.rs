//! The review of a run: what `exo review` prints, as data ([`Review`], serde-serialisable for
//! `--json`), and the side-by-side comparison of two runs ([`Comparison`]).
//!
//! Metric sources: the simulator-truth channel where the log has one (true angles and
//! velocities, the wearer's muscle torque); otherwise the sensor and diagnostics channels (a
//! real exoskeleton has no muscle-torque truth, so effort and activation are then absent and a
//! note says why).

mod compare;
pub mod metrics;
mod report;

pub use compare::{ActivationDelta, Comparison, Delta, Differences, compare};

use crate::derive_events;
use crate::event::Event;
use crate::reader::LogContents;
use crate::writer::ChannelCounts;
use exo_frames::{JOINTS, Joint, LEGS, Leg, Phase, TorqueFrame};
use metrics::{OmegaSummary, Swing};
use std::collections::{BTreeMap, HashMap};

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

/// The gaps of a sorted tick series.
fn gaps_of(ticks: &[u64]) -> Vec<Gap> {
    ticks
        .windows(2)
        .filter(|w| w[1] > w[0] + 1)
        .map(|w| Gap {
            after_tick: w[0],
            next_tick: w[1],
            ticks_lost: w[1] - w[0] - 1,
            seconds_lost: (w[1] - w[0] - 1) as f64 / metrics::SAMPLE_RATE_HZ,
        })
        .collect()
}

/// True if some gap lies between ticks `a` and `b` (`a` < `b`).
fn across_gap(gaps: &[Gap], a: u64, b: u64) -> bool {
    gaps.iter().any(|g| g.after_tick >= a && g.next_tick <= b)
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

/// Reviews one log.
pub fn review(log: &LogContents) -> Review {
    let mut notes = Vec::new();
    let messages = ChannelCounts {
        sensor: log.sensors.len() as u64,
        torque: log.torques.len() as u64,
        diagnostics: log.diagnostics.len() as u64,
        truth: log.truths.len() as u64,
        events: log.events.len() as u64,
        robot_description: u64::from(log.robot_description.is_some()),
        ..ChannelCounts::default()
    };
    // The run's length is that of its primary channel: the sensor frames (one per tick of the
    // loop), else truth, torque, diagnostics. Channels can be offset by a tick (a controller
    // that stamps its own tick), which must not lengthen the run.
    let primary: Vec<u64> = if !log.sensors.is_empty() {
        log.sensors.iter().map(|f| f.tick).collect()
    } else if !log.truths.is_empty() {
        log.truths.iter().map(|f| f.tick).collect()
    } else if !log.torques.is_empty() {
        log.torques.iter().map(|f| f.tick).collect()
    } else {
        log.diagnostics.iter().map(|f| f.tick).collect()
    };
    let first_tick = primary.iter().copied().min();
    let last_tick = primary.iter().copied().max();
    let ticks = match (first_tick, last_tick) {
        (Some(a), Some(b)) => b - a + 1,
        _ => 0,
    };

    let mut sorted = primary.clone();
    sorted.sort_unstable();
    sorted.dedup();
    let gaps = gaps_of(&sorted);
    let lost_s = gaps.iter().map(|g| g.seconds_lost).sum();
    let (faults, phase_transitions) = faults_and_transitions(&log.torques, &gaps);
    let misses: Vec<LockstepMissEntry> = log
        .events
        .iter()
        .filter_map(|e| match e {
            Event::LockstepMiss {
                tick,
                expected_seq,
                got_seq,
                reason,
            } => Some(LockstepMissEntry {
                tick: *tick,
                expected_seq: *expected_seq,
                got_seq: *got_seq,
                reason: reason.clone(),
            }),
            _ => None,
        })
        .collect();

    // Sample series.
    let series = Series::from_log(log, &mut notes);
    let steady_from = series.len / 2;
    let steady_state_from_tick = series.ticks.get(steady_from).copied();

    let mut effort_nm = BTreeMap::new();
    let mut omega = BTreeMap::new();
    let mut omega_detail = BTreeMap::new();
    let mut swing_hz = BTreeMap::new();
    let mut swing_detail = BTreeMap::new();
    for j in Joint::ALL {
        let name = j.name().to_string();
        if let Some(tm) = &series.muscle
            && let Some(e) = metrics::mean_abs(&tm[j as usize])
        {
            effort_nm.insert(name.clone(), e);
        }
        if let Some(v) = &series.velocity
            && let Some(s) = metrics::omega_summary(&v[j as usize], steady_from)
        {
            omega.insert(name.clone(), s.steady_state_rad_s);
            omega_detail.insert(name.clone(), s);
        }
        let swing = series.angle.as_ref().and_then(|a| {
            let from = steady_from.min(series.time_s.len());
            metrics::swing_frequency(&series.time_s[from..], &a[j as usize][from..])
        });
        swing_hz.insert(name.clone(), swing.map(|s| s.frequency_hz));
        if let Some(s) = swing {
            swing_detail.insert(name, s);
        }
    }
    if series.muscle.is_none() {
        notes.push(
            "no simulator truth: wearer effort and activation levels are not available".into(),
        );
    }

    let activation_nm = activation(log, &series);
    let meta = log.metadata.as_ref();
    Review {
        file: None,
        scenario: meta.map(|m| m.scenario.clone()),
        assist: meta.map(|m| m.assist),
        seed: meta.map(|m| m.seed),
        ticks,
        first_tick,
        last_tick,
        duration_s: ticks as f64 / metrics::SAMPLE_RATE_HZ,
        messages,
        truncated: log.truncated.clone(),
        phase_timeline: phase_timeline(&log.torques, &gaps),
        gaps,
        lost_s,
        faults,
        lockstep_misses: misses.len() as u64,
        lockstep_miss_list: misses.into_iter().take(MAX_LISTED_MISSES).collect(),
        phase_transitions,
        effort_nm,
        activation_nm,
        rms_angular_velocity: omega,
        rms_angular_velocity_detail: omega_detail,
        swing_frequency_hz: swing_hz,
        swing_detail,
        steady_state_from_tick,
        sources: series.sources.clone(),
        notes,
    }
}

fn phase_name(code: u8) -> String {
    Phase::from_code(code).map_or_else(|| format!("unknown_{code}"), |p| p.name().to_string())
}

fn faults_and_transitions(
    torques: &[TorqueFrame],
    gaps: &[Gap],
) -> (BTreeMap<String, FaultSummary>, Vec<PhaseTransitionEntry>) {
    let mut faults: BTreeMap<String, FaultSummary> = BTreeMap::new();
    let mut transitions = Vec::new();
    let mut prev: Option<&TorqueFrame> = None;
    for f in torques {
        for fault in f.fault_flags().iter() {
            let e = faults
                .entry(fault.name().to_string())
                .or_insert(FaultSummary {
                    ticks: 0,
                    onsets: 0,
                    first_tick: f.tick,
                });
            e.ticks += 1;
        }
        let gap = prev.is_some_and(|p| p.tick < f.tick && across_gap(gaps, p.tick, f.tick));
        for ev in derive_events(prev, f) {
            match ev {
                // Its tick is unknown: somewhere in the gap.
                Event::PhaseTransition { .. } if gap => {}
                Event::PhaseTransition {
                    tick,
                    leg,
                    from,
                    to,
                } => transitions.push(PhaseTransitionEntry {
                    tick,
                    leg: leg.name().to_string(),
                    from: from.name().to_string(),
                    to: to.name().to_string(),
                }),
                Event::Fault { faults: new, .. } => {
                    for fault in new.iter() {
                        if let Some(e) = faults.get_mut(fault.name()) {
                            e.onsets += 1;
                        }
                    }
                }
                _ => {}
            }
        }
        prev = Some(f);
    }
    (faults, transitions)
}

fn phase_timeline(torques: &[TorqueFrame], gaps: &[Gap]) -> BTreeMap<String, Vec<PhaseSegment>> {
    let mut out = BTreeMap::new();
    for leg in Leg::ALL {
        let mut segs: Vec<PhaseSegment> = Vec::new();
        let mut cur: Option<(u8, u64, u64)> = None;
        for f in torques {
            let code = f.phase[leg as usize];
            match cur {
                Some((c, start, end))
                    if c == code && !(end < f.tick && across_gap(gaps, end, f.tick)) =>
                {
                    cur = Some((c, start, f.tick))
                }
                _ => {
                    if let Some((c, s, e)) = cur {
                        segs.push(segment(c, s, e));
                    }
                    cur = Some((code, f.tick, f.tick));
                }
            }
        }
        if let Some((c, s, e)) = cur {
            segs.push(segment(c, s, e));
        }
        out.insert(leg.name().to_string(), segs);
    }
    out
}

fn segment(code: u8, start: u64, end: u64) -> PhaseSegment {
    PhaseSegment {
        phase: phase_name(code),
        start_tick: start,
        end_tick: end,
        duration_s: (end.saturating_sub(start) + 1) as f64 / metrics::SAMPLE_RATE_HZ,
    }
}

/// The per-joint sample series the metrics use, one sample per tick of the chosen channel.
#[derive(Debug, Default)]
struct Series {
    len: usize,
    ticks: Vec<u64>,
    seqs: Vec<u64>,
    time_s: Vec<f64>,
    angle: Option<[Vec<f64>; JOINTS]>,
    velocity: Option<[Vec<f64>; JOINTS]>,
    muscle: Option<[Vec<f64>; JOINTS]>,
    sources: Sources,
}

fn columns<T>(frames: &[T], get: impl Fn(&T) -> [f32; JOINTS]) -> [Vec<f64>; JOINTS] {
    let mut cols: [Vec<f64>; JOINTS] = Default::default();
    for f in frames {
        for (c, v) in cols.iter_mut().zip(get(f)) {
            c.push(f64::from(v));
        }
    }
    cols
}

/// Replaces non-finite samples by the previous finite one (0 before any), counting them, so
/// one bad sample cannot turn a whole metric into NaN.
fn patch_non_finite(cols: &mut [Vec<f64>; JOINTS], what: &str, notes: &mut Vec<String>) {
    let mut bad = 0usize;
    for c in cols.iter_mut() {
        let mut last = 0.0;
        for v in c.iter_mut() {
            if v.is_finite() {
                last = *v;
            } else {
                *v = last;
                bad += 1;
            }
        }
    }
    if bad > 0 {
        notes.push(format!(
            "{bad} non-finite {what} samples were replaced by the previous value"
        ));
    }
}

impl Series {
    fn from_log(log: &LogContents, notes: &mut Vec<String>) -> Series {
        let mut s = Series::default();
        if !log.truths.is_empty() {
            let t = &log.truths;
            s.len = t.len();
            s.ticks = t.iter().map(|f| f.tick).collect();
            s.seqs = t.iter().map(|f| f.seq).collect();
            s.angle = Some(columns(t, |f| f.angle));
            s.velocity = Some(columns(t, |f| f.velocity));
            s.muscle = Some(columns(t, |f| f.muscle_torque));
            s.sources = Sources {
                angle: Some("truth".into()),
                velocity: Some("truth".into()),
                muscle_torque: Some("truth".into()),
            };
        } else if !log.sensors.is_empty() {
            let t = &log.sensors;
            s.len = t.len();
            s.ticks = t.iter().map(|f| f.tick).collect();
            s.seqs = t.iter().map(|f| f.seq).collect();
            s.angle = Some(columns(t, |f| f.angle));
            s.sources.angle = Some("sensor".into());
            // The controller's velocity (measured or estimated) is the better one when logged
            // for the same ticks.
            if log.diagnostics.len() == t.len() {
                s.velocity = Some(columns(&log.diagnostics, |f| f.velocity));
                s.sources.velocity = Some("diagnostics".into());
            } else {
                s.velocity = Some(columns(t, |f| f.velocity));
                s.sources.velocity = Some("sensor".into());
            }
        } else {
            notes.push("no truth or sensor frames: no joint metrics".into());
        }
        s.time_s = s
            .ticks
            .iter()
            .map(|&k| k as f64 / metrics::SAMPLE_RATE_HZ)
            .collect();
        for (cols, what) in [
            (&mut s.angle, "angle"),
            (&mut s.velocity, "velocity"),
            (&mut s.muscle, "muscle torque"),
        ] {
            if let Some(c) = cols {
                patch_non_finite(c, what, notes);
            }
        }
        s
    }
}

/// Activation levels per leg and phase (see [`ActivationEntry`]). Truth samples are matched to
/// the phase of the torque frame answering the same sensor `seq`.
fn activation(log: &LogContents, series: &Series) -> Vec<ActivationEntry> {
    let Some(muscle) = &series.muscle else {
        return Vec::new();
    };
    let phase_of: HashMap<u64, [u8; LEGS]> = log.torques.iter().map(|f| (f.seq, f.phase)).collect();
    if phase_of.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::new();
    for leg in Leg::ALL {
        let joints = [leg.hip(), leg.knee()];
        // (phase code) -> (occurrences, total duration samples, per-joint sum of occurrence means)
        let mut acc: BTreeMap<u8, (u64, u64, [f64; 2])> = BTreeMap::new();
        let mut run: Option<(u8, u64, [f64; 2])> = None;
        let close = |run: &mut Option<(u8, u64, [f64; 2])>,
                     acc: &mut BTreeMap<u8, (u64, u64, [f64; 2])>| {
            if let Some((code, n, sums)) = run.take()
                && n > 0
            {
                let e = acc.entry(code).or_insert((0, 0, [0.0; 2]));
                e.0 += 1;
                e.1 += n;
                for (total, sum) in e.2.iter_mut().zip(sums) {
                    *total += sum / n as f64;
                }
            }
        };
        for (i, seq) in series.seqs.iter().enumerate() {
            let Some(phases) = phase_of.get(seq) else {
                close(&mut run, &mut acc);
                continue;
            };
            // An occurrence does not go on across missing ticks.
            if i > 0 && series.ticks[i] > series.ticks[i - 1] + 1 {
                close(&mut run, &mut acc);
            }
            let code = phases[leg as usize];
            if run.as_ref().is_some_and(|r| r.0 != code) {
                close(&mut run, &mut acc);
            }
            let r = run.get_or_insert((code, 0, [0.0; 2]));
            r.1 += 1;
            for (k, j) in joints.iter().enumerate() {
                r.2[k] += muscle[*j as usize][i].abs();
            }
        }
        close(&mut run, &mut acc);
        // Phases in code order: the papers' sequence order.
        for (code, (occ, samples, sums)) in acc {
            out.push(ActivationEntry {
                leg: leg.name().to_string(),
                phase: phase_name(code),
                occurrences: occ,
                mean_duration_s: samples as f64 / occ as f64 / metrics::SAMPLE_RATE_HZ,
                joints: joints
                    .iter()
                    .zip(sums)
                    .map(|(j, s)| (j.name().to_string(), s / occ as f64))
                    .collect(),
            });
        }
    }
    out
}
