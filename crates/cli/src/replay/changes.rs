//! What another profile changed, tick by tick against the replay with the logged profile: per
//! joint the RMS and peak torque difference, per leg the phase transitions added, lost or
//! moved by more than the debounce time, and the faults that appeared or disappeared.

use exo_frames::{Fault, FaultFlags, JOINTS, Joint, Leg, Phase, TorqueFrame};
use exo_log::Event;
use serde::Serialize;

/// A transition of the same phases at most this far away is the same transition, moved (a
/// quarter of a walking cycle of about 1.1 s, so a moved transition is never paired with the
/// next cycle's).
pub const MATCH_WINDOW_TICKS: u64 = 250;

/// One joint's torque difference (new − logged profile).
#[derive(Clone, Debug, Serialize)]
pub struct JointChange {
    /// `left_hip`, …
    pub joint: &'static str,
    /// RMS of the difference over the run, N m.
    pub rms_nm: f64,
    /// Largest absolute difference, N m (signed: new − logged).
    pub peak_nm: f64,
    /// Tick of the peak.
    pub peak_tick: u64,
}

/// A phase transition of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Transition {
    /// Tick of the run at which the new phase shows.
    pub tick: u64,
    /// Phase left.
    pub from: &'static str,
    /// Phase entered.
    pub to: &'static str,
}

/// A transition at another tick.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Moved {
    /// The transition with the logged profile.
    pub was: Transition,
    /// Its tick with the new profile.
    pub now_tick: u64,
}

/// One leg's phase transitions that changed.
#[derive(Clone, Debug, Serialize)]
pub struct LegChange {
    /// `left`, `right`.
    pub leg: &'static str,
    /// Transitions with the logged profile.
    pub transitions: usize,
    /// Only with the new profile.
    pub added: Vec<Transition>,
    /// Only with the logged profile.
    pub lost: Vec<Transition>,
    /// In both, more than the debounce time apart.
    pub moved: Vec<Moved>,
}

/// One fault whose occurrence changed.
#[derive(Clone, Debug, Serialize)]
pub struct FaultChange {
    /// The fault's name.
    pub fault: &'static str,
    /// `added` (only with the new profile), `lost` (only with the logged one), or `changed`.
    pub change: &'static str,
    /// Ticks it is set, logged profile.
    pub ticks_before: u64,
    /// Ticks it is set, new profile.
    pub ticks_after: u64,
    /// Its onsets with the new profile that the logged profile does not have (ticks).
    pub onsets_added: Vec<u64>,
    /// Its onsets with the logged profile that the new one does not have (ticks).
    pub onsets_lost: Vec<u64>,
}

/// Everything that changed.
#[derive(Clone, Debug, Serialize)]
pub struct Changes {
    /// Ticks compared.
    pub ticks: u64,
    /// The debounce time of the new profile (`debounce.ticks`): transitions that moved less
    /// are the same.
    pub debounce_ticks: u64,
    /// Per joint.
    pub joints: Vec<JointChange>,
    /// Per leg.
    pub legs: Vec<LegChange>,
    /// Per fault that changed.
    pub faults: Vec<FaultChange>,
}

/// The events of a run's per-tick torque frames, with the run's tick (the frames' own `tick`
/// is the controller's step count, which runs ahead of the run's tick after a duplicated frame).
fn events(ticks: &[TorqueFrame]) -> Vec<Event> {
    let mut out = Vec::new();
    let mut prev: Option<&TorqueFrame> = None;
    for (k, f) in ticks.iter().enumerate() {
        let mut g = *f;
        g.tick = k as u64;
        out.extend(exo_log::derive_events(prev, &g));
        prev = Some(f);
    }
    out
}

fn transitions(events: &[Event], leg: Leg) -> Vec<Transition> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::PhaseTransition {
                tick,
                leg: l,
                from,
                to,
            } if *l == leg => Some(Transition {
                tick: *tick,
                from: Phase::name(*from),
                to: Phase::name(*to),
            }),
            _ => None,
        })
        .collect()
}

fn onsets(events: &[Event], fault: Fault) -> Vec<u64> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Fault { tick, faults } if faults.contains(fault) => Some(*tick),
            _ => None,
        })
        .collect()
}

/// Pairs each transition of `a` with the nearest unpaired one of `b` of the same phases within
/// [`MATCH_WINDOW_TICKS`]; returns `(lost, added, moved)`.
fn pair(a: &[Transition], b: &[Transition], debounce: u64) -> LegDiff {
    let mut used = vec![false; b.len()];
    let (mut lost, mut moved) = (Vec::new(), Vec::new());
    for t in a {
        let best = b
            .iter()
            .enumerate()
            .filter(|(i, u)| !used[*i] && u.from == t.from && u.to == t.to)
            .map(|(i, u)| (i, u.tick.abs_diff(t.tick)))
            .filter(|(_, d)| *d <= MATCH_WINDOW_TICKS)
            .min_by_key(|(_, d)| *d);
        match best {
            Some((i, d)) => {
                used[i] = true;
                if d > debounce {
                    moved.push(Moved {
                        was: *t,
                        now_tick: b[i].tick,
                    });
                }
            }
            None => lost.push(*t),
        }
    }
    let added = b
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(t, _)| *t)
        .collect();
    (lost, added, moved)
}

type LegDiff = (Vec<Transition>, Vec<Transition>, Vec<Moved>);

/// Onsets of `a` with none of `b` within `debounce` ticks.
fn unmatched(a: &[u64], b: &[u64], debounce: u64) -> Vec<u64> {
    a.iter()
        .copied()
        .filter(|t| !b.iter().any(|u| u.abs_diff(*t) <= debounce))
        .collect()
}

/// What changed from `before` (the logged profile) to `after`, tick by tick.
pub fn compare(before: &[TorqueFrame], after: &[TorqueFrame], debounce: u64) -> Changes {
    let n = before.len().min(after.len());
    let (before, after) = (&before[..n], &after[..n]);
    let joints = Joint::ALL
        .iter()
        .map(|&j| {
            let (mut sum, mut peak, mut peak_tick) = (0.0f64, 0.0f64, 0u64);
            for (k, (a, b)) in before.iter().zip(after).enumerate() {
                let d = f64::from(b.torque[j as usize]) - f64::from(a.torque[j as usize]);
                sum += d * d;
                if d.abs() > peak.abs() {
                    (peak, peak_tick) = (d, k as u64);
                }
            }
            JointChange {
                joint: j.name(),
                rms_nm: if n > 0 { (sum / n as f64).sqrt() } else { 0.0 },
                peak_nm: peak,
                peak_tick,
            }
        })
        .collect::<Vec<_>>();
    debug_assert_eq!(joints.len(), JOINTS);
    let (ea, eb) = (events(before), events(after));
    let legs = Leg::ALL
        .iter()
        .map(|&leg| {
            let (ta, tb) = (transitions(&ea, leg), transitions(&eb, leg));
            let (lost, added, moved) = pair(&ta, &tb, debounce);
            LegChange {
                leg: leg.name(),
                transitions: ta.len(),
                added,
                lost,
                moved,
            }
        })
        .collect();
    let faults = Fault::ALL
        .iter()
        .filter_map(|&f| {
            let set = |r: &[TorqueFrame]| {
                r.iter()
                    .filter(|t| FaultFlags(t.faults).contains(f))
                    .count() as u64
            };
            let (ticks_before, ticks_after) = (set(before), set(after));
            let (oa, ob) = (onsets(&ea, f), onsets(&eb, f));
            let onsets_added = unmatched(&ob, &oa, debounce);
            let onsets_lost = unmatched(&oa, &ob, debounce);
            let change = match (ticks_before, ticks_after) {
                (0, 0) => return None,
                (0, _) => "added",
                (_, 0) => "lost",
                (a, b) if a != b || !onsets_added.is_empty() || !onsets_lost.is_empty() => {
                    "changed"
                }
                _ => return None,
            };
            Some(FaultChange {
                fault: f.name(),
                change,
                ticks_before,
                ticks_after,
                onsets_added,
                onsets_lost,
            })
        })
        .collect();
    Changes {
        ticks: n as u64,
        debounce_ticks: debounce,
        joints,
        legs,
        faults,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        phases: &[(u64, Phase)],
        len: u64,
        torque: f32,
        fault_at: Option<u64>,
    ) -> Vec<TorqueFrame> {
        (0..len)
            .map(|k| {
                let p = phases
                    .iter()
                    .rev()
                    .find(|(t, _)| *t <= k)
                    .map_or(Phase::P1, |x| x.1);
                TorqueFrame {
                    tick: k + 1,
                    torque: [torque, 0.0, 0.0, 0.0],
                    phase: [p.code(), Phase::P1.code()],
                    faults: if fault_at == Some(k) {
                        Fault::TorqueLimited.bit()
                    } else {
                        0
                    },
                    ..TorqueFrame::default()
                }
            })
            .collect()
    }

    #[test]
    fn transitions_are_kept_moved_added_or_lost_and_torques_differ_by_the_change() {
        let a = run(&[(100, Phase::P2), (400, Phase::P3)], 1000, 2.0, None);
        // P2 three ticks later (within a debounce of 5), P3 40 ticks later, P4 new.
        let b = run(
            &[(103, Phase::P2), (440, Phase::P3), (800, Phase::P4)],
            1000,
            5.0,
            Some(700),
        );
        let c = compare(&a, &b, 5);
        assert_eq!(c.joints[0].peak_nm, 3.0);
        assert!((c.joints[0].rms_nm - 3.0).abs() < 1e-12);
        assert_eq!(c.joints[1].peak_nm, 0.0);
        let left = &c.legs[0];
        assert_eq!(left.transitions, 2);
        assert_eq!(left.moved.len(), 1);
        assert_eq!((left.moved[0].was.tick, left.moved[0].now_tick), (400, 440));
        assert_eq!(left.added.len(), 1);
        assert_eq!(left.added[0].tick, 800);
        assert!(left.lost.is_empty());
        assert!(c.legs[1].added.is_empty() && c.legs[1].moved.is_empty());
        assert_eq!(c.faults.len(), 1);
        assert_eq!(c.faults[0].change, "added");
        assert_eq!(c.faults[0].onsets_added, [700]);
        // The reverse: what was added is lost.
        let r = compare(&b, &a, 5);
        assert_eq!(r.legs[0].lost.len(), 1);
        assert_eq!(r.faults[0].change, "lost");
    }
}
