//! The review as passes over the log, each a stream of its messages in file order, so that
//! memory stays flat with the log's length: an hour at 1 kHz is 3.6 million frames of each
//! channel, about 3 GB as frames in memory. What is kept grows only with what is reported
//! (phase transitions and segments, gaps, faults).
//!
//! 1. **Census**: counts, the ticks of each frame channel (as spans, so gaps are known),
//!    faults, phase transitions and segments, lockstep misses. It also fixes the sample series
//!    (truth, else sensors) and its length, hence the steady state (its second half).
//! 2. **Series**: effort, Ω_h, activation levels, and the mean and amplitude of each joint's
//!    steady-state angle.
//! 3. **Swing**: the zero crossings of the steady-state angle about that mean.

use super::metrics::{self, OmegaAccumulator, SAMPLE_RATE_HZ, SwingCrossings, SwingLevel};
use super::{
    ActivationEntry, FaultSummary, Gap, LockstepMissEntry, PhaseSegment, PhaseTransitionEntry,
    Sources, phase_name,
};
use crate::derive_events;
use crate::event::Event;
use crate::reader::{Channels, Message, StreamSummary};
use crate::writer::ChannelCounts;
use exo_frames::{JOINTS, LEGS, Leg, TorqueFrame};
use std::collections::{BTreeMap, VecDeque};

/// A log the review can read more than once, message by message in file order.
pub(crate) trait Passes {
    /// What can go wrong reading it.
    type Error;
    /// Hands every readable message of `channels` to `sink`, in file order, and says what else
    /// was found.
    fn pass(
        &mut self,
        channels: Channels,
        sink: &mut dyn FnMut(&Message),
    ) -> Result<StreamSummary, Self::Error>;
}

/// The ticks seen on one channel, as inclusive spans `start → end` (in any order of arrival).
#[derive(Debug, Default)]
pub(crate) struct TickSpans(BTreeMap<u64, u64>);

impl TickSpans {
    fn insert(&mut self, t: u64) {
        if let Some((&start, end)) = self.0.range_mut(..=t).next_back() {
            if *end >= t {
                return;
            }
            if *end + 1 == t {
                *end = t;
                if let Some(next_end) = self.0.remove(&(t + 1)) {
                    self.0.insert(start, next_end);
                }
                return;
            }
        }
        let end = self.0.remove(&(t + 1)).unwrap_or(t);
        self.0.insert(t, end);
    }

    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    fn first(&self) -> Option<u64> {
        self.0.keys().next().copied()
    }

    fn last(&self) -> Option<u64> {
        self.0.values().next_back().copied()
    }

    /// The stretches missing between spans.
    fn gaps(&self) -> Vec<Gap> {
        let spans: Vec<(u64, u64)> = self.0.iter().map(|(&a, &b)| (a, b)).collect();
        spans
            .windows(2)
            .map(|w| {
                let (after_tick, next_tick) = (w[0].1, w[1].0);
                Gap {
                    after_tick,
                    next_tick,
                    ticks_lost: next_tick - after_tick - 1,
                    seconds_lost: (next_tick - after_tick - 1) as f64 / SAMPLE_RATE_HZ,
                }
            })
            .collect()
    }
}

/// True if the ticks missing between torque frames `a` and `b` (`a` < `b`) overlap a gap of
/// the primary channel. Overlap, not containment: a damaged chunk holds every channel's
/// messages of its ticks, but a tick's messages may straddle the chunk's edges differently per
/// channel, so the torque frames' jump and the primary channel's gap can differ by a tick or
/// two at either end (a transition seen across such a jump has no known tick).
fn across_gap(gaps: &[Gap], a: u64, b: u64) -> bool {
    gaps.iter()
        .any(|g| g.after_tick + 1 < b && a + 1 < g.next_tick)
}

/// One leg's phase segment under construction: code, first and last tick, and whether the
/// torque frames jumped ticks right after it with the same phase (merged again at the end
/// unless a gap of the primary channel lies in the jump).
#[derive(Clone, Copy, Debug)]
struct Segment {
    code: u8,
    start: u64,
    end: u64,
    jump_after: bool,
}

/// Pass 1.
#[derive(Debug, Default)]
pub(crate) struct Census {
    pub counts: ChannelCounts,
    sensor_ticks: TickSpans,
    truth_ticks: TickSpans,
    torque_ticks: TickSpans,
    diagnostics_ticks: TickSpans,
    pub faults: BTreeMap<String, FaultSummary>,
    /// Transitions, each with the torque ticks it was seen between when they were not
    /// consecutive (dropped at the end if a gap lies between them: its tick is unknown).
    transitions: Vec<(PhaseTransitionEntry, Option<(u64, u64)>)>,
    segments: [Vec<Segment>; LEGS],
    prev_torque: Option<TorqueFrame>,
    pub lockstep_misses: u64,
    pub miss_list: Vec<LockstepMissEntry>,
    pub parameter_changes: Vec<crate::ParameterChange>,
}

impl Census {
    pub(crate) fn take(&mut self, m: &Message) {
        match m {
            Message::Sensor(f) => {
                self.counts.sensor += 1;
                self.sensor_ticks.insert(f.tick);
            }
            Message::Truth(f) => {
                self.counts.truth += 1;
                self.truth_ticks.insert(f.tick);
            }
            Message::Diagnostics(f) => {
                self.counts.diagnostics += 1;
                self.diagnostics_ticks.insert(f.tick);
            }
            Message::Torque(f) => {
                self.counts.torque += 1;
                self.torque_ticks.insert(f.tick);
                self.torque(f);
            }
            Message::Event(e) => {
                self.counts.events += 1;
                if let Event::ParameterChange(c) = e {
                    self.parameter_changes.push(c.clone());
                }
                if let Event::LockstepMiss {
                    tick,
                    expected_seq,
                    got_seq,
                    reason,
                } = e
                {
                    self.lockstep_misses += 1;
                    if self.miss_list.len() < super::MAX_LISTED_MISSES {
                        self.miss_list.push(LockstepMissEntry {
                            tick: *tick,
                            expected_seq: *expected_seq,
                            got_seq: *got_seq,
                            reason: reason.clone(),
                        });
                    }
                }
            }
            Message::RobotDescription(_) => self.counts.robot_description = 1,
            Message::Input(_) => self.counts.input += 1,
        }
    }

    fn torque(&mut self, f: &TorqueFrame) {
        for fault in f.fault_flags().iter() {
            let e = self
                .faults
                .entry(fault.name().to_string())
                .or_insert(FaultSummary {
                    ticks: 0,
                    onsets: 0,
                    first_tick: f.tick,
                });
            e.ticks += 1;
        }
        let prev = self.prev_torque.as_ref();
        let jump = prev
            .filter(|p| f.tick > p.tick + 1)
            .map(|p| (p.tick, f.tick));
        for ev in derive_events(prev, f) {
            match ev {
                Event::PhaseTransition {
                    tick,
                    leg,
                    from,
                    to,
                } => self.transitions.push((
                    PhaseTransitionEntry {
                        tick,
                        leg: leg.name().to_string(),
                        from: from.name().to_string(),
                        to: to.name().to_string(),
                    },
                    jump,
                )),
                Event::Fault { faults: new, .. } => {
                    for fault in new.iter() {
                        if let Some(e) = self.faults.get_mut(fault.name()) {
                            e.onsets += 1;
                        }
                    }
                }
                _ => {}
            }
        }
        for leg in Leg::ALL {
            let code = f.phase[leg as usize];
            let segs = &mut self.segments[leg as usize];
            match segs.last_mut() {
                Some(s) if s.code == code && f.tick <= s.end + 1 => s.end = f.tick,
                last => {
                    if let Some(s) = last
                        && s.code == code
                    {
                        s.jump_after = true;
                    }
                    segs.push(Segment {
                        code,
                        start: f.tick,
                        end: f.tick,
                        jump_after: false,
                    });
                }
            }
        }
        self.prev_torque = Some(*f);
    }

    /// The ticks of the run's primary channel: sensor frames (one per tick of the loop), else
    /// truth, torque, diagnostics.
    fn primary(&self) -> &TickSpans {
        [
            &self.sensor_ticks,
            &self.truth_ticks,
            &self.torque_ticks,
            &self.diagnostics_ticks,
        ]
        .into_iter()
        .find(|s| !s.is_empty())
        .unwrap_or(&self.diagnostics_ticks)
    }

    pub(crate) fn first_tick(&self) -> Option<u64> {
        self.primary().first()
    }

    pub(crate) fn last_tick(&self) -> Option<u64> {
        self.primary().last()
    }

    pub(crate) fn gaps(&self) -> Vec<Gap> {
        self.primary().gaps()
    }

    /// Transitions, without those whose torque frames straddle a gap.
    pub(crate) fn phase_transitions(&mut self, gaps: &[Gap]) -> Vec<PhaseTransitionEntry> {
        std::mem::take(&mut self.transitions)
            .into_iter()
            .filter(|(_, jump)| !jump.is_some_and(|(a, b)| across_gap(gaps, a, b)))
            .map(|(t, _)| t)
            .collect()
    }

    /// Per leg, the segments, split where a gap lies between two torque frames.
    pub(crate) fn phase_timeline(&self, gaps: &[Gap]) -> BTreeMap<String, Vec<PhaseSegment>> {
        let mut out = BTreeMap::new();
        for leg in Leg::ALL {
            let mut merged: Vec<Segment> = Vec::new();
            for s in &self.segments[leg as usize] {
                match merged.last_mut() {
                    Some(m) if m.jump_after && !across_gap(gaps, m.end, s.start) => {
                        m.end = s.end;
                        m.jump_after = s.jump_after;
                    }
                    _ => merged.push(*s),
                }
            }
            let segs = merged
                .iter()
                .map(|s| PhaseSegment {
                    phase: phase_name(s.code),
                    start_tick: s.start,
                    end_tick: s.end,
                    duration_s: (s.end.saturating_sub(s.start) + 1) as f64 / SAMPLE_RATE_HZ,
                })
                .collect();
            out.insert(leg.name().to_string(), segs);
        }
        out
    }

    /// Which series the metrics use (fixed by what the log holds).
    pub(crate) fn plan(&self) -> Plan {
        let (angle, len) = if self.counts.truth > 0 {
            (Some(Channel::Truth), self.counts.truth)
        } else if self.counts.sensor > 0 {
            (Some(Channel::Sensor), self.counts.sensor)
        } else {
            (None, 0)
        };
        // The controller's velocity (measured or estimated) is the better one when logged for
        // the same ticks.
        let velocity = match angle {
            Some(Channel::Sensor) if self.counts.diagnostics == self.counts.sensor => {
                Some(Channel::Diagnostics)
            }
            a => a,
        };
        let len = len as usize;
        Plan {
            angle,
            velocity,
            muscle: angle == Some(Channel::Truth),
            phases: self.counts.torque > 0,
            len,
            steady_from: len / 2,
        }
    }
}

/// A channel a sample series comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Channel {
    Truth,
    Sensor,
    Diagnostics,
}

impl Channel {
    /// The reader's channel of this series.
    fn read(self) -> Channels {
        match self {
            Channel::Truth => Channels::TRUTH,
            Channel::Sensor => Channels::SENSOR,
            Channel::Diagnostics => Channels::DIAGNOSTICS,
        }
    }

    fn name(self) -> String {
        match self {
            Channel::Truth => "truth",
            Channel::Sensor => "sensor",
            Channel::Diagnostics => "diagnostics",
        }
        .into()
    }
}

/// The series the metrics are computed from, fixed by the census.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plan {
    angle: Option<Channel>,
    velocity: Option<Channel>,
    /// Muscle torque from truth.
    muscle: bool,
    /// Torque frames (the phases) exist.
    phases: bool,
    /// Samples in the series (a file that grows between passes is read no further).
    pub len: usize,
    /// First sample of the steady state.
    pub steady_from: usize,
}

impl Plan {
    pub(crate) fn sources(&self) -> Sources {
        Sources {
            angle: self.angle.map(Channel::name),
            velocity: self.velocity.map(Channel::name),
            muscle_torque: self.muscle.then(|| Channel::Truth.name()),
        }
    }

    /// The channels pass 2 reads: the series' sources, the truth for the muscle torque and
    /// the torque frames for the phases the activation levels are split by.
    pub(crate) fn series_channels(&self) -> Channels {
        let mut c = Channels::NONE;
        for ch in [self.angle, self.velocity].into_iter().flatten() {
            c |= ch.read();
        }
        if self.muscle {
            c |= Channels::TRUTH;
            if self.phases {
                c |= Channels::TORQUE;
            }
        }
        c
    }

    /// The channel pass 3 reads: the angle series' source.
    pub(crate) fn swing_channels(&self) -> Channels {
        self.angle.map_or(Channels::NONE, Channel::read)
    }

    pub(crate) fn has_angle(&self) -> bool {
        self.angle.is_some()
    }

    pub(crate) fn has_muscle(&self) -> bool {
        self.muscle
    }

    /// `(tick, values)` of message `m` for the series from `channel`, if it is one.
    fn sample(channel: Option<Channel>, m: &Message, what: Series) -> Option<(u64, [f32; JOINTS])> {
        match (channel?, m, what) {
            (Channel::Truth, Message::Truth(f), Series::Angle) => Some((f.tick, f.angle)),
            (Channel::Truth, Message::Truth(f), Series::Velocity) => Some((f.tick, f.velocity)),
            (Channel::Sensor, Message::Sensor(f), Series::Angle) => Some((f.tick, f.angle)),
            (Channel::Sensor, Message::Sensor(f), Series::Velocity) => Some((f.tick, f.velocity)),
            (Channel::Diagnostics, Message::Diagnostics(f), Series::Velocity) => {
                Some((f.tick, f.velocity))
            }
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Series {
    Angle,
    Velocity,
}

/// Replaces non-finite samples by the previous finite one of the same joint (0 before any),
/// counting them, so one bad sample cannot turn a whole metric into NaN.
#[derive(Clone, Copy, Debug, Default)]
struct Patch {
    last: [f64; JOINTS],
    bad: usize,
}

impl Patch {
    fn apply(&mut self, v: [f32; JOINTS]) -> [f64; JOINTS] {
        let mut out = [0.0; JOINTS];
        for ((o, last), v) in out.iter_mut().zip(&mut self.last).zip(v) {
            let v = f64::from(v);
            if v.is_finite() {
                *last = v;
            } else {
                self.bad += 1;
            }
            *o = *last;
        }
        out
    }

    fn note(&self, what: &str, notes: &mut Vec<String>) {
        if self.bad > 0 {
            notes.push(format!(
                "{} non-finite {what} samples were replaced by the previous value",
                self.bad
            ));
        }
    }
}

/// One series (angle or velocity) read in order: its sample index and patched values.
#[derive(Clone, Copy, Debug, Default)]
struct Cursor {
    next: usize,
    patch: Patch,
}

impl Cursor {
    /// `(index, tick, patched values)` of the next sample, if `m` is one within the plan.
    fn take(
        &mut self,
        plan: &Plan,
        channel: Option<Channel>,
        m: &Message,
        what: Series,
    ) -> Option<(usize, u64, [f64; JOINTS])> {
        let (tick, v) = Plan::sample(channel, m, what)?;
        if self.next >= plan.len {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some((i, tick, self.patch.apply(v)))
    }
}

/// Pass 2.
#[derive(Debug)]
pub(crate) struct SeriesPass {
    plan: Plan,
    angle: Cursor,
    velocity: Cursor,
    muscle: Patch,
    pub steady_state_from_tick: Option<u64>,
    level: [SwingLevel; JOINTS],
    omega: [OmegaAccumulator; JOINTS],
    effort_sum: [f64; JOINTS],
    effort_n: usize,
    activation: Activation,
}

impl SeriesPass {
    pub(crate) fn new(plan: Plan) -> Self {
        SeriesPass {
            plan,
            angle: Cursor::default(),
            velocity: Cursor::default(),
            muscle: Patch::default(),
            steady_state_from_tick: None,
            level: [SwingLevel::default(); JOINTS],
            omega: std::array::from_fn(|_| OmegaAccumulator::new(plan.len, plan.steady_from)),
            effort_sum: [0.0; JOINTS],
            effort_n: 0,
            activation: Activation::default(),
        }
    }

    pub(crate) fn take(&mut self, m: &Message) {
        let plan = self.plan;
        if let Some((i, tick, a)) = self.angle.take(&plan, plan.angle, m, Series::Angle) {
            if i == plan.steady_from {
                self.steady_state_from_tick = Some(tick);
            }
            if i >= plan.steady_from {
                for (l, x) in self.level.iter_mut().zip(a) {
                    l.push(x);
                }
            }
            if plan.muscle
                && let Message::Truth(f) = m
            {
                let tau = self.muscle.apply(f.muscle_torque);
                for (s, t) in self.effort_sum.iter_mut().zip(tau) {
                    *s += t.abs();
                }
                self.effort_n += 1;
                if plan.phases {
                    self.activation.truth(f.tick, f.seq, tau);
                }
            }
        }
        if let Some((_, _, v)) = self
            .velocity
            .take(&plan, plan.velocity, m, Series::Velocity)
        {
            for (o, v) in self.omega.iter_mut().zip(v) {
                o.push(v);
            }
        }
        if plan.muscle
            && plan.phases
            && let Message::Torque(f) = m
        {
            self.activation.torque(f.seq, f.phase);
        }
    }

    /// The notes on patched samples, in the order angle, velocity, muscle torque.
    pub(crate) fn notes(&self, notes: &mut Vec<String>) {
        self.angle.patch.note("angle", notes);
        self.velocity.patch.note("velocity", notes);
        self.muscle.note("muscle torque", notes);
    }

    pub(crate) fn effort(&self) -> Option<[f64; JOINTS]> {
        (self.effort_n > 0).then(|| self.effort_sum.map(|s| s / self.effort_n as f64))
    }

    pub(crate) fn omega(&self, j: usize) -> Option<metrics::OmegaSummary> {
        self.plan.velocity.and_then(|_| self.omega[j].finish())
    }

    pub(crate) fn activation(&mut self) -> Vec<ActivationEntry> {
        if !(self.plan.muscle && self.plan.phases) {
            return Vec::new();
        }
        std::mem::take(&mut self.activation).finish()
    }

    /// The crossing detectors for pass 3, per joint (`None` where the joint does not swing).
    pub(crate) fn swing_pass(&self) -> SwingPass {
        SwingPass {
            plan: self.plan,
            angle: Cursor::default(),
            crossings: self.level.map(|l| l.crossings()),
        }
    }
}

/// Pass 3.
#[derive(Debug)]
pub(crate) struct SwingPass {
    plan: Plan,
    angle: Cursor,
    pub crossings: [Option<SwingCrossings>; JOINTS],
}

impl SwingPass {
    pub(crate) fn needed(&self) -> bool {
        self.crossings.iter().any(Option::is_some)
    }

    pub(crate) fn take(&mut self, m: &Message) {
        let plan = self.plan;
        if let Some((i, tick, a)) = self.angle.take(&plan, plan.angle, m, Series::Angle)
            && i >= plan.steady_from
        {
            let t = tick as f64 / SAMPLE_RATE_HZ;
            for (c, x) in self.crossings.iter_mut().zip(a) {
                if let Some(c) = c {
                    c.push(t, x);
                }
            }
        }
    }
}

/// Torque frames kept for truth samples that have not arrived yet, and truth samples waiting
/// for their torque frame, at most this many sequence numbers apart (in a file both come
/// within a tick or two of each other).
const JOIN_HORIZON: u64 = 1000;

/// Activation levels per leg and phase (see [`ActivationEntry`]): each truth sample takes the
/// phase of the torque frame answering the same sensor `seq`, joined as they stream by.
#[derive(Debug, Default)]
struct Activation {
    phases: BTreeMap<u64, [u8; LEGS]>,
    max_torque_seq: Option<u64>,
    pending: VecDeque<(u64, u64, [f64; JOINTS])>,
    prev_tick: Option<u64>,
    legs: [LegActivation; LEGS],
}

impl Activation {
    fn torque(&mut self, seq: u64, phase: [u8; LEGS]) {
        self.phases.insert(seq, phase);
        self.max_torque_seq = Some(self.max_torque_seq.map_or(seq, |m| m.max(seq)));
        self.drain(false);
    }

    fn truth(&mut self, tick: u64, seq: u64, tau: [f64; JOINTS]) {
        self.pending.push_back((tick, seq, tau));
        self.drain(false);
    }

    /// Takes every waiting sample whose torque frame is known, or can no longer come (the torque
    /// frames are past it by the horizon, or `all` at the end).
    fn drain(&mut self, all: bool) {
        while let Some(&(tick, seq, tau)) = self.pending.front() {
            let phase = self.phases.get(&seq).copied();
            let gone = all
                || self
                    .max_torque_seq
                    .is_some_and(|m| m > seq.saturating_add(JOIN_HORIZON));
            if phase.is_none() && !gone {
                return;
            }
            self.pending.pop_front();
            self.sample(tick, phase, tau);
            // Torque frames far behind the truth samples are no longer needed.
            let keep_from = seq.saturating_sub(JOIN_HORIZON);
            while self
                .phases
                .first_key_value()
                .is_some_and(|(&s, _)| s < keep_from)
            {
                self.phases.pop_first();
            }
        }
    }

    fn sample(&mut self, tick: u64, phase: Option<[u8; LEGS]>, tau: [f64; JOINTS]) {
        // An occurrence does not go on across missing ticks.
        let jumped = self.prev_tick.is_some_and(|p| tick > p + 1);
        self.prev_tick = Some(tick);
        for leg in Leg::ALL {
            let acc = &mut self.legs[leg as usize];
            let Some(phases) = phase else {
                acc.close();
                continue;
            };
            if jumped {
                acc.close();
            }
            let code = phases[leg as usize];
            if acc.run.as_ref().is_some_and(|r| r.0 != code) {
                acc.close();
            }
            let r = acc.run.get_or_insert((code, 0, [0.0; 2]));
            r.1 += 1;
            for (k, j) in [leg.hip(), leg.knee()].iter().enumerate() {
                r.2[k] += tau[*j as usize].abs();
            }
        }
    }

    fn finish(mut self) -> Vec<ActivationEntry> {
        self.drain(true);
        let mut out = Vec::new();
        for leg in Leg::ALL {
            let acc = &mut self.legs[leg as usize];
            acc.close();
            let joints = [leg.hip(), leg.knee()];
            // Phases in code order: the papers' sequence order.
            for (&code, &(occ, samples, sums)) in &acc.done {
                out.push(ActivationEntry {
                    leg: leg.name().to_string(),
                    phase: phase_name(code),
                    occurrences: occ,
                    mean_duration_s: samples as f64 / occ as f64 / SAMPLE_RATE_HZ,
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
}

/// One leg: the occurrence in progress `(phase code, samples, per-joint sums of |τ_m|)` and,
/// per phase code, `(occurrences, samples, per-joint sum of occurrence means)`.
#[derive(Debug, Default)]
struct LegActivation {
    run: Option<(u8, u64, [f64; 2])>,
    done: BTreeMap<u8, (u64, u64, [f64; 2])>,
}

impl LegActivation {
    fn close(&mut self) {
        if let Some((code, n, sums)) = self.run.take()
            && n > 0
        {
            let e = self.done.entry(code).or_insert((0, 0, [0.0; 2]));
            e.0 += 1;
            e.1 += n;
            for (total, sum) in e.2.iter_mut().zip(sums) {
                *total += sum / n as f64;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gap(after_tick: u64, next_tick: u64) -> Gap {
        Gap {
            after_tick,
            next_tick,
            ticks_lost: next_tick - after_tick - 1,
            seconds_lost: (next_tick - after_tick - 1) as f64 / SAMPLE_RATE_HZ,
        }
    }

    /// The case a damaged chunk gave in CI (the review invented a transition): the primary
    /// channel lost 20,000..20,128 and the torque frames 20,001..20,127, so neither contains the
    /// other.
    #[test]
    fn a_torque_jump_overlapping_a_gap_at_either_end_is_across_it() {
        let gaps = [gap(19_999, 20_129)];
        assert!(across_gap(&gaps, 20_000, 20_128));
        assert!(across_gap(&gaps, 19_990, 20_128));
        assert!(across_gap(&gaps, 20_000, 20_140));
        assert!(across_gap(&gaps, 19_990, 20_140));
        // Missing ticks that do not meet the gap's.
        assert!(!across_gap(&gaps, 19_000, 19_999));
        assert!(!across_gap(&gaps, 20_129, 20_200));
        assert!(!across_gap(&gaps, 20_128, 20_130));
        assert!(!across_gap(&[], 0, 100));
    }
}
