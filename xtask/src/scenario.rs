//! The recorded scenario of the QEMU proof, generated deterministically.
//!
//! 46,300 ticks (46.3 s) of sensor frames that drive every state machine of the controller
//! through its transitions with the seed thresholds (walking 640 / 180 N, standing up
//! 60 N / 350 N / 0.1 rad, stairs 160 N / 0.9 rad / 160 N, walking support α = β = 50 N and
//! T_wait = 5 s), hit the safety envelope (NaN and
//! negative readings, an unknown task code, a refused task switch, repeated and skipped
//! sequence numbers), swing the knees in standby for the joint-level compensation, and mark
//! ticks at which the firmware provokes overruns. Each segment lists what the host run must
//! show in it (phases per leg, faults), so the scenario is checked to exercise what it claims.
//!
//! The signals are plain piecewise-linear and sinusoidal patterns with a little deterministic
//! noise on the FRF (xorshift, fixed seed): no randomness from outside, the same bytes on every
//! run.

use anyhow::{Context, Result};
use exo_frames::{Fault, IntoBytes, JOINTS, LEGS, Leg, Phase, SensorFrame, Task};
use std::f32::consts::PI;
use std::path::{Path, PathBuf};

/// A sensor reading pattern at one instant.
#[derive(Clone, Copy, Debug, Default)]
struct Pose {
    angle: [f32; JOINTS],
    velocity: [f32; JOINTS],
    velocity_measured: u8,
    torque: [f32; JOINTS],
    heel: [f32; LEGS],
    toe: [f32; LEGS],
}

impl Pose {
    fn standing() -> Self {
        Pose {
            angle: [0.05; JOINTS],
            heel: [300.0; LEGS],
            toe: [300.0; LEGS],
            ..Pose::default()
        }
    }

    fn seated() -> Self {
        Pose {
            angle: [1.5; JOINTS],
            heel: [20.0; LEGS],
            toe: [20.0; LEGS],
            ..Pose::default()
        }
    }

    /// `a + (b − a)·w` field by field.
    fn lerp(a: &Pose, b: &Pose, w: f32) -> Pose {
        let w = w.clamp(0.0, 1.0);
        let l = |x: f32, y: f32| x + (y - x) * w;
        let mut p = *b;
        for j in 0..JOINTS {
            p.angle[j] = l(a.angle[j], b.angle[j]);
            p.velocity[j] = l(a.velocity[j], b.velocity[j]);
            p.torque[j] = l(a.torque[j], b.torque[j]);
        }
        for k in 0..LEGS {
            p.heel[k] = l(a.heel[k], b.heel[k]);
            p.toe[k] = l(a.toe[k], b.toe[k]);
        }
        p
    }
}

/// A fault planted in one frame.
#[derive(Clone, Copy, Debug)]
enum Event {
    /// The left heel FRF reads NaN.
    NanFrf,
    /// The left hip angle reads NaN.
    NanAngle,
    /// The right toe FRF reads −100 N (below the sensor's −5 N floor).
    NegativeFrf,
    /// This and the next `n − 1` frames repeat the previous frame's `seq`.
    RepeatSeq(u64),
    /// `n` sequence numbers are skipped before this frame.
    SeqGap(u64),
    /// The task byte names no task.
    BadTask,
    /// This and the next `n − 1` frames do not arrive (they are lost, so the next frame that
    /// does shows a sequence gap).
    Lost(u32),
}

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

/// A named stretch of the scenario.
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

/// A test event the firmware acts out at one tick (`EXO_EVENTS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickEvent {
    /// The firmware burns 1.5 ms after commanding the torque: the tick overruns.
    Overrun = 1,
    /// The tick's sensor frame does not arrive (it is lost): `stale_tick` instead of `step`.
    Missing = 2,
}

/// The whole scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// One frame per tick.
    pub frames: Vec<SensorFrame>,
    /// Test events by tick, ascending.
    pub events: Vec<(u32, TickEvent)>,
    /// The segments, in order.
    pub segments: Vec<Segment>,
}

/// Where a scenario was written.
#[derive(Clone, Debug)]
pub struct ScenarioFiles {
    /// Raw `SensorFrame` bytes.
    pub replay: PathBuf,
    /// Little-endian `u32` (tick, kind) pairs.
    pub events: PathBuf,
}

impl Scenario {
    /// Writes `scenario.bin` and `events.bin` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<ScenarioFiles> {
        std::fs::create_dir_all(dir)?;
        let replay = dir.join("scenario.bin");
        let events = dir.join("events.bin");
        write_if_changed(&replay, self.frames.as_slice().as_bytes())?;
        let ev: Vec<u8> = self
            .events
            .iter()
            .flat_map(|(t, k)| [t.to_le_bytes(), (*k as u32).to_le_bytes()].concat())
            .collect();
        write_if_changed(&events, &ev)?;
        Ok(ScenarioFiles { replay, events })
    }

    /// The event at frame `i`, if any.
    pub fn event_at(&self, i: usize) -> Option<TickEvent> {
        self.events
            .binary_search_by_key(&(i as u32), |e| e.0)
            .ok()
            .map(|k| self.events[k].1)
    }

    /// Overrun events.
    pub fn overruns(&self) -> usize {
        self.events
            .iter()
            .filter(|e| e.1 == TickEvent::Overrun)
            .count()
    }
}

/// Leaves an unchanged file alone, so cargo does not rebuild the image for nothing.
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<()> {
    if std::fs::read(path).ok().as_deref() == Some(bytes) {
        return Ok(());
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Deterministic xorshift32 noise.
#[derive(Debug)]
struct Noise(u32);

impl Noise {
    /// Uniform in [−a, a].
    fn next(&mut self, a: f32) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        (x as f32 / u32::MAX as f32 * 2.0 - 1.0) * a
    }
}

/// Accumulates frames and segments.
#[derive(Debug)]
struct Builder {
    frames: Vec<SensorFrame>,
    segments: Vec<Segment>,
    events: Vec<(u32, TickEvent)>,
    next_seq: u64,
    repeat_left: u64,
    noise: Noise,
}

impl Builder {
    fn new() -> Self {
        Self {
            frames: Vec::new(),
            segments: Vec::new(),
            events: Vec::new(),
            next_seq: 1,
            repeat_left: 0,
            noise: Noise(0x2545_F491),
        }
    }

    /// Appends a segment of `len` ticks: `pose(t)` gives the readings at local tick `t`,
    /// `events` plants faults at local ticks, `task(t)` the task byte.
    fn segment(
        &mut self,
        name: &'static str,
        len: usize,
        task: impl Fn(usize) -> u8,
        pose: impl Fn(usize) -> Pose,
        events: &[(usize, Event)],
        expect: Expect,
    ) {
        let start = self.frames.len();
        for t in 0..len {
            let p = pose(t);
            let mut f = SensorFrame {
                tick: self.frames.len() as u64,
                angle: p.angle,
                velocity: p.velocity,
                velocity_measured: p.velocity_measured,
                interaction_torque: p.torque,
                task: task(t),
                ..SensorFrame::default()
            };
            for k in 0..LEGS {
                f.frf_heel[k] = (p.heel[k] + self.noise.next(2.0)).max(0.0);
                f.frf_toe[k] = (p.toe[k] + self.noise.next(2.0)).max(0.0);
            }
            for (_, e) in events.iter().filter(|(at, _)| *at == t) {
                match *e {
                    Event::NanFrf => f.frf_heel[0] = f32::NAN,
                    Event::NanAngle => f.angle[0] = f32::NAN,
                    Event::NegativeFrf => f.frf_toe[1] = -100.0,
                    Event::RepeatSeq(n) => self.repeat_left = n,
                    Event::SeqGap(n) => self.next_seq += n,
                    Event::BadTask => f.task = 200,
                    Event::Lost(n) => {
                        let at = self.frames.len() as u32;
                        self.events
                            .extend((at..at + n).map(|k| (k, TickEvent::Missing)));
                    }
                }
            }
            if self.repeat_left > 0 {
                self.repeat_left -= 1;
                f.seq = self.next_seq - 1;
            } else {
                f.seq = self.next_seq;
                self.next_seq += 1;
            }
            self.frames.push(f);
        }
        self.segments.push(Segment {
            name,
            start,
            end: self.frames.len(),
            expect,
        });
    }
}

/// Piecewise-linear interpolation through `(x, y)` knots (clamped at the ends).
fn pwl(x: f32, knots: &[(f32, f32)]) -> f32 {
    let (first, last) = (knots[0], knots[knots.len() - 1]);
    if x <= first.0 {
        return first.1;
    }
    for w in knots.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x <= x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    last.1
}

/// One foot's walking pattern at gait phase `u` in [0, 1): heel strike at 0, push-off by 0.6,
/// swing to 1. Heel peaks at 500 N (crosses the 180 N rear threshold), toe at 800 N (crosses
/// the 640 N front threshold); hip swings ±0.3 rad about 0.1, the knee flexes in swing.
fn gait_leg(u: f32) -> (f32, f32, f32, f32) {
    let heel = pwl(u, &[(0.0, 0.0), (0.1, 500.0), (0.3, 500.0), (0.4, 0.0)]);
    let toe = pwl(u, &[(0.1, 0.0), (0.4, 800.0), (0.5, 800.0), (0.6, 0.0)]);
    let hip = 0.1 + 0.3 * (2.0 * PI * u).cos();
    let knee = if u > 0.6 {
        0.1 + 0.9 * (PI * (u - 0.6) / 0.4).sin()
    } else {
        0.1
    };
    (heel, toe, hip, knee)
}

/// Both legs walking at local tick `t` (1 s cycle, the right leg half a cycle behind).
fn gait(t: usize) -> Pose {
    let mut p = Pose::default();
    for leg in Leg::ALL {
        let offset = if leg == Leg::Left { 0 } else { 500 };
        let u = ((t + offset) % 1000) as f32 / 1000.0;
        let (heel, toe, hip, knee) = gait_leg(u);
        p.heel[leg as usize] = heel;
        p.toe[leg as usize] = toe;
        p.angle[leg.hip() as usize] = hip;
        p.angle[leg.knee() as usize] = knee;
    }
    p
}

/// Stepping up stairs at local tick `t`: 1.2 s per step, legs alternating (left first). The
/// moving leg unloads its toe, lifts its hip to 1.0 rad (crossing 0.9), lands (toe above
/// 160 N) and pushes up; the other foot stands loaded.
fn stairs(t: usize) -> Pose {
    let step = t / 1200;
    let s = (t % 1200) as f32;
    let moving = if step.is_multiple_of(2) {
        Leg::Left
    } else {
        Leg::Right
    };
    let mut p = Pose {
        angle: [0.05; JOINTS],
        heel: [200.0; LEGS],
        toe: [600.0; LEGS],
        ..Pose::default()
    };
    let m = moving as usize;
    p.toe[m] = pwl(
        s,
        &[(0.0, 600.0), (100.0, 0.0), (500.0, 0.0), (600.0, 600.0)],
    );
    p.heel[m] = pwl(
        s,
        &[(0.0, 200.0), (100.0, 0.0), (600.0, 0.0), (700.0, 200.0)],
    );
    p.angle[moving.hip() as usize] = pwl(
        s,
        &[(100.0, 0.05), (500.0, 1.0), (600.0, 1.0), (1100.0, 0.05)],
    );
    p.angle[moving.knee() as usize] = pwl(
        s,
        &[(100.0, 0.05), (500.0, 1.2), (600.0, 1.2), (1100.0, 0.05)],
    );
    p
}

/// Intention-based walking support at local tick `t` (seed 001): 2.4 s per step, legs
/// alternating (left first). The moving foot unloads below β = 50 N (toe-off → swing), stays in
/// the air through the 0.9 s swing span while hip and knee swing, and reloads above α = 50 N
/// (heel-on → support); the other foot stays loaded.
fn walk_support(t: usize) -> Pose {
    let step = t / 2400;
    let s = (t % 2400) as f32;
    let moving = if step.is_multiple_of(2) {
        Leg::Left
    } else {
        Leg::Right
    };
    let mut p = Pose::standing();
    let m = moving as usize;
    let load = pwl(
        s,
        &[(0.0, 300.0), (100.0, 0.0), (1000.0, 0.0), (1100.0, 300.0)],
    );
    p.heel[m] = load;
    p.toe[m] = load;
    p.angle[moving.hip() as usize] = pwl(s, &[(100.0, 0.05), (550.0, 0.5), (1000.0, 0.05)]);
    p.angle[moving.knee() as usize] = pwl(s, &[(100.0, 0.05), (550.0, 1.0), (1000.0, 0.05)]);
    p
}

/// Seated, knees swinging at 0.67 Hz (a seed 000 identification frequency) with the wearer's
/// interaction torque leading the motion; knee velocities measured.
fn knee_swing(t: usize) -> Pose {
    let mut p = Pose::seated();
    let w = 2.0 * PI * 0.67;
    let time = t as f32 * 0.001;
    for leg in Leg::ALL {
        let k = leg.knee() as usize;
        let ph = if leg == Leg::Left { 0.0 } else { PI / 2.0 };
        let fade = (time / 0.5).min(1.0);
        p.angle[k] = 1.0 + fade * 0.4 * (w * time + ph).sin();
        p.velocity[k] = fade * 0.4 * w * (w * time + ph).cos();
        p.torque[k] = fade * 3.0 * (w * time + ph + 0.5).sin();
    }
    p.velocity_measured = (1 << 1) | (1 << 3);
    p
}

fn code(task: Task) -> impl Fn(usize) -> u8 {
    move |_| task.code()
}

/// The standard scenario of the QEMU proof.
pub fn standard() -> Scenario {
    use Fault::*;
    use Phase::*;
    let mut b = Builder::new();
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
        &[(2750, Event::NanFrf)],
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
    let stand_up = |t: usize| {
        let x = t as f32;
        let mut p = Pose::seated();
        let heel = pwl(
            x,
            &[
                (300.0, 20.0),
                (800.0, 200.0),
                (1300.0, 420.0),
                (2800.0, 320.0),
            ],
        );
        let toe = pwl(
            x,
            &[
                (300.0, 20.0),
                (800.0, 60.0),
                (1300.0, 60.0),
                (2800.0, 300.0),
            ],
        );
        let hip = pwl(
            x,
            &[(300.0, 1.5), (800.0, 1.7), (1300.0, 1.7), (2800.0, 0.05)],
        );
        let knee = pwl(x, &[(1300.0, 1.5), (2800.0, 0.05)]);
        p.heel = [heel; LEGS];
        p.toe = [toe; LEGS];
        for leg in Leg::ALL {
            p.angle[leg.hip() as usize] = hip;
            p.angle[leg.knee() as usize] = knee;
        }
        p
    };
    b.segment(
        "stand_up",
        3600,
        code(Task::StandUp),
        stand_up,
        &[
            (3000, Event::RepeatSeq(4)),
            (3300, Event::SeqGap(5)),
            (3450, Event::NegativeFrf),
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
            (4000, Event::NanAngle),
            (5000, Event::Lost(2)),
            (5800, Event::Lost(6)),
            (6500, Event::BadTask),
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
    // Intention-based walking support (seed 001): four steps, then both feet down until T_wait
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
        4000,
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
    b.events.extend(
        [at, at + 1, at + 2, at + 3, at + 4, at + 500]
            .into_iter()
            .map(|t| (t, TickEvent::Overrun)),
    );
    b.events.sort_by_key(|e| e.0);

    Scenario {
        frames: b.frames,
        events: b.events,
        segments: b.segments,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scenario_is_long_enough_and_deterministic() {
        let a = standard();
        let b = standard();
        assert!(a.frames.len() >= 10_000);
        assert_eq!(
            a.frames.as_slice().as_bytes(),
            b.frames.as_slice().as_bytes()
        );
        assert_eq!(a.segments.last().map(|s| s.end), Some(a.frames.len()));
    }

    #[test]
    fn planted_sequence_faults_are_in_the_frames() {
        let s = standard();
        let repeats = s.frames.windows(2).filter(|w| w[1].seq == w[0].seq).count();
        let gaps = s
            .frames
            .windows(2)
            .filter(|w| w[1].seq > w[0].seq + 1)
            .count();
        assert_eq!(repeats, 4);
        assert_eq!(gaps, 1);
        assert!(s.frames.iter().any(|f| f.frf_heel[0].is_nan()));
        assert!(s.frames.iter().any(|f| f.task == 200));
        assert_eq!(s.overruns(), 6);
        let missing = s
            .events
            .iter()
            .filter(|e| e.1 == TickEvent::Missing)
            .count();
        assert_eq!(missing, 8);
        assert!(s.events.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn walking_crosses_the_seed_thresholds() {
        let s = standard();
        let walk = &s.segments[1];
        let frames = &s.frames[walk.start..walk.end];
        let max_toe = frames.iter().map(|f| f.frf_toe[0]).fold(0.0, f32::max);
        let min_toe = frames.iter().map(|f| f.frf_toe[0]).fold(1e9, f32::min);
        assert!(max_toe > 640.0 + 20.0 && min_toe < 640.0 - 20.0);
    }
}
