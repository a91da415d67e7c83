//! Shared inputs for the exo benchmarks (see `benches/`).
//!
//! [`task_cycle`] pre-generates one cycle of sensor frames for a task from
//! `exo_runtime::synthetic`, the one frame generator (the QEMU proof's, the tests'), so a
//! bench can cycle through it and every branch of the task's state machine runs at its
//! natural rate: FRF at heel and toe of both feet and hip/knee angles of a walking,
//! standing-up, stair or supported-walking cycle. The `seq` and `tick` fields are left 0: the
//! bench numbers frames.

use exo_control::frames::{SensorFrame, Task};
use exo_runtime::synthetic;

/// One cycle of frames for `task` (standby runs the walking cycle with the standby task).
pub fn task_cycle(task: Task) -> Vec<SensorFrame> {
    (0..synthetic::cycle_ticks(task))
        .map(|t| synthetic::cycle(task, t))
        .collect()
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
