//! The replay script of the QEMU proof: its segments, what each must exercise, and the
//! standard script itself, generated deterministically from `exo_runtime::synthetic`.
//!
//! 45,300 ticks (45.3 s) of sensor frames that drive every state machine of the controller
//! through its transitions with the papers' thresholds (walking 640 / 180 N, standing up
//! 60 N / 350 N / 0.1 rad, stairs 160 N / 0.9 rad / 160 N, walking support α = β = 50 N and
//! T_wait = 5 s), hit the safety envelope (NaN and negative readings, an unknown task code, a
//! refused task switch, repeated and skipped sequence numbers), swing the knees in standby for
//! the joint-level compensation, and inject overruns and lost frames. Each segment lists what
//! the host run must show in it (phases per leg, faults), so the script is checked to exercise
//! what it claims.

use anyhow::{Context, Result};
use exo_frames::{Fault, IntoBytes, Leg, Phase, Task};
use exo_runtime::replay_script::{Injection, Plant, ReplayScript, ScriptBuilder};
use exo_runtime::synthetic::{Pose, gait, knee_swing, stairs, stand_up, walk_support};
use std::path::{Path, PathBuf};

/// What the host run must show within a segment.
#[derive(Clone, Debug, Default)]
pub struct Expect {
    /// The task that must be active for the phase checks.
    pub task: Option<Task>,
    /// Phases each leg must visit (while `task` is active).
    pub phases: Vec<(Leg, Vec<Phase>)>,
    /// The phases must be first entered in this order (both legs share them: standing up).
    pub ordered: bool,
    /// Faults that must be flagged at least once.
    pub faults: Vec<Fault>,
    /// The joint-level compensation must produce torque here (when the profile enables it).
    pub compensation: bool,
}

/// A named stretch of the script.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Name in reports.
    pub name: &'static str,
    /// First frame index.
    pub start: usize,
    /// One past the last frame index.
    pub end: usize,
    /// What it must exercise.
    pub expect: Expect,
}

/// The proof's script: the frames and injections, and the segments with their expectations.
#[derive(Clone, Debug)]
pub struct ProofScript {
    /// Frames and injections.
    pub script: ReplayScript,
    /// The segments, in order.
    pub segments: Vec<Segment>,
}

/// Where a script was written.
#[derive(Clone, Debug)]
pub struct ScriptFiles {
    /// Raw `SensorFrame` bytes.
    pub replay: PathBuf,
    /// The injection list (`exo_runtime::replay_script` byte format).
    pub injections: PathBuf,
}

impl ProofScript {
    /// Writes `script.bin` and `injections.bin` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<ScriptFiles> {
        std::fs::create_dir_all(dir)?;
        let replay = dir.join("script.bin");
        let injections = dir.join("injections.bin");
        write_if_changed(&replay, self.script.frames.as_slice().as_bytes())?;
        write_if_changed(&injections, &self.script.injection_bytes())?;
        Ok(ScriptFiles { replay, injections })
    }

    /// Frames in the script.
    pub fn len(&self) -> usize {
        self.script.frames.len()
    }

    /// Overrun injections.
    pub fn overruns(&self) -> usize {
        self.script.count(Injection::Overrun)
    }
}

/// Leaves an unchanged file alone, so cargo does not rebuild the image for nothing.
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<()> {
    if std::fs::read(path).ok().as_deref() == Some(bytes) {
        return Ok(());
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Accumulates the script's frames and its named segments.
#[derive(Debug, Default)]
struct Builder {
    frames: ScriptBuilder,
    segments: Vec<Segment>,
}

impl Builder {
    fn segment(
        &mut self,
        name: &'static str,
        len: usize,
        task: impl Fn(usize) -> u8,
        pose: impl Fn(usize) -> Pose,
        plants: &[(usize, Plant)],
        expect: Expect,
    ) {
        let r = self.frames.segment(len, task, pose, plants);
        self.segments.push(Segment {
            name,
            start: r.start,
            end: r.end,
            expect,
        });
    }
}

fn code(task: Task) -> impl Fn(usize) -> u8 {
    move |_| task.code()
}

/// The standard script of the QEMU proof.
pub fn standard() -> ProofScript {
    use Fault::*;
    use Phase::*;
    let mut b = Builder::default();
    let both = |ph: &[Phase]| vec![(Leg::Left, ph.to_vec()), (Leg::Right, ph.to_vec())];

    b.segment(
        "standby",
        500,
        code(Task::Standby),
        |_| Pose::standing(),
        &[],
        Expect::default(),
    );

    // Walking: 300 ms standing with the task selected, 200 ms blend into the gait, six 1 s
    // cycles, then a refused switch to standby mid-stride.
    b.segment(
        "walk",
        6500,
        |t| {
            if (3200..3230).contains(&t) {
                Task::Standby.code()
            } else {
                Task::Walk.code()
            }
        },
        |t| match t {
            0..300 => Pose::standing(),
            300..500 => Pose::lerp(&Pose::standing(), &gait(t - 300), (t - 300) as f32 / 200.0),
            _ => gait(t - 300),
        },
        &[(2750, Plant::NanFrf)],
        Expect {
            task: Some(Task::Walk),
            phases: both(&[P1, P2]),
            faults: vec![InvalidInput, TaskSwitchRejected],
            ..Expect::default()
        },
    );
    // Stop and stand: the phases time out to idle.
    b.segment(
        "walk_stop",
        2700,
        code(Task::Walk),
        |t| Pose::lerp(&gait(6200 + t), &Pose::standing(), t as f32 / 300.0),
        &[],
        Expect {
            task: Some(Task::Walk),
            phases: both(&[Idle]),
            ..Expect::default()
        },
    );
    b.segment(
        "sit_down",
        1800,
        code(Task::Standby),
        |t| Pose::lerp(&Pose::standing(), &Pose::seated(), t as f32 / 1500.0),
        &[],
        Expect::default(),
    );

    // Standing up: trunk forward (right heel above 60 N), weight on the feet (350 N), hips
    // extend below 0.1 rad; then stale and invalid input while standing.
    b.segment(
        "stand_up",
        3600,
        code(Task::StandUp),
        stand_up,
        &[
            (3200, Plant::RepeatSeq(4)),
            (3400, Plant::SeqGap(5)),
            (3550, Plant::NegativeFrf),
        ],
        Expect {
            task: Some(Task::StandUp),
            phases: both(&[P1, P2, P3, P4]),
            ordered: true,
            faults: vec![SeqRepeat, StaleInput, SeqGap, InvalidInput],
            ..Expect::default()
        },
    );

    // Stairs: six steps, then standing until the phases time out.
    b.segment(
        "stairs",
        7200,
        code(Task::Stairs),
        stairs,
        &[
            (4000, Plant::NanAngle),
            (5000, Plant::Lost(2)),
            (5800, Plant::Lost(6)),
            (6500, Plant::BadTask),
        ],
        Expect {
            task: Some(Task::Stairs),
            phases: both(&[P1, P2, P3]),
            faults: vec![InvalidInput, InvalidTask, StaleInput, SeqGap],
            ..Expect::default()
        },
    );
    b.segment(
        "stairs_stop",
        3300,
        code(Task::Stairs),
        |_| stairs(7199),
        &[],
        Expect {
            task: Some(Task::Stairs),
            phases: both(&[Idle]),
            ..Expect::default()
        },
    );
    // Intention-based walking support (Suzuki et al. 2007): four steps, then both feet down until T_wait
    // (5 s) returns both legs to standing.
    b.segment(
        "walk_support",
        9900,
        code(Task::WalkSupport),
        |t| match t {
            0..300 => Pose::lerp(&stairs(7199), &Pose::standing(), t as f32 / 300.0),
            _ => walk_support(t - 300),
        },
        &[],
        Expect {
            task: Some(Task::WalkSupport),
            phases: both(&[Standing, Swing, Landing, Support]),
            ..Expect::default()
        },
    );
    b.segment(
        "walk_support_stop",
        5600,
        code(Task::WalkSupport),
        |_| Pose::standing(),
        &[],
        Expect {
            task: Some(Task::WalkSupport),
            phases: both(&[Standing]),
            ..Expect::default()
        },
    );
    b.segment(
        "sit_again",
        1200,
        code(Task::Standby),
        |t| Pose::lerp(&Pose::standing(), &Pose::seated(), t as f32 / 1000.0),
        &[],
        Expect::default(),
    );

    // Seated knee swing in standby: the joint-level compensation; overruns injected.
    let swing_start = b.frames.len();
    b.segment(
        "knee_swing",
        3000,
        code(Task::Standby),
        knee_swing,
        &[],
        Expect {
            faults: vec![Overrun, OverrunSafe],
            compensation: true,
            ..Expect::default()
        },
    );
    // Five overruns in a row (the third forces zero torque), then a lone one.
    let at = (swing_start + 2000) as u32;
    b.frames.inject(
        Injection::Overrun,
        [at, at + 1, at + 2, at + 3, at + 4, at + 500],
    );
    ProofScript {
        script: b.frames.finish(),
        segments: b.segments,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_is_long_enough_and_deterministic() {
        let a = standard();
        let b = standard();
        assert!(a.len() >= 10_000);
        assert_eq!(
            a.script.frames.as_slice().as_bytes(),
            b.script.frames.as_slice().as_bytes()
        );
        assert_eq!(a.segments.last().map(|s| s.end), Some(a.len()));
    }

    #[test]
    fn planted_sequence_faults_are_in_the_frames() {
        let s = standard();
        let frames = &s.script.frames;
        let repeats = frames.windows(2).filter(|w| w[1].seq == w[0].seq).count();
        let gaps = frames
            .windows(2)
            .filter(|w| w[1].seq > w[0].seq + 1)
            .count();
        assert_eq!(repeats, 4);
        assert_eq!(gaps, 1);
        assert!(frames.iter().any(|f| f.frf_heel[0].is_nan()));
        assert!(frames.iter().any(|f| f.task == 200));
        assert_eq!(s.overruns(), 6);
        assert_eq!(s.script.count(Injection::Missing), 8);
        assert!(s.script.injections.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn walking_crosses_the_seed_thresholds() {
        let s = standard();
        let walk = &s.segments[1];
        let frames = &s.script.frames[walk.start..walk.end];
        let max_toe = frames.iter().map(|f| f.frf_toe[0]).fold(0.0, f32::max);
        let min_toe = frames.iter().map(|f| f.frf_toe[0]).fold(1e9, f32::min);
        assert!(max_toe > 640.0 + 20.0 && min_toe < 640.0 - 20.0);
    }
}
