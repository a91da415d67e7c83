//! Reading design inputs from exo MCAP logs (through exo-log's reader, the one log format):
//! the identification trajectory of one joint, and the sensor series of a calibration trial.
//!
//! Gaps are errors here, not "tolerated": an identification or a calibration computed across
//! a lost stretch of data would be silently wrong. A log cut short at its end is fine (the
//! readable part is used, and the note says so).

use crate::calibrate::SensorSeries;
use crate::error::{DesignError, Result};
use crate::identify::Trajectory;
use exo_frames::{Joint, TorqueFrame};
use std::collections::HashMap;
use std::path::Path;

/// A log's readable contents, or a design error naming the file.
fn read(path: &Path) -> Result<exo_log::LogContents> {
    exo_log::read(path).map_err(|e| DesignError::Data {
        origin: path.display().to_string(),
        message: e.to_string(),
    })
}

/// True if the file starts with the MCAP magic bytes (so the CLI can accept both a CSV and a
/// log for the same argument).
pub fn is_mcap(path: &Path) -> bool {
    use std::io::Read as _;
    let mut magic = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .map(|()| magic.starts_with(b"\x89MCAP"))
        .unwrap_or(false)
}

/// Parses a joint name as written in logs and CSV headers (`right_knee`, …).
pub fn parse_joint(name: &str) -> Result<Joint> {
    Joint::ALL
        .into_iter()
        .find(|j| j.name() == name)
        .ok_or_else(|| {
            DesignError::Parameter(format!(
                "unknown joint `{name}` (one of: {})",
                Joint::ALL.map(Joint::name).join(", ")
            ))
        })
}

/// The identification trajectory of `joint` (Lee & Sankai 2005 eq (1)–(8)): the joint's angle
/// from its gravity-neutral position, and the torque the actuator applied over each tick.
///
/// - **Angle**: θ of eq (1) is measured from the hanging position. A hip's is its sensor
///   angle; a knee's is its sensor angle less the same leg's hip angle (with the trunk
///   upright the shank hangs when the two are equal; seated with the hip at π/2 it is the knee
///   angle from hanging), the gravity reference exo-control's impedance compensation uses.
/// - **Torque** τ_a: what the actuator applied. Lee & Sankai drive the actuator with an
///   excitation of their own and measure τ_a from the motor current; in a simulator log that is
///   `/truth.applied_torque` (the bench drive of `exo sim knee-swing-identify` applies it while
///   the controller, in standby, commands nothing); a log without truth (hardware) has only the
///   commanded torque of `/torque`, which is then used.
///
/// A log whose actuator torque is zero throughout (no excitation) is an error, never a fit of
/// zeros.
pub fn trajectory_from_log(path: &Path, joint: Joint) -> Result<(Trajectory, Option<String>)> {
    let contents = read(path)?;
    let origin = path.display().to_string();
    let err = |message: String| DesignError::Data {
        origin: origin.clone(),
        message,
    };
    let from_truth = !contents.truths.is_empty();
    if contents.sensors.is_empty() || (contents.torques.is_empty() && !from_truth) {
        return Err(err(format!(
            "the log has {} sensor, {} torque and {} truth frames; identification needs the \
             sensor frames and the actuator torque (truth or torque frames)",
            contents.sensors.len(),
            contents.torques.len(),
            contents.truths.len()
        )));
    }
    let applied: HashMap<u64, f32> = if from_truth {
        contents
            .truths
            .iter()
            .map(|t| (t.seq, t.applied_torque[joint as usize]))
            .collect()
    } else {
        let by_seq: HashMap<u64, &TorqueFrame> =
            contents.torques.iter().map(|t| (t.seq, t)).collect();
        by_seq
            .iter()
            .map(|(k, t)| (*k, t.torque[joint as usize]))
            .collect()
    };
    let source = if from_truth {
        "/truth.applied_torque"
    } else {
        "/torque.torque"
    };
    let j = joint as usize;
    let hip = joint.leg().hip() as usize;
    let (mut angle, mut tau) = (Vec::new(), Vec::new());
    let mut last_tick = None;
    for s in &contents.sensors {
        let Some(u) = applied.get(&s.seq).copied() else {
            return Err(err(format!(
                "sensor frame seq {} (tick {}) has no actuator torque in {source}",
                s.seq, s.tick
            )));
        };
        if let Some(prev) = last_tick
            && s.tick != prev + 1
        {
            return Err(err(format!(
                "sensor tick {} follows tick {prev}: frames are missing",
                s.tick
            )));
        }
        last_tick = Some(s.tick);
        let theta = if joint.is_hip() {
            f64::from(s.angle[j])
        } else {
            f64::from(s.angle[j]) - f64::from(s.angle[hip])
        };
        let u = f64::from(u);
        if !(theta.is_finite() && u.is_finite()) {
            return Err(err(format!("tick {}: non-finite angle or torque", s.tick)));
        }
        angle.push(theta);
        tau.push(u);
    }
    let peak = tau.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if peak < MIN_EXCITATION {
        return Err(err(format!(
            "no excitation: the actuator torque of {} ({source}) never exceeds {MIN_EXCITATION} N m \
             in magnitude (peak {peak:.3} N m), so nothing drove the joint; excite it as Lee & \
             Sankai 2005 §2.2 do (`exo sim knee-swing-identify`: the exoskeleton detached from \
             the leg, the actuator driven in sinusoids at 0.33, 0.67 and 1.33 Hz)",
            joint.name()
        )));
    }
    // Torque frame k is held over tick k, [t_k, t_k+1); the torque acting around the sample
    // instant t_k is the mean of the two held values on either side of it. Without this the
    // torque leads the angle by half a tick and the inertia comes out ~1 % high at 1.33 Hz
    // (crates/design/tests/identify.rs measures both).
    let held = tau.clone();
    for k in 1..tau.len() {
        tau[k] = 0.5 * (held[k - 1] + held[k]);
    }
    Ok((
        Trajectory {
            origin,
            dt: f64::from(exo_control::DT),
            angle,
            torque: tau,
        },
        contents.truncated,
    ))
}

/// Smallest peak actuator torque that counts as an excitation, N m (well above the torque
/// sensor's noise, well below the ≈ 3–10 N m of Lee & Sankai's drive).
pub const MIN_EXCITATION: f64 = 0.05;

/// A calibration trial read from a log.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedTrial {
    /// The sensor signals.
    pub series: SensorSeries,
    /// The task most sensor frames name (`None` if standby or unknown codes dominate).
    pub task: Option<exo_frames::Task>,
    /// What could not be read, if the log is truncated or damaged.
    pub truncated: Option<String>,
}

/// The sensor series of a calibration trial. The log's run metadata must not say the trial
/// was assisted: Kawamoto & Sankai 2005 §4.1 calibrates on motion "without any power assist".
pub fn series_from_log(path: &Path) -> Result<LoggedTrial> {
    let contents = read(path)?;
    let origin = path.display().to_string();
    if contents.metadata.as_ref().is_some_and(|m| m.assist) {
        return Err(DesignError::Data {
            origin,
            message: "the log's run metadata says assist = true; calibrate from an unassisted \
                      trial (Kawamoto & Sankai 2005 §4.1)"
                .to_owned(),
        });
    }
    let series = SensorSeries::from_frames(&contents.sensors, &origin)?;
    let mut counts = [0usize; 256];
    for f in &contents.sensors {
        counts[usize::from(f.task)] += 1;
    }
    let task = (0..=255u8)
        .max_by_key(|c| counts[usize::from(*c)])
        .and_then(exo_frames::Task::from_code)
        .filter(|t| *t != exo_frames::Task::Standby);
    Ok(LoggedTrial {
        series,
        task,
        truncated: contents.truncated,
    })
}
