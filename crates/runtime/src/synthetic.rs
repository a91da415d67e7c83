//! The one generator of synthetic sensor frames.
//!
//! Plain piecewise-linear and sinusoidal patterns of each task, as pure functions of the tick,
//! with the papers' thresholds crossed by clear margins: walking (Kawamoto & Sankai 2005 §3.2:
//! heel above the 180 N rear threshold, toe above the 640 N front one), standing up (§4.1:
//! right heel above 60 N, feet above 350 N, hips below 0.1 rad), stairs (§4.2: toe unloaded,
//! hip above 0.9 rad, toe landing above 160 N), supported walking (Suzuki et al. 2007: the
//! moving foot below β = 50 N through the 0.9 s swing, back above α = 50 N) and a seated knee
//! swing with interaction torque for the joint-level compensation (Aguirre-Ollinger et al.
//! 2010). It is not a model of a wearer (the simulator is); it is the stimulus of the QEMU
//! proof (xtask), the benchmarks, the controller's tests and the log's synthetic run, so they
//! all drive the controller with the same frames.
//!
//! No randomness from outside: the FRF noise is a fixed-seed xorshift ([`Noise`]).

use core::f32::consts::PI;
use exo_frames::{JOINTS, LEGS, Leg, SensorFrame, Task};

/// The sensor readings at one instant (everything of a [`SensorFrame`] but its numbering and
/// task).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// Joint angles, rad.
    pub angle: [f32; JOINTS],
    /// Joint velocities, rad/s (meaningful where `velocity_measured` says so).
    pub velocity: [f32; JOINTS],
    /// Bit `j`: `velocity[j]` is measured.
    pub velocity_measured: u8,
    /// Interaction torque, N m.
    pub torque: [f32; JOINTS],
    /// Heel FRF per foot, N.
    pub heel: [f32; LEGS],
    /// Toe FRF per foot, N.
    pub toe: [f32; LEGS],
}

impl Pose {
    /// Standing still: joints at 0.05 rad, 300 N on heel and toe of both feet.
    pub const fn standing() -> Self {
        Pose {
            angle: [0.05; JOINTS],
            velocity: [0.0; JOINTS],
            velocity_measured: 0,
            torque: [0.0; JOINTS],
            heel: [300.0; LEGS],
            toe: [300.0; LEGS],
        }
    }

    /// Seated: hips and knees at 1.5 rad, 20 N on each FRF sensor.
    pub const fn seated() -> Self {
        Pose {
            angle: [1.5; JOINTS],
            velocity: [0.0; JOINTS],
            velocity_measured: 0,
            torque: [0.0; JOINTS],
            heel: [20.0; LEGS],
            toe: [20.0; LEGS],
        }
    }

    /// `a + (b − a)·w` field by field, `w` clamped to [0, 1]; `velocity_measured` from `b`.
    pub fn lerp(a: &Pose, b: &Pose, w: f32) -> Pose {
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

    /// The sensor frame of this pose.
    pub fn frame(&self, task: u8, seq: u64, tick: u64) -> SensorFrame {
        SensorFrame {
            seq,
            tick,
            angle: self.angle,
            velocity: self.velocity,
            interaction_torque: self.torque,
            frf_heel: self.heel,
            frf_toe: self.toe,
            velocity_measured: self.velocity_measured,
            task,
            reserved: [0; 6],
        }
    }
}

/// A frame with the given task, angles and FRF (heel, toe) per foot, everything else zero
/// (`seq` and `tick` 0: the caller numbers frames).
pub fn frame(task: Task, angle: [f32; JOINTS], heel: [f32; LEGS], toe: [f32; LEGS]) -> SensorFrame {
    Pose {
        angle,
        heel,
        toe,
        ..Pose::default()
    }
    .frame(task.code(), 0, 0)
}

/// Deterministic xorshift32 noise.
#[derive(Clone, Debug)]
pub struct Noise(pub u32);

impl Noise {
    /// The generator of the QEMU proof's script.
    pub const fn standard() -> Self {
        Noise(0x2545_F491)
    }

    /// Uniform in [−a, a].
    pub fn next(&mut self, a: f32) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        (x as f32 / u32::MAX as f32 * 2.0 - 1.0) * a
    }
}

/// Piecewise-linear interpolation through `(x, y)` knots (clamped at the ends; no knots: 0).
pub fn pwl(x: f32, knots: &[(f32, f32)]) -> f32 {
    let (Some(first), Some(last)) = (knots.first(), knots.last()) else {
        return 0.0;
    };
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
/// Returns (heel, toe, hip, knee).
pub fn gait_leg(u: f32) -> (f32, f32, f32, f32) {
    let heel = pwl(u, &[(0.0, 0.0), (0.1, 500.0), (0.3, 500.0), (0.4, 0.0)]);
    let toe = pwl(u, &[(0.1, 0.0), (0.4, 800.0), (0.5, 800.0), (0.6, 0.0)]);
    let hip = 0.1 + 0.3 * libm::cosf(2.0 * PI * u);
    let knee = if u > 0.6 {
        0.1 + 0.9 * libm::sinf(PI * (u - 0.6) / 0.4)
    } else {
        0.1
    };
    (heel, toe, hip, knee)
}

/// Walking period, ticks.
pub const GAIT_TICKS: usize = 1000;

/// Both legs walking at tick `t` (1 s cycle, the right leg half a cycle behind).
pub fn gait(t: usize) -> Pose {
    let mut p = Pose::default();
    for leg in Leg::ALL {
        let offset = if leg == Leg::Left { 0 } else { GAIT_TICKS / 2 };
        let u = ((t + offset) % GAIT_TICKS) as f32 / GAIT_TICKS as f32;
        let (heel, toe, hip, knee) = gait_leg(u);
        p.heel[leg as usize] = heel;
        p.toe[leg as usize] = toe;
        p.angle[leg.hip() as usize] = hip;
        p.angle[leg.knee() as usize] = knee;
    }
    p
}

/// Ticks per stair step (one leg).
pub const STAIR_STEP_TICKS: usize = 750;

/// Stepping up stairs at tick `t`: 0.75 s per step (80 steps/min, the normative stair-ascent
/// cadence), legs alternating (left first). The moving leg unloads its toe, lifts its hip to
/// 1.0 rad (crossing 0.9), lands (toe above 160 N) and pushes up while the other foot stands
/// loaded; that foot lifts for its own step 0.4 s after the landing, as a trailing leg does.
pub fn stairs(t: usize) -> Pose {
    let step = t / STAIR_STEP_TICKS;
    let s = (t % STAIR_STEP_TICKS) as f32;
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
        &[(0.0, 600.0), (80.0, 0.0), (350.0, 0.0), (450.0, 600.0)],
    );
    p.heel[m] = pwl(
        s,
        &[(0.0, 200.0), (80.0, 0.0), (450.0, 0.0), (550.0, 200.0)],
    );
    p.angle[moving.hip() as usize] = pwl(
        s,
        &[(80.0, 0.05), (350.0, 1.0), (450.0, 1.0), (750.0, 0.05)],
    );
    p.angle[moving.knee() as usize] = pwl(
        s,
        &[(80.0, 0.05), (350.0, 1.2), (450.0, 1.2), (750.0, 0.05)],
    );
    p
}

/// Ticks per supported step (one leg).
pub const SUPPORT_STEP_TICKS: usize = 2400;

/// Intention-based walking support at tick `t` (Suzuki et al. 2007): 2.4 s per step, legs
/// alternating (left first). The moving foot unloads below β = 50 N (toe-off → swing), stays
/// in the air through the 0.9 s swing span while hip and knee swing, and reloads above
/// α = 50 N (heel-on → support); the other foot stays loaded.
pub fn walk_support(t: usize) -> Pose {
    let step = t / SUPPORT_STEP_TICKS;
    let s = (t % SUPPORT_STEP_TICKS) as f32;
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

/// Seated, knees swinging at 0.67 Hz (an identification frequency of Kawamoto & Sankai 2005)
/// with the wearer's interaction torque leading the motion; knee velocities measured. The
/// swing fades in over 0.5 s from tick 0.
pub fn knee_swing(t: usize) -> Pose {
    let mut p = Pose::seated();
    let w = 2.0 * PI * 0.67;
    let time = t as f32 * 0.001;
    for leg in Leg::ALL {
        let k = leg.knee() as usize;
        let ph = if leg == Leg::Left { 0.0 } else { PI / 2.0 };
        let fade = (time / 0.5).min(1.0);
        p.angle[k] = 1.0 + fade * 0.4 * libm::sinf(w * time + ph);
        p.velocity[k] = fade * 0.4 * w * libm::cosf(w * time + ph);
        p.torque[k] = fade * 3.0 * libm::sinf(w * time + ph + 0.5);
    }
    p.velocity_measured = (1 << 1) | (1 << 3);
    p
}

/// Ticks of [`stand_up`] until standing.
pub const STAND_UP_TICKS: usize = 3100;

/// Standing up from the seated pose at tick `t`: seated for 0.6 s (longer than the controller's
/// re-arm time, so its phase 1 is armed), then the trunk leans forward (right heel above 60 N,
/// hips to 1.7 rad), the weight goes onto the feet (heel 420 N, above 350 N), then hips and
/// knees extend to 0.05 rad (below 0.1) by tick 3100, and the pose holds.
pub fn stand_up(t: usize) -> Pose {
    let x = t as f32 - 300.0;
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
}

/// Length of one [`cycle`] of `task`, ticks.
pub const fn cycle_ticks(task: Task) -> usize {
    match task {
        Task::Standby | Task::Walk => GAIT_TICKS,
        Task::StandUp => STAND_UP_TICKS + 500 + 1500,
        Task::Stairs => 2 * STAIR_STEP_TICKS,
        Task::WalkSupport => 2 * SUPPORT_STEP_TICKS,
    }
}

/// Tick `t` of a repeating cycle of `task` (numbered `seq` 0, tick 0: the caller numbers
/// frames), so a run through it drives the task's whole state machine: a gait cycle, both
/// legs' stair steps, both legs' supported steps, or standing up (2.8 s), standing (0.5 s)
/// and sitting down under `Standby` (1.5 s), so the sequence restarts every cycle.
pub fn cycle(task: Task, t: usize) -> SensorFrame {
    let t = t % cycle_ticks(task);
    let (task, pose) = match task {
        Task::Standby | Task::Walk => (task, gait(t)),
        Task::Stairs => (task, stairs(t)),
        Task::WalkSupport => (task, walk_support(t)),
        Task::StandUp => match t {
            0..STAND_UP_TICKS => (task, stand_up(t)),
            _ if t < STAND_UP_TICKS + 500 => (task, stand_up(STAND_UP_TICKS)),
            _ => {
                let s = (t - STAND_UP_TICKS - 500) as f32 / 1500.0;
                let sit = Pose::lerp(&stand_up(STAND_UP_TICKS), &Pose::seated(), s);
                (Task::Standby, sit)
            }
        },
    };
    pose.frame(task.code(), 0, 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walking_crosses_the_hal3_thresholds_with_margin() {
        let (mut max_toe, mut min_toe, mut max_heel) = (0.0f32, 1e9f32, 0.0f32);
        for t in 0..GAIT_TICKS {
            let p = gait(t);
            max_toe = max_toe.max(p.toe[0]);
            min_toe = min_toe.min(p.toe[0]);
            max_heel = max_heel.max(p.heel[1]);
        }
        assert!(max_toe > 640.0 + 20.0 && min_toe < 640.0 - 20.0);
        assert!(max_heel > 180.0 + 20.0);
    }

    #[test]
    fn pwl_interpolates_and_clamps() {
        let k = [(0.0, 0.0), (10.0, 100.0), (20.0, 50.0)];
        assert_eq!(pwl(-1.0, &k), 0.0);
        assert_eq!(pwl(5.0, &k), 50.0);
        assert_eq!(pwl(15.0, &k), 75.0);
        assert_eq!(pwl(30.0, &k), 50.0);
        assert_eq!(pwl(1.0, &[]), 0.0);
    }

    #[test]
    fn a_stand_up_cycle_ends_seated_in_standby() {
        let last = cycle(Task::StandUp, cycle_ticks(Task::StandUp) - 1);
        assert_eq!(last.task, Task::Standby.code());
        assert!(last.angle[0] > 1.49);
        assert_eq!(cycle(Task::StandUp, 0).task, Task::StandUp.code());
    }
}
