//! The text form of a review and of a comparison (what `exo review` prints without `--json`).

use super::{Comparison, Delta, Review};
use exo_frames::Joint;
use std::fmt::{self, Display, Formatter};

/// Phase segments listed one by one per leg; the rest are summarised.
const MAX_LISTED_SEGMENTS: usize = 12;

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.prec$}"))
}

fn title(r: &Review) -> String {
    let scenario = r
        .scenario
        .as_deref()
        .filter(|s| !s.is_empty())
        .unwrap_or("unknown scenario");
    match (r.assist, r.seed) {
        (Some(a), Some(s)) => format!(
            "{scenario}, assist {}, seed {s}",
            if a { "on" } else { "off" }
        ),
        _ => scenario.to_string(),
    }
}

impl Display for Review {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            writeln!(f, "file: {file}")?;
        }
        writeln!(f, "run: {}", title(self))?;
        match (self.first_tick, self.last_tick) {
            (Some(a), Some(b)) => writeln!(
                f,
                "duration: {:.3} s, {} ticks ({a} .. {b})",
                self.duration_s, self.ticks
            )?,
            _ => writeln!(f, "duration: no frames")?,
        }
        let m = &self.messages;
        writeln!(
            f,
            "messages: sensor {}, torque {}, diagnostics {}, truth {}, events {}{}",
            m.sensor,
            m.torque,
            m.diagnostics,
            m.truth,
            m.events,
            // Only a run with transport faults has controller inputs apart from /sensor.
            if m.input > 0 {
                format!(", input {}", m.input)
            } else {
                String::new()
            }
        )?;
        if let Some(t) = &self.truncated {
            writeln!(f, "WARNING: incomplete log: {t}")?;
        }
        for g in &self.gaps {
            writeln!(f, "WARNING: {g}")?;
        }
        if self.faults.is_empty() {
            writeln!(f, "faults: none")?;
        } else {
            writeln!(f, "faults:")?;
            for (name, s) in &self.faults {
                writeln!(
                    f,
                    "  {name:<22} {:>7} ticks, {:>4} onsets, first at tick {}",
                    s.ticks, s.onsets, s.first_tick
                )?;
            }
        }
        writeln!(f, "lockstep misses: {}", self.lockstep_misses)?;
        for m in &self.lockstep_miss_list {
            let got = m
                .got_seq
                .map_or_else(|| "nothing".to_string(), |g| format!("seq {g}"));
            writeln!(
                f,
                "  tick {}: expected seq {}, got {got}: {}",
                m.tick, m.expected_seq, m.reason
            )?;
        }
        if !self.parameter_changes.is_empty() {
            writeln!(f, "parameter changes: {}", self.parameter_changes.len())?;
            for c in &self.parameter_changes {
                writeln!(f, "  {}", c.describe())?;
            }
        }
        writeln!(
            f,
            "phase timeline ({} transitions):",
            self.phase_transitions.len()
        )?;
        for (leg, segs) in &self.phase_timeline {
            let listed: Vec<String> = segs
                .iter()
                .take(MAX_LISTED_SEGMENTS)
                .map(|s| {
                    format!(
                        "{} @{:.3}s ({:.3}s)",
                        s.phase,
                        s.start_tick as f64 * 1e-3,
                        s.duration_s
                    )
                })
                .collect();
            let more = segs.len().saturating_sub(MAX_LISTED_SEGMENTS);
            write!(f, "  {leg:<5} {}", listed.join(" -> "))?;
            if more > 0 {
                write!(f, " -> ... ({more} more)")?;
            }
            writeln!(f)?;
        }
        writeln!(
            f,
            "metrics (steady state from tick {}):",
            self.steady_state_from_tick
                .map_or_else(|| "-".into(), |t| t.to_string())
        )?;
        write!(f, "  {:<40}", "")?;
        for j in Joint::ALL {
            write!(f, "{:>11}", j.name())?;
        }
        writeln!(f)?;
        let row =
            |f: &mut Formatter<'_>, label: &str, get: &dyn Fn(&str) -> Option<f64>, prec: usize| {
                write!(f, "  {label:<40}")?;
                for j in Joint::ALL {
                    write!(f, "{:>11}", opt(get(j.name()), prec))?;
                }
                writeln!(f)
            };
        row(
            f,
            "effort J_tm, eq (12) (N m)",
            &|j| self.effort_nm.get(j).copied(),
            3,
        )?;
        row(
            f,
            "RMS ang. velocity W_h, eq (23) (rad/s)",
            &|j| self.rms_angular_velocity.get(j).copied(),
            3,
        )?;
        row(
            f,
            "swing frequency f_c,ss (Hz)",
            &|j| self.swing_frequency_hz.get(j).copied().flatten(),
            3,
        )?;
        row(
            f,
            "swing amplitude A_c (rad)",
            &|j| self.swing_detail.get(j).map(|s| s.amplitude_rad),
            3,
        )?;
        if !self.activation_nm.is_empty() {
            writeln!(
                f,
                "activation level A per phase, eq (1) (mean |muscle torque|, N m):"
            )?;
            for e in &self.activation_nm {
                let joints: Vec<String> = e
                    .joints
                    .iter()
                    .map(|(j, v)| format!("{j} {v:.3}"))
                    .collect();
                writeln!(
                    f,
                    "  {:<5} {:<10} x{:<4} {:>7.3} s   {}",
                    e.leg,
                    e.phase,
                    e.occurrences,
                    e.mean_duration_s,
                    joints.join("   ")
                )?;
            }
        }
        for n in &self.notes {
            writeln!(f, "note: {n}")?;
        }
        Ok(())
    }
}

fn delta_row(f: &mut Formatter<'_>, label: &str, d: &Delta) -> fmt::Result {
    delta_row_prec(f, label, d, 3)
}

/// A row of counts: no decimals.
fn count_row(f: &mut Formatter<'_>, label: &str, a: u64, b: u64) -> fmt::Result {
    delta_row_prec(f, label, &Delta::new(Some(a as f64), Some(b as f64)), 0)
}

fn delta_row_prec(f: &mut Formatter<'_>, label: &str, d: &Delta, prec: usize) -> fmt::Result {
    writeln!(
        f,
        "  {label:<40}{:>12}{:>12}{:>12}{:>9}",
        opt(d.a, prec),
        opt(d.b, prec),
        opt(d.b_minus_a, prec),
        d.percent
            .map_or_else(|| "-".into(), |p| format!("{p:+.1}%"))
    )
}

impl Display for Comparison {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        writeln!(f, "A: {}", title(&self.a))?;
        writeln!(f, "B: {}", title(&self.b))?;
        for (name, r) in [("A", &self.a), ("B", &self.b)] {
            if let Some(t) = &r.truncated {
                writeln!(f, "WARNING: {name} is incomplete: {t}")?;
            }
        }
        for w in &self.warnings {
            writeln!(f, "WARNING: {w}")?;
        }
        writeln!(
            f,
            "  {:<40}{:>12}{:>12}{:>12}{:>9}",
            "", "A", "B", "B-A", "%"
        )?;
        let d = &self.differences;
        delta_row(
            f,
            "duration (s)",
            &Delta::new(Some(self.a.duration_s), Some(self.b.duration_s)),
        )?;
        count_row(f, "ticks", self.a.ticks, self.b.ticks)?;
        count_row(
            f,
            "lockstep misses",
            self.a.lockstep_misses,
            self.b.lockstep_misses,
        )?;
        count_row(
            f,
            "phase transitions",
            self.a.phase_transitions.len() as u64,
            self.b.phase_transitions.len() as u64,
        )?;
        for (k, v) in &d.fault_ticks {
            delta_row_prec(f, &format!("fault ticks {k}"), v, 0)?;
        }
        for (k, v) in &d.effort_nm {
            delta_row(f, &format!("effort J_tm {k} (N m)"), v)?;
        }
        for (k, v) in &d.rms_angular_velocity {
            delta_row(f, &format!("W_h {k} (rad/s)"), v)?;
        }
        for (k, v) in &d.swing_frequency_hz {
            delta_row(f, &format!("swing frequency {k} (Hz)"), v)?;
        }
        for a in &d.activation_nm {
            delta_row(
                f,
                &format!("A {} {} {} (N m)", a.leg, a.phase, a.joint),
                &a.delta,
            )?;
        }
        Ok(())
    }
}
