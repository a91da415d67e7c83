//! Two runs side by side (assisted vs unassisted, or inertia compensation vs baseline): both
//! reviews and, for every metric both have, the difference b − a and its percentage of a.

use super::Review;
use std::collections::{BTreeMap, BTreeSet};

/// One metric in both runs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Delta {
    /// Value in run a.
    pub a: Option<f64>,
    /// Value in run b.
    pub b: Option<f64>,
    /// b − a, where both exist.
    pub b_minus_a: Option<f64>,
    /// 100 × (b − a) / |a|, where both exist and a ≠ 0.
    pub percent: Option<f64>,
}

impl Delta {
    /// The difference of two optional values.
    pub fn new(a: Option<f64>, b: Option<f64>) -> Delta {
        let d = a.zip(b).map(|(a, b)| b - a);
        Delta {
            a,
            b,
            b_minus_a: d,
            percent: d
                .zip(a)
                .and_then(|(d, a)| (a != 0.0).then(|| 100.0 * d / a.abs())),
        }
    }
}

/// One activation level (leg, phase, joint) in both runs.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ActivationDelta {
    /// Leg.
    pub leg: String,
    /// Phase.
    pub phase: String,
    /// Joint.
    pub joint: String,
    /// The levels.
    #[serde(flatten)]
    pub delta: Delta,
}

/// The differences between two reviews.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Differences {
    /// Ticks, b − a.
    pub ticks: i64,
    /// Lockstep misses, b − a.
    pub lockstep_misses: i64,
    /// Ticks with any fault of each name.
    pub fault_ticks: BTreeMap<String, Delta>,
    /// Wearer effort per joint.
    pub effort_nm: BTreeMap<String, Delta>,
    /// Steady-state Ω_h per joint.
    pub rms_angular_velocity: BTreeMap<String, Delta>,
    /// Steady-state swing frequency per joint.
    pub swing_frequency_hz: BTreeMap<String, Delta>,
    /// Activation levels.
    pub activation_nm: Vec<ActivationDelta>,
}

/// Both reviews and their differences.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// First run.
    pub a: Review,
    /// Second run.
    pub b: Review,
    /// b relative to a.
    pub differences: Differences,
    /// What makes the comparison doubtful: runs of different scenarios, ticks missing from a log.
    pub warnings: Vec<String>,
}

/// Why two reviews may not be comparable.
fn warnings(a: &Review, b: &Review) -> Vec<String> {
    let mut w = Vec::new();
    let name = |r: &Review| r.scenario.clone().unwrap_or_else(|| "unknown".into());
    if a.scenario != b.scenario {
        w.push(format!(
            "the logs are of different scenarios (A: {}, B: {}); their differences compare \
             different motions",
            name(a),
            name(b)
        ));
    }
    for (which, r) in [("A", a), ("B", b)] {
        if !r.gaps.is_empty() {
            w.push(format!(
                "log {which} has {} gap(s), {:.3} s missing; its metrics cover what was read",
                r.gaps.len(),
                r.lost_s
            ));
        }
    }
    w
}

fn map_delta(a: &BTreeMap<String, f64>, b: &BTreeMap<String, f64>) -> BTreeMap<String, Delta> {
    let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.into_iter()
        .map(|k| (k.clone(), Delta::new(a.get(k).copied(), b.get(k).copied())))
        .collect()
}

/// Compares two reviews: `b` relative to `a`.
pub fn compare(a: &Review, b: &Review) -> Comparison {
    let flat = |m: &BTreeMap<String, Option<f64>>| -> BTreeMap<String, f64> {
        m.iter()
            .filter_map(|(k, v)| v.map(|v| (k.clone(), v)))
            .collect()
    };
    let fault_ticks = |r: &Review| -> BTreeMap<String, f64> {
        r.faults
            .iter()
            .map(|(k, v)| (k.clone(), v.ticks as f64))
            .collect()
    };
    let mut activation = Vec::new();
    let levels = |r: &Review| -> BTreeMap<(String, String, String), f64> {
        r.activation_nm
            .iter()
            .flat_map(|e| {
                e.joints
                    .iter()
                    .map(move |(j, v)| ((e.leg.clone(), e.phase.clone(), j.clone()), *v))
            })
            .collect()
    };
    let (la, lb) = (levels(a), levels(b));
    let keys: BTreeSet<&(String, String, String)> = la.keys().chain(lb.keys()).collect();
    for k in keys {
        activation.push(ActivationDelta {
            leg: k.0.clone(),
            phase: k.1.clone(),
            joint: k.2.clone(),
            delta: Delta::new(la.get(k).copied(), lb.get(k).copied()),
        });
    }
    Comparison {
        warnings: warnings(a, b),
        a: a.clone(),
        b: b.clone(),
        differences: Differences {
            ticks: b.ticks as i64 - a.ticks as i64,
            lockstep_misses: b.lockstep_misses as i64 - a.lockstep_misses as i64,
            fault_ticks: map_delta(&fault_ticks(a), &fault_ticks(b)),
            effort_nm: map_delta(&a.effort_nm, &b.effort_nm),
            rms_angular_velocity: map_delta(&a.rms_angular_velocity, &b.rms_angular_velocity),
            swing_frequency_hz: map_delta(
                &flat(&a.swing_frequency_hz),
                &flat(&b.swing_frequency_hz),
            ),
            activation_nm: activation,
        },
    }
}
