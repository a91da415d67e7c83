//! Shared inputs for the exo benchmarks (see `benches/`).
//!
//! [`task_cycle`] pre-generates one cycle of realistic sensor frames for a task, so a bench can
//! cycle through it and every branch of the task's state machine runs at its natural rate:
//! FRF at heel and toe of both feet and hip/knee angles of a walking, standing-up, stair or
//! supported-walking cycle. The `seq` and `tick` fields are left 0: the bench numbers frames.

use exo_control::frames::{JOINTS, SensorFrame, Task};
use exo_control::gait::GaitTable;

/// Foot load (heel, toe) at cycle fraction `phase` of a stance-then-swing foot pattern: stance
/// is the first `stance` of the cycle; the heel loads first, the toe last.
fn foot(phase: f32, stance: f32, heel_peak: f32, toe_peak: f32) -> (f32, f32) {
    let s = phase / stance;
    if s >= 1.0 {
        return (0.0, 0.0);
    }
    let ramp = |x: f32, a: f32, b: f32| ((x - a) / (b - a)).clamp(0.0, 1.0);
    let heel = heel_peak * ramp(s, 0.0, 0.08) * (1.0 - ramp(s, 0.5, 0.7));
    let toe = toe_peak * ramp(s, 0.15, 0.55) * (1.0 - ramp(s, 0.85, 1.0));
    (heel, toe)
}

fn frame(task: Task, angle: [f32; JOINTS], heel: [f32; 2], toe: [f32; 2]) -> SensorFrame {
    SensorFrame {
        angle,
        frf_heel: heel,
        frf_toe: toe,
        task: task.code(),
        ..SensorFrame::default()
    }
}

/// Level walking, stride `ticks` long: gait-table angles, 60 % stance, the legs half a
/// cycle apart. Heel peaks above 180 N and toe above 640 N (HAL-3 thresholds), and both
/// fall below 50 N in swing (HAL-5 toe-off).
pub fn walking(task: Task, ticks: usize) -> Vec<SensorFrame> {
    let g = GaitTable::default();
    (0..ticks)
        .map(|k| {
            let p = k as f32 / ticks as f32;
            let q = (p + 0.5) % 1.0;
            let (l, r) = (g.at_cycle(p, 1.0), g.at_cycle(q, 1.0));
            let (lh, lt) = foot(p, 0.6, 550.0, 720.0);
            let (rh, rt) = foot(q, 0.6, 550.0, 720.0);
            frame(
                task,
                [l.angle[0], l.angle[1], r.angle[0], r.angle[1]],
                [lh, rh],
                [lt, rt],
            )
        })
        .collect()
}

/// Sitting → standing (2 s) → standing (0.5 s) → sitting down again under `Standby` (1.5 s),
/// so the HAL-3 stand-up sequence restarts every cycle.
pub fn stand_up() -> Vec<SensorFrame> {
    let mut out = Vec::new();
    let sit = (1.5f32, 1.5f32);
    for k in 0..2000 {
        let s = k as f32 / 2000.0;
        // The trunk leans first (hip flexes a little more), then hip and knee extend.
        let rise = ((s - 0.35) / 0.6).clamp(0.0, 1.0);
        let hip = sit.0 + 0.2 * (s / 0.35).min(1.0) * (1.0 - rise) - (sit.0 + 0.2) * rise;
        let knee = sit.1 * (1.0 - rise);
        let heel = 20.0 + 430.0 * (s / 0.45).min(1.0) - 130.0 * rise;
        out.push(frame(
            Task::StandUp,
            [hip.max(0.0), knee, hip.max(0.0), knee],
            [heel; 2],
            [60.0; 2],
        ));
    }
    out.extend(std::iter::repeat_n(
        frame(Task::StandUp, [0.0; JOINTS], [320.0; 2], [100.0; 2]),
        500,
    ));
    for k in 0..1500 {
        let s = k as f32 / 1500.0;
        let angle = [1.5 * s, 1.5 * s, 1.5 * s, 1.5 * s];
        out.push(frame(
            Task::Standby,
            angle,
            [320.0 - 300.0 * s; 2],
            [60.0; 2],
        ));
    }
    out
}

/// Stair climbing, 2.4 s per stride: each foot stands 55 % of the cycle on its stair (toe
/// 400 N), then lifts with the hip flexing past 0.9 rad and lands on the next stair.
pub fn stairs() -> Vec<SensorFrame> {
    let ticks = 2400;
    (0..ticks)
        .map(|k| {
            let p = k as f32 / ticks as f32;
            let q = (p + 0.5) % 1.0;
            let leg = |x: f32| {
                let (hip, knee) = if x < 0.55 {
                    let s = x / 0.55;
                    (1.0 - 0.9 * s, 1.3 - 1.2 * s)
                } else {
                    let s = (x - 0.55) / 0.45;
                    let lift = (std::f32::consts::PI * s).sin();
                    (0.1 + 0.9 * s.min(1.0) + 0.05 * lift, 0.1 + 1.2 * lift)
                };
                let (heel, toe) = if x < 0.55 { (120.0, 400.0) } else { (0.0, 0.0) };
                (hip, knee, heel, toe)
            };
            let (lh, lk, lheel, ltoe) = leg(p);
            let (rh, rk, rheel, rtoe) = leg(q);
            frame(Task::Stairs, [lh, lk, rh, rk], [lheel, rheel], [ltoe, rtoe])
        })
        .collect()
}

/// One cycle of frames for `task` (walking support uses the slower 2.5 s stride of seed 001
/// Fig. 10–11, so the 0.9 s swing fits).
pub fn task_cycle(task: Task) -> Vec<SensorFrame> {
    match task {
        Task::Walk | Task::Standby => walking(task, 1200),
        Task::WalkSupport => walking(task, 2500),
        Task::StandUp => stand_up(),
        Task::Stairs => stairs(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exo_control::frames::Phase;
    use exo_control::{Config, Controller};
    use std::collections::BTreeSet;

    /// The phases each leg visits over three cycles, and the faults raised.
    fn visited(task: Task) -> (BTreeSet<u8>, BTreeSet<u8>, u32) {
        let frames = task_cycle(task);
        let mut c = Controller::new(&Config::default()).expect("valid");
        let (mut left, mut right, mut faults) = (BTreeSet::new(), BTreeSet::new(), 0);
        for (k, f) in frames.iter().cycle().take(3 * frames.len()).enumerate() {
            let seq = k as u64 + 1;
            let out = c.step(&SensorFrame { seq, ..*f });
            left.insert(out.phase[0]);
            right.insert(out.phase[1]);
            faults |= out.faults;
        }
        (left, right, faults)
    }

    fn codes(phases: &[Phase]) -> BTreeSet<u8> {
        phases.iter().map(|p| p.code()).collect()
    }

    #[test]
    fn every_cycle_runs_its_whole_state_machine() {
        let hal3 = codes(&[Phase::Idle, Phase::P1, Phase::P2]);
        let (l, r, _) = visited(Task::Walk);
        assert!(hal3.is_subset(&l) && hal3.is_subset(&r), "{l:?} {r:?}");
        let (l, _, _) = visited(Task::StandUp);
        assert!(
            codes(&[Phase::P1, Phase::P2, Phase::P3, Phase::P4]).is_subset(&l),
            "{l:?}"
        );
        let (l, r, _) = visited(Task::Stairs);
        let stairs = codes(&[Phase::P1, Phase::P2, Phase::P3]);
        assert!(stairs.is_subset(&l) && stairs.is_subset(&r), "{l:?} {r:?}");
        let support = codes(&[
            Phase::Standing,
            Phase::Swing,
            Phase::Landing,
            Phase::Support,
        ]);
        let (l, r, _) = visited(Task::WalkSupport);
        assert!(
            support.is_subset(&l) && support.is_subset(&r),
            "{l:?} {r:?}"
        );
    }
}
