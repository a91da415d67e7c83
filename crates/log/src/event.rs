//! Events: the discrete things that happen in a run (phase transitions, faults, lockstep
//! misses, messages), and the one function every producer derives them with.

use crate::proto::DecodeError;
use crate::schema::{EventRecord, event_kind};
use exo_frames::{Fault, FaultFlags, Leg, Phase, TorqueFrame};

/// One field of a parameter change.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ChangedField {
    /// The field's profile path (`compensation.left_knee.inertia.gain`).
    pub path: String,
    /// Its value before (switches 0/1; exact for every f32 and count).
    pub old: f64,
    /// The value asked for.
    pub new: f64,
}

/// A run-time parameter change (docs/control/parameters.md).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ParameterChange {
    /// The tick at which it was requested.
    pub requested_tick: u64,
    /// The first tick computed with the new values; `None` if refused.
    pub applied_tick: Option<u64>,
    /// Who asked: `script` (`exo sim --set`), `link` (the serial link), `replay`.
    pub source: String,
    /// The interlock it was asked under: `safe-phase` or `any`.
    pub interlock: String,
    /// The fields, in the order asked.
    pub fields: Vec<ChangedField>,
    /// Why it was refused (the field named), if it was.
    pub refused: Option<String>,
}

impl ParameterChange {
    /// One line: `applied at tick 2001: walk.hip_assist 8 -> 12` or `refused: …`.
    pub fn describe(&self) -> String {
        let fields: Vec<String> = self
            .fields
            .iter()
            .map(|f| format!("{} {} -> {}", f.path, show(f.old), show(f.new)))
            .collect();
        let what = match (&self.applied_tick, &self.refused) {
            (Some(t), _) => format!("applied at tick {t}"),
            (None, Some(why)) => format!("refused ({why})"),
            (None, None) => "refused".to_string(),
        };
        format!(
            "parameter change from {} ({}), requested at tick {}, {what}: {}",
            self.source,
            self.interlock,
            self.requested_tick,
            fields.join(", ")
        )
    }
}

/// A parameter's value as people read it: a whole number without a fraction, an f32 as the
/// f32 it is (`3.31`, not `3.309999942779541`; `1e30`).
fn show(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else if f64::from(v as f32) == v {
        format!("{:?}", v as f32)
    } else {
        format!("{v:?}")
    }
}

/// Something that happened at one tick.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A leg's phase changed (Kawamoto & Sankai 2005 Fig. 6–7 sequences, Suzuki et al. 2007 §4.2).
    PhaseTransition {
        /// Tick of the torque frame that shows the new phase.
        tick: u64,
        /// The leg.
        leg: Leg,
        /// Phase before.
        from: Phase,
        /// Phase after.
        to: Phase,
    },
    /// Faults that became set at this tick (onsets only; a fault that stays set is not repeated).
    Fault {
        /// Tick of the torque frame that first shows them.
        tick: u64,
        /// The newly set faults.
        faults: FaultFlags,
    },
    /// The lockstep transport did not get the frame it waited for.
    LockstepMiss {
        /// Tick at which it was detected.
        tick: u64,
        /// Sequence number expected.
        expected_seq: u64,
        /// Sequence number received instead, or `None` if nothing came (timeout, dead peer).
        got_seq: Option<u64>,
        /// What happened, in words.
        reason: String,
    },
    /// A run-time parameter change, applied or refused: the audit trail of tuning.
    ParameterChange(ParameterChange),
    /// Free text (start, stop, a peer's message, an undecodable code).
    Message {
        /// Tick it refers to.
        tick: u64,
        /// The text.
        text: String,
    },
}

impl Event {
    /// The tick of the event.
    pub fn tick(&self) -> u64 {
        match self {
            Event::PhaseTransition { tick, .. }
            | Event::Fault { tick, .. }
            | Event::LockstepMiss { tick, .. }
            | Event::Message { tick, .. } => *tick,
            Event::ParameterChange(c) => c.applied_tick.unwrap_or(c.requested_tick),
        }
    }

    /// One line for people (the `description` field of the log, and review output).
    pub fn describe(&self) -> String {
        match self {
            Event::PhaseTransition { leg, from, to, .. } => {
                format!("{} leg: {} -> {}", leg.name(), from.name(), to.name())
            }
            Event::Fault { faults, .. } => format!("fault: {}", fault_names(*faults)),
            Event::LockstepMiss {
                expected_seq,
                got_seq,
                reason,
                ..
            } => match got_seq {
                Some(g) => format!("lockstep miss: expected seq {expected_seq}, got {g}: {reason}"),
                None => {
                    format!("lockstep miss: expected seq {expected_seq}, got nothing: {reason}")
                }
            },
            Event::ParameterChange(c) => c.describe(),
            Event::Message { text, .. } => text.clone(),
        }
    }

    /// The wire form of the event (`exo.Event`).
    pub fn to_record(&self) -> EventRecord {
        let mut r = EventRecord {
            tick: self.tick(),
            description: self.describe(),
            ..EventRecord::default()
        };
        match self {
            Event::PhaseTransition { leg, from, to, .. } => {
                r.kind = event_kind::PHASE_TRANSITION;
                r.leg = *leg as u8;
                r.from_phase = from.code();
                r.to_phase = to.code();
            }
            Event::Fault { faults, .. } => {
                r.kind = event_kind::FAULT;
                r.faults = faults.0;
            }
            Event::LockstepMiss {
                expected_seq,
                got_seq,
                reason,
                ..
            } => {
                r.kind = event_kind::LOCKSTEP_MISS;
                r.expected_seq = *expected_seq;
                r.got_seq = got_seq.unwrap_or(0);
                r.has_got_seq = got_seq.is_some();
                r.text = reason.clone();
            }
            Event::ParameterChange(c) => {
                r.kind = event_kind::PARAMETER_CHANGE;
                r.requested_tick = c.requested_tick;
                r.applied_tick = c.applied_tick.unwrap_or(0);
                r.applied = c.applied_tick.is_some();
                r.source = c.source.clone();
                r.interlock = c.interlock.clone();
                r.paths = c.fields.iter().map(|f| f.path.clone()).collect();
                r.old_values = c.fields.iter().map(|f| f.old).collect();
                r.new_values = c.fields.iter().map(|f| f.new).collect();
                r.text = c.refused.clone().unwrap_or_default();
            }
            Event::Message { text, .. } => {
                r.kind = event_kind::MESSAGE;
                r.text = text.clone();
            }
        }
        r
    }

    pub(crate) fn from_record(r: EventRecord) -> Result<Event, DecodeError> {
        let tick = r.tick;
        Ok(match r.kind {
            event_kind::PHASE_TRANSITION => Event::PhaseTransition {
                tick,
                leg: match r.leg {
                    0 => Leg::Left,
                    1 => Leg::Right,
                    v => return Err(out_of_range("leg", v)),
                },
                from: Phase::from_code(r.from_phase)
                    .ok_or_else(|| out_of_range("from_phase", r.from_phase))?,
                to: Phase::from_code(r.to_phase)
                    .ok_or_else(|| out_of_range("to_phase", r.to_phase))?,
            },
            event_kind::FAULT => Event::Fault {
                tick,
                faults: FaultFlags(r.faults),
            },
            event_kind::LOCKSTEP_MISS => Event::LockstepMiss {
                tick,
                expected_seq: r.expected_seq,
                got_seq: r.has_got_seq.then_some(r.got_seq),
                reason: r.text,
            },
            event_kind::PARAMETER_CHANGE => {
                let n = r.paths.len();
                if r.old_values.len() != n || r.new_values.len() != n {
                    return Err(DecodeError::ArrayLength {
                        field: "new_values",
                        expected: n,
                        got: r.new_values.len().min(r.old_values.len()),
                    });
                }
                Event::ParameterChange(ParameterChange {
                    requested_tick: r.requested_tick,
                    applied_tick: r.applied.then_some(r.applied_tick),
                    source: r.source,
                    interlock: r.interlock,
                    fields: r
                        .paths
                        .into_iter()
                        .zip(r.old_values.iter().zip(&r.new_values))
                        .map(|(path, (&old, &new))| ChangedField { path, old, new })
                        .collect(),
                    refused: (!r.applied).then_some(r.text),
                })
            }
            event_kind::MESSAGE => Event::Message { tick, text: r.text },
            v => return Err(out_of_range("kind", v)),
        })
    }
}

fn out_of_range(field: &'static str, value: u8) -> DecodeError {
    DecodeError::OutOfRange {
        field,
        value: u64::from(value),
    }
}

/// Names of the faults in a set, comma separated (`none` for the empty set; bits that name no
/// fault are shown as hex so nothing is hidden).
pub fn fault_names(f: FaultFlags) -> String {
    let known: u32 = Fault::ALL.iter().map(|f| f.bit()).fold(0, |a, b| a | b);
    let mut names: Vec<String> = f.iter().map(|x| x.name().to_string()).collect();
    if f.0 & !known != 0 {
        names.push(format!("unknown bits {:#x}", f.0 & !known));
    }
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// The events one torque frame adds to the previous one: a [`Event::PhaseTransition`] for each
/// leg whose phase changed and one [`Event::Fault`] for the fault bits newly set. Every producer
/// (simulator, replay, firmware log converter) and the review derive events with this function,
/// so they agree. With no previous frame, faults already set count as new and no transition is
/// reported (the run starts in the first frame's phase). A phase code that names no phase
/// yields a [`Event::Message`] saying so instead of a transition.
///
/// Allocates only when there is an event to report.
pub fn derive_events(prev: Option<&TorqueFrame>, cur: &TorqueFrame) -> impl Iterator<Item = Event> {
    let mut out = Vec::new();
    if let Some(p) = prev {
        for leg in Leg::ALL {
            let (a, b) = (p.phase[leg as usize], cur.phase[leg as usize]);
            if a == b {
                continue;
            }
            match (Phase::from_code(a), Phase::from_code(b)) {
                (Some(from), Some(to)) => out.push(Event::PhaseTransition {
                    tick: cur.tick,
                    leg,
                    from,
                    to,
                }),
                _ => out.push(Event::Message {
                    tick: cur.tick,
                    text: format!(
                        "{} leg: phase code {a} -> {b}, which names no phase",
                        leg.name()
                    ),
                }),
            }
        }
    }
    let new = cur.faults & !prev.map_or(0, |p| p.faults);
    if new != 0 {
        out.push(Event::Fault {
            tick: cur.tick,
            faults: FaultFlags(new),
        });
    }
    out.into_iter()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(tick: u64, phase: [Phase; 2], faults: u32) -> TorqueFrame {
        TorqueFrame {
            seq: tick,
            tick,
            phase: [phase[0].code(), phase[1].code()],
            faults,
            ..TorqueFrame::default()
        }
    }

    #[test]
    fn transitions_and_fault_onsets_are_derived_once() {
        let a = frame(10, [Phase::P1, Phase::P2], 0);
        let b = frame(11, [Phase::P2, Phase::P2], Fault::TorqueLimited.bit());
        let c = frame(12, [Phase::P2, Phase::P2], Fault::TorqueLimited.bit());
        let ev: Vec<Event> = derive_events(Some(&a), &b).collect();
        assert_eq!(
            ev,
            vec![
                Event::PhaseTransition {
                    tick: 11,
                    leg: Leg::Left,
                    from: Phase::P1,
                    to: Phase::P2
                },
                Event::Fault {
                    tick: 11,
                    faults: FaultFlags(Fault::TorqueLimited.bit())
                }
            ]
        );
        assert_eq!(derive_events(Some(&b), &c).count(), 0);
        // The first frame: its faults are new, its phase is no transition.
        assert_eq!(derive_events(None, &b).count(), 1);
        assert_eq!(derive_events(None, &a).count(), 0);
    }

    #[test]
    fn an_unknown_phase_code_is_reported_not_dropped() {
        let a = frame(1, [Phase::P1, Phase::P1], 0);
        let mut b = a;
        b.phase[1] = 5;
        let ev: Vec<Event> = derive_events(Some(&a), &b).collect();
        assert!(matches!(&ev[..], [Event::Message { text, .. }] if text.contains("code 1 -> 5")));
    }

    #[test]
    fn records_round_trip() {
        for e in [
            Event::PhaseTransition {
                tick: 5,
                leg: Leg::Right,
                from: Phase::Swing,
                to: Phase::Landing,
            },
            Event::Fault {
                tick: 6,
                faults: FaultFlags(0x8000_0801),
            },
            Event::LockstepMiss {
                tick: 7,
                expected_seq: 7,
                got_seq: None,
                reason: "timeout".into(),
            },
            Event::LockstepMiss {
                tick: 8,
                expected_seq: 8,
                got_seq: Some(0),
                reason: "old frame".into(),
            },
            Event::Message {
                tick: 9,
                text: "hello ✓".into(),
            },
            Event::ParameterChange(ParameterChange {
                requested_tick: 10,
                applied_tick: Some(11),
                source: "script".into(),
                interlock: "safe-phase".into(),
                fields: vec![
                    ChangedField {
                        path: "walk.hip_assist".into(),
                        old: 8.0,
                        new: 12.5,
                    },
                    ChangedField {
                        path: "debounce.ticks".into(),
                        old: 5.0,
                        new: 7.0,
                    },
                ],
                refused: None,
            }),
            Event::ParameterChange(ParameterChange {
                requested_tick: 12,
                applied_tick: None,
                source: "link".into(),
                interlock: "any".into(),
                fields: vec![ChangedField {
                    path: "safety.torque_limit[0]".into(),
                    old: 40.0,
                    new: 60.0,
                }],
                refused: Some("fixed at run time".into()),
            }),
        ] {
            assert_eq!(Event::from_record(e.to_record()), Ok(e.clone()));
        }
        assert_eq!(
            fault_names(FaultFlags(Fault::SeqGap.bit() | 1 << 30)),
            "seq_gap, unknown bits 0x40000000"
        );
    }
}
