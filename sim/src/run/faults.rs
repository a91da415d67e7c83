//! Injected faults (`exo sim --fault SPEC`), on the simulator's side of the wire: the
//! controller sees only what real hardware would send it.
//!
//! Every fault is an [`Effect`] of the run's one [`super::schedule::Schedule`], so its start
//! and end are logged as events like any other. The grammar (docs/reliability.md):
//!
//! ```text
//! SPEC  = PART ":" KIND ["=" VALUE] "@" START ["+" DURATION]      (seconds)
//! PART  = frf.(left|right).(heel|toe)       KIND stuck | dropout | noise=σ N | bias=N
//!       | encoder.(left|right).(hip|knee)   KIND freeze | jump=rad | noise=σ rad
//!       | torque.(left|right).(hip|knee)    KIND bias=N m        (the joint torque sensor)
//!       | frames.sensor                     KIND drop=p | dup=p | reorder=p | delay=ms | freeze
//!       | frames.torque                     KIND drop=p | dup=p | reorder=p | delay=ms
//!       | controller                        KIND hang | kill     (no duration)
//!       | log                               KIND full            (no duration)
//! ```
//!
//! `p` is the probability per tick (0 < p ≤ 1), drawn from a generator seeded by the spec's
//! text, so a spec always hits the same ticks. Examples: `frf.left.heel:stuck@2.0+1.5`,
//! `encoder.right.knee:jump=0.3@3`, `frames.sensor:drop=0.05@1+2`, `controller:kill@2.5`.

use super::schedule::{ControllerFault, Effect, Now, Timed};
use super::sensor::Noise;
use exo_frames::{Joint, Leg, SensorFrame, TorqueFrame};
use std::collections::VecDeque;

/// A spec that does not parse: the message names the part that is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("--fault {spec:?}: {message}")]
pub struct FaultSpecError {
    /// The spec as given.
    pub spec: String,
    /// What is wrong with it.
    pub message: String,
}

/// A parsed fault spec: what, when.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultSpec {
    /// The spec's text.
    pub text: String,
    /// What is injected.
    pub kind: FaultKind,
    /// Start, s.
    pub start: f32,
    /// Duration, s (`None`: to the end of the run).
    pub duration: Option<f32>,
}

/// Where a sensor-frame fault acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// One FRF load cell: heel (`toe = false`) or forefoot.
    Frf {
        /// The leg.
        leg: Leg,
        /// The forefoot sensor (else the heel's).
        toe: bool,
        /// What it does.
        mode: SignalFault,
    },
    /// One joint encoder.
    Encoder {
        /// The joint.
        joint: Joint,
        /// What it does.
        mode: SignalFault,
    },
    /// One joint torque sensor.
    TorqueSensor {
        /// The joint.
        joint: Joint,
        /// What it does.
        mode: SignalFault,
    },
    /// The sensor-frame stream.
    SensorFrames(StreamFault),
    /// The torque-frame stream.
    TorqueFrames(StreamFault),
    /// The controller process.
    Controller(ControllerFault),
    /// The log's disk is full.
    DiskFull,
}

/// What happens to one reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SignalFault {
    /// Stuck at the value it read when the fault started (an FRF "stuck", an encoder
    /// "freeze").
    Stuck,
    /// Reads 0 (a cable pulled from an analogue load cell).
    Dropout,
    /// Added Gaussian noise of this σ.
    Noise(f32),
    /// Added offset.
    Bias(f32),
    /// A step offset (an encoder that slipped), rad.
    Jump(f32),
}

/// What happens to a frame stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StreamFault {
    /// Each frame lost with this probability.
    Drop(f32),
    /// Each frame sent twice with this probability.
    Duplicate(f32),
    /// Each frame held back one tick (and sent after the next) with this probability.
    Reorder(f32),
    /// Every frame late by this many ticks.
    Delay(u32),
    /// New sequence numbers, old data: the readings of the fault's first tick, repeated.
    Freeze,
}

fn leg(word: &str) -> Option<Leg> {
    match word {
        "left" => Some(Leg::Left),
        "right" => Some(Leg::Right),
        _ => None,
    }
}

fn joint(side: Leg, word: &str) -> Option<Joint> {
    match word {
        "hip" => Some(side.hip()),
        "knee" => Some(side.knee()),
        _ => None,
    }
}

impl FaultSpec {
    /// Parses `PART:KIND[=VALUE]@START[+DURATION]`.
    pub fn parse(text: &str) -> Result<FaultSpec, FaultSpecError> {
        let err = |m: String| FaultSpecError {
            spec: text.to_owned(),
            message: m,
        };
        let (what, when) = text.split_once('@').ok_or_else(|| {
            err("no time: add @START or @START+DURATION (seconds), e.g. @2.0+1.5".into())
        })?;
        let (part, kind) = what.split_once(':').ok_or_else(|| {
            err(format!(
                "PART {what:?} has no :KIND (e.g. frf.left.heel:stuck)"
            ))
        })?;
        let (kind, value) = match kind.split_once('=') {
            Some((k, v)) => (k, Some(v)),
            None => (kind, None),
        };
        let (start, duration) = match when.split_once('+') {
            Some((s, d)) => (s, Some(d)),
            None => (when, None),
        };
        let start: f32 = start
            .parse()
            .ok()
            .filter(|s: &f32| s.is_finite() && (0.0..=3600.0).contains(s))
            .ok_or_else(|| err(format!("START {start:?} is not a time of 0–3600 s")))?;
        let duration = match duration {
            None => None,
            Some(d) => Some(
                d.parse()
                    .ok()
                    .filter(|d: &f32| d.is_finite() && *d >= 0.001 && *d <= 3600.0)
                    .ok_or_else(|| err(format!("DURATION {d:?} is not 0.001–3600 s")))?,
            ),
        };
        let number = |lo: f32, hi: f32, unit: &str| -> Result<f32, FaultSpecError> {
            let v = value.ok_or_else(|| err(format!("KIND {kind} needs a value: {kind}=…")))?;
            v.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite() && *x >= lo && *x <= hi)
                .ok_or_else(|| err(format!("VALUE {kind}={v} is not in {lo}–{hi}{unit}")))
        };
        let bare = || -> Result<(), FaultSpecError> {
            match value {
                Some(v) => Err(err(format!("KIND {kind} takes no value (got ={v})"))),
                None => Ok(()),
            }
        };
        let words: Vec<&str> = part.split('.').collect();
        let signal = |allowed: &[&str], unit_noise: f32, unit: &str| {
            if !allowed.contains(&kind) {
                return Err(err(format!(
                    "KIND {kind:?} is not one of {} for {part}",
                    allowed.join(", ")
                )));
            }
            Ok(match kind {
                "stuck" | "freeze" => {
                    bare()?;
                    SignalFault::Stuck
                }
                "dropout" => {
                    bare()?;
                    SignalFault::Dropout
                }
                "noise" => SignalFault::Noise(number(0.0, unit_noise, unit)?),
                "bias" => SignalFault::Bias(number(-unit_noise, unit_noise, unit)?),
                _ => SignalFault::Jump(number(-unit_noise, unit_noise, unit)?),
            })
        };
        let stream = |torque: bool| -> Result<StreamFault, FaultSpecError> {
            Ok(match kind {
                "drop" => StreamFault::Drop(number(0.0001, 1.0, "")?),
                "dup" => StreamFault::Duplicate(number(0.0001, 1.0, "")?),
                "reorder" => StreamFault::Reorder(number(0.0001, 1.0, "")?),
                "delay" => StreamFault::Delay(number(1.0, 1000.0, " ms")?.round() as u32),
                "freeze" if !torque => {
                    bare()?;
                    StreamFault::Freeze
                }
                _ => {
                    return Err(err(format!(
                        "KIND {kind:?} is not one of drop, dup, reorder, delay{} for {part}",
                        if torque { "" } else { ", freeze" }
                    )));
                }
            })
        };
        let side =
            |w: &str| leg(w).ok_or_else(|| err(format!("PART {part}: {w:?} is not left or right")));
        let kind_parsed = match words.as_slice() {
            ["frf", l, foot] => {
                let toe = match *foot {
                    "heel" => false,
                    "toe" => true,
                    _ => return Err(err(format!("PART {part}: {foot:?} is not heel or toe"))),
                };
                FaultKind::Frf {
                    leg: side(l)?,
                    toe,
                    mode: signal(&["stuck", "dropout", "noise", "bias"], 1800.0, " N")?,
                }
            }
            ["encoder", l, j] => FaultKind::Encoder {
                joint: joint(side(l)?, j)
                    .ok_or_else(|| err(format!("PART {part}: {j:?} is not hip or knee")))?,
                mode: signal(&["freeze", "jump", "noise"], 3.0, " rad")?,
            },
            ["torque", l, j] => FaultKind::TorqueSensor {
                joint: joint(side(l)?, j)
                    .ok_or_else(|| err(format!("PART {part}: {j:?} is not hip or knee")))?,
                mode: signal(&["bias"], 150.0, " N m")?,
            },
            ["frames", "sensor"] => FaultKind::SensorFrames(stream(false)?),
            ["frames", "torque"] => FaultKind::TorqueFrames(stream(true)?),
            ["controller"] => FaultKind::Controller(match kind {
                "hang" => bare().map(|()| ControllerFault::Hang)?,
                "kill" => bare().map(|()| ControllerFault::Kill)?,
                _ => {
                    return Err(err(format!(
                        "KIND {kind:?} is not hang or kill for controller"
                    )));
                }
            }),
            ["log"] => match kind {
                "full" => bare().map(|()| FaultKind::DiskFull)?,
                _ => return Err(err(format!("KIND {kind:?} is not full for log"))),
            },
            _ => {
                return Err(err(format!(
                    "PART {part:?} is not one of frf.SIDE.(heel|toe), encoder.SIDE.(hip|knee), \
                     torque.SIDE.(hip|knee), frames.sensor, frames.torque, controller, log"
                )));
            }
        };
        if duration.is_some()
            && matches!(kind_parsed, FaultKind::Controller(_) | FaultKind::DiskFull)
        {
            return Err(err(format!(
                "PART {part} has no duration: a {kind} lasts to the end of the run (use @START)"
            )));
        }
        Ok(FaultSpec {
            text: text.to_owned(),
            kind: kind_parsed,
            start,
            duration,
        })
    }

    /// The fault as an event of the schedule.
    pub fn timed(&self) -> Timed {
        let end = self.duration.map(|d| self.start + d);
        let seed = self.text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
        });
        Timed {
            start: self.start,
            end,
            effect: Box::new(Injected {
                spec: self.clone(),
                rng: Noise::new(seed, true),
                held: None,
                queue: VecDeque::new(),
                previous: None,
                fired: false,
                frozen: None,
            }),
        }
    }
}

/// A fault of the schedule, with the state it needs.
#[derive(Clone, Debug)]
struct Injected {
    spec: FaultSpec,
    rng: Noise,
    /// A stuck reading, or a frame held back (reorder).
    held: Option<f32>,
    /// Delayed frames, with the tick they are due.
    queue: VecDeque<(u64, Frame)>,
    /// The last torque frame delivered (duplicates).
    previous: Option<TorqueFrame>,
    /// A one-off action done.
    fired: bool,
    /// The sensor frame being repeated (frozen stream), or held back (reorder).
    frozen: Option<Frame>,
}

#[derive(Clone, Copy, Debug)]
enum Frame {
    Sensor(SensorFrame),
    Torque(TorqueFrame),
}

impl Injected {
    fn chance(&mut self, p: f32) -> bool {
        self.rng.uniform() < p
    }

    fn signal(&mut self, mode: SignalFault, value: &mut f32) {
        match mode {
            SignalFault::Stuck => *value = *self.held.get_or_insert(*value),
            SignalFault::Dropout => *value = 0.0,
            SignalFault::Noise(s) => *value += self.rng.gauss(s),
            SignalFault::Bias(b) | SignalFault::Jump(b) => *value += b,
        }
    }
}

impl Effect for Injected {
    fn describe(&self) -> String {
        format!("fault {}", self.spec.text)
    }

    fn clone_box(&self) -> Box<dyn Effect> {
        Box::new(self.clone())
    }

    fn sensor(&mut self, _now: &Now<'_>, f: &mut SensorFrame) {
        match self.spec.kind {
            FaultKind::Frf { leg, toe, mode } => {
                let l = leg as usize;
                let mut v = if toe { f.frf_toe[l] } else { f.frf_heel[l] };
                self.signal(mode, &mut v);
                // The load cell's range still bounds what it can read.
                let v = v.clamp(0.0, 1800.0);
                if toe {
                    f.frf_toe[l] = v;
                } else {
                    f.frf_heel[l] = v;
                }
            }
            FaultKind::Encoder { joint, mode } => {
                let j = joint as usize;
                self.signal(mode, &mut f.angle[j]);
            }
            FaultKind::TorqueSensor { joint, mode } => {
                let j = joint as usize;
                self.signal(mode, &mut f.interaction_torque[j]);
                f.interaction_torque[j] = f.interaction_torque[j].clamp(-150.0, 150.0);
            }
            _ => {}
        }
    }

    fn outgoing(&mut self, now: &Now<'_>, frames: &mut Vec<SensorFrame>) {
        let FaultKind::SensorFrames(mode) = self.spec.kind else {
            return;
        };
        match mode {
            StreamFault::Drop(p) => {
                if self.chance(p) {
                    frames.clear();
                }
            }
            StreamFault::Duplicate(p) => {
                if self.chance(p)
                    && let Some(last) = frames.last().copied()
                {
                    frames.push(last);
                }
            }
            StreamFault::Reorder(p) => {
                if let Some(Frame::Sensor(h)) = self.frozen.take() {
                    frames.push(h);
                } else if self.chance(p)
                    && let Some(f) = frames.pop()
                {
                    self.frozen = Some(Frame::Sensor(f));
                }
            }
            StreamFault::Delay(d) => {
                for f in frames.drain(..) {
                    self.queue
                        .push_back((now.tick + d as u64, Frame::Sensor(f)));
                }
                while let Some((due, Frame::Sensor(f))) = self.queue.front().copied() {
                    if due > now.tick {
                        break;
                    }
                    self.queue.pop_front();
                    frames.push(f);
                }
            }
            StreamFault::Freeze => {
                for f in frames.iter_mut() {
                    let Frame::Sensor(old) = *self.frozen.get_or_insert(Frame::Sensor(*f)) else {
                        continue;
                    };
                    *f = SensorFrame {
                        seq: f.seq,
                        tick: f.tick,
                        task: f.task,
                        ..old
                    };
                }
            }
        }
    }

    fn incoming(&mut self, now: &Now<'_>, frame: &mut Option<TorqueFrame>) {
        let FaultKind::TorqueFrames(mode) = self.spec.kind else {
            return;
        };
        match mode {
            StreamFault::Drop(p) => {
                if self.chance(p) {
                    *frame = None;
                }
            }
            StreamFault::Duplicate(p) => {
                if self.chance(p) && self.previous.is_some() {
                    *frame = self.previous;
                }
            }
            StreamFault::Reorder(p) => {
                if let Some(Frame::Torque(h)) = self.frozen.take() {
                    // The held frame arrives after this tick's, which the drive then drops as
                    // older than the one it applied.
                    *frame = Some(h);
                } else if self.chance(p)
                    && let Some(f) = frame.take()
                {
                    self.frozen = Some(Frame::Torque(f));
                }
            }
            StreamFault::Delay(d) => {
                if let Some(f) = frame.take() {
                    self.queue
                        .push_back((now.tick + d as u64, Frame::Torque(f)));
                }
                while let Some((due, Frame::Torque(f))) = self.queue.front().copied() {
                    if due > now.tick {
                        break;
                    }
                    self.queue.pop_front();
                    *frame = Some(f);
                }
            }
            StreamFault::Freeze => {}
        }
        if frame.is_some() {
            self.previous = *frame;
        }
    }

    fn controller(&mut self, _now: &Now<'_>, action: &mut Option<ControllerFault>) {
        if let FaultKind::Controller(a) = self.spec.kind
            && !self.fired
        {
            self.fired = true;
            *action = Some(a);
        }
    }

    fn log(&mut self, _now: &Now<'_>, disk_full: &mut bool) {
        if self.spec.kind == FaultKind::DiskFull {
            *disk_full = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_bad_ones_name_the_part() {
        let s = FaultSpec::parse("frf.left.heel:stuck@2.0+1.5").unwrap();
        assert_eq!(s.start, 2.0);
        assert_eq!(s.duration, Some(1.5));
        assert!(matches!(
            s.kind,
            FaultKind::Frf {
                leg: Leg::Left,
                toe: false,
                mode: SignalFault::Stuck
            }
        ));
        let s = FaultSpec::parse("encoder.right.knee:jump=0.3@3").unwrap();
        assert!(matches!(
            s.kind,
            FaultKind::Encoder {
                joint: Joint::RightKnee,
                mode: SignalFault::Jump(_)
            }
        ));
        assert!(FaultSpec::parse("frames.sensor:drop=0.05@1+2").is_ok());
        assert!(FaultSpec::parse("frames.torque:delay=5@1+2").is_ok());
        assert!(FaultSpec::parse("controller:kill@2.5").is_ok());
        assert!(FaultSpec::parse("log:full@1").is_ok());
        for (bad, names) in [
            ("frf.left.heel:stuck", "no time"),
            ("frf.middle.heel:stuck@1", "PART frf.middle.heel"),
            ("frf.left.arch:stuck@1", "PART frf.left.arch"),
            ("frf.left.heel:melt@1", "KIND \"melt\""),
            ("frf.left.heel:noise@1", "needs a value"),
            ("frf.left.heel:stuck=3@1", "takes no value"),
            ("frames.sensor:drop=2@1", "VALUE drop=2"),
            ("frames.torque:freeze@1", "KIND \"freeze\""),
            ("frames.sensor:drop=0.1@x", "START \"x\""),
            ("frames.sensor:drop=0.1@1+0", "DURATION \"0\""),
            ("controller:kill@1+2", "no duration"),
            ("wheel:stuck@1", "PART \"wheel\""),
        ] {
            let e = FaultSpec::parse(bad).expect_err(bad).to_string();
            assert!(e.contains(names), "{bad}: {e}");
        }
    }
}
