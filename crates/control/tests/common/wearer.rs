//! A kinematic synthetic wearer: physically consistent sensor traces of everyday activities,
//! for property tests whose oracle is the safety monitor.
//!
//! Angles follow smooth trajectories (the normative gait table of `exo_control::gait` for
//! walking, smoothstep postures for sitting, rising and climbing); floor reaction forces follow
//! the body's weight: a double hump per stance foot in walking (heel loading in the first 30 %
//! of stance, forefoot loading to push-off at 60 %), half the weight per foot standing, the
//! legs' weight seated, the heel load of a rise peaking at seat-off. Activities join without
//! jumps: each starts from the posture the last one ended in.

use exo_control::frames::{JOINTS, LEGS, SensorFrame, Task};
use exo_control::gait::GaitTable;

const G: f32 = 9.81;
const DT: f32 = 0.001;

/// Posture and foot loads of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub angle: [f32; JOINTS],
    pub heel: [f32; LEGS],
    pub toe: [f32; LEGS],
}

impl Pose {
    /// Linear blend `a → b` at `x` ∈ [0, 1].
    fn mix(a: &Pose, b: &Pose, x: f32) -> Pose {
        let m = |p: f32, q: f32| p + (q - p) * x;
        Pose {
            angle: core::array::from_fn(|j| m(a.angle[j], b.angle[j])),
            heel: core::array::from_fn(|l| m(a.heel[l], b.heel[l])),
            toe: core::array::from_fn(|l| m(a.toe[l], b.toe[l])),
        }
    }
}

/// One activity of a script.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activity {
    /// Seated still, s.
    Sit(f32),
    /// Standing still with the hips at this flexion, for a time, s.
    Stand { hip: f32, seconds: f32 },
    /// Rising from the chair in `seconds`; if `sit_back` is given, the rise stops at that
    /// fraction and the wearer sits back.
    StandUp { seconds: f32, sit_back: Option<f32> },
    /// Sitting down in `seconds`.
    SitDown(f32),
    /// Walking `steps` gait cycles of `cycle` s from standing, back to standing; if `stumble`
    /// is given, the gait stops for 150 ms at that cycle with the swing foot blocked.
    Walk {
        steps: u32,
        cycle: f32,
        stumble: Option<u32>,
    },
    /// Climbing `steps` stairs step over step, `cycle` s per cycle, then standing.
    Stairs { steps: u32, cycle: f32 },
}

/// A wearer of a given mass performing a script of activities.
#[derive(Clone, Debug)]
pub struct Wearer {
    /// Body weight, N.
    pub weight: f32,
    gait: GaitTable,
    pose: Pose,
}

/// Smooth 0 → 1 over x ∈ [0, 1].
fn smooth(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A smooth bump: 0 at `a`, 1 at `peak`, 0 at `b` (zero outside).
fn bump(x: f32, a: f32, peak: f32, b: f32) -> f32 {
    if x <= a || x >= b {
        0.0
    } else if x < peak {
        smooth((x - a) / (peak - a))
    } else {
        1.0 - smooth((x - peak) / (b - peak))
    }
}

impl Wearer {
    /// A wearer of `mass` kg, seated.
    pub fn seated(mass: f32) -> Self {
        let mut w = Self {
            weight: mass * G,
            gait: GaitTable::default(),
            pose: Pose {
                angle: [0.0; JOINTS],
                heel: [0.0; LEGS],
                toe: [0.0; LEGS],
            },
        };
        w.pose = w.sitting();
        w
    }

    /// A wearer of `mass` kg, standing.
    pub fn standing(mass: f32) -> Self {
        let mut w = Self::seated(mass);
        w.pose = w.standing_pose(0.05);
        w
    }

    fn sitting(&self) -> Pose {
        // The feet carry part of the legs' weight: ≈ 6 % of body weight on each heel.
        Pose {
            angle: [1.5, 1.5, 1.5, 1.5],
            heel: [0.06 * self.weight; LEGS],
            toe: [0.04 * self.weight; LEGS],
        }
    }

    fn standing_pose(&self, hip: f32) -> Pose {
        Pose {
            angle: [hip, 0.05, hip, 0.05],
            heel: [0.3 * self.weight; LEGS],
            toe: [0.2 * self.weight; LEGS],
        }
    }

    /// True if the current posture is seated.
    pub fn is_seated(&self) -> bool {
        self.pose.angle[0] > 1.0
    }

    /// The poses of one activity, tick by tick (the wearer ends in the activity's last pose).
    pub fn perform(&mut self, activity: Activity) -> Vec<Pose> {
        let out = match activity {
            Activity::Sit(s) => self.hold(self.sitting(), s),
            Activity::Stand { hip, seconds } => {
                let target = self.standing_pose(hip);
                let mut v = self.glide(target, 0.5);
                v.extend(self.hold(target, seconds));
                v
            }
            Activity::StandUp { seconds, sit_back } => self.stand_up(seconds, sit_back),
            Activity::SitDown(s) => self.sit_down(s),
            Activity::Walk {
                steps,
                cycle,
                stumble,
            } => self.walk(steps, cycle, stumble),
            Activity::Stairs { steps, cycle } => self.stairs(steps, cycle),
        };
        if let Some(last) = out.last() {
            self.pose = *last;
        }
        out
    }

    fn ticks(seconds: f32) -> usize {
        (seconds / DT).round().max(1.0) as usize
    }

    fn hold(&self, pose: Pose, seconds: f32) -> Vec<Pose> {
        vec![pose; Self::ticks(seconds)]
    }

    /// From the current pose to `to` in `seconds`, smoothly.
    fn glide(&self, to: Pose, seconds: f32) -> Vec<Pose> {
        let n = Self::ticks(seconds);
        let from = self.pose;
        (1..=n)
            .map(|k| Pose::mix(&from, &to, smooth(k as f32 / n as f32)))
            .collect()
    }

    /// Lean forward (30 %), seat-off with the heel load at its peak (to 40 %), then rise.
    fn stand_up(&mut self, seconds: f32, sit_back: Option<f32>) -> Vec<Pose> {
        let w = self.weight;
        let seated = self.sitting();
        let lean = Pose {
            angle: [1.85, 1.5, 1.85, 1.5],
            heel: [0.35 * w; LEGS],
            toe: [0.15 * w; LEGS],
        };
        let seat_off = Pose {
            angle: [1.8, 1.45, 1.8, 1.45],
            heel: [0.62 * w; LEGS],
            toe: [0.2 * w; LEGS],
        };
        let up = self.standing_pose(0.05);
        let n = Self::ticks(seconds);
        let stop = sit_back.map_or(1.0, |f| f.clamp(0.0, 1.0));
        let mut out = Vec::with_capacity(n);
        for k in 1..=n {
            let x = k as f32 / n as f32;
            if x > 0.4 + 0.6 * stop {
                break;
            }
            let pose = if x < 0.3 {
                Pose::mix(&seated, &lean, smooth(x / 0.3))
            } else if x < 0.4 {
                Pose::mix(&lean, &seat_off, smooth((x - 0.3) / 0.1))
            } else {
                Pose::mix(&seat_off, &up, smooth((x - 0.4) / 0.6))
            };
            out.push(pose);
        }
        if sit_back.is_some() {
            if let Some(last) = out.last() {
                self.pose = *last;
            }
            out.extend(self.glide(seated, 1.0));
        }
        out
    }

    fn sit_down(&mut self, seconds: f32) -> Vec<Pose> {
        let w = self.weight;
        let lean = Pose {
            angle: [1.7, 1.3, 1.7, 1.3],
            heel: [0.4 * w; LEGS],
            toe: [0.15 * w; LEGS],
        };
        let mut out = self.glide(lean, 0.7 * seconds);
        if let Some(last) = out.last() {
            self.pose = *last;
        }
        out.extend(self.glide(self.sitting(), 0.3 * seconds));
        out
    }

    /// The gait pose at cycle phases `p` (left, right) of a cycle of `cycle` s.
    fn gait_pose(&self, p: [f32; LEGS], cycle: f32) -> Pose {
        let w = self.weight;
        let mut pose = self.standing_pose(0.05);
        for (leg, phase) in p.iter().enumerate() {
            let s = self.gait.at_cycle(*phase, 1.0 / cycle);
            pose.angle[2 * leg] = s.angle[0];
            pose.angle[2 * leg + 1] = s.angle[1];
            // Stance 0 … 0.6: the heel loads first, the forefoot to push-off.
            pose.heel[leg] = w * bump(*phase, 0.0, 0.1, 0.32);
            pose.toe[leg] = 1.1 * w * bump(*phase, 0.05, 0.45, 0.6);
        }
        pose
    }

    /// Gait initiation and termination at the posture nearest standing: the right leg in
    /// mid-stance (hip 7°, knee 9°), the left in mid-swing; from standing, the left leg lifts
    /// into its swing while the right takes the weight, and at the end the left leg comes down.
    fn walk(&mut self, steps: u32, cycle: f32, stumble: Option<u32>) -> Vec<Pose> {
        let start = |t: f32| [(t + 0.8).fract(), (t + 0.3).fract()];
        let first = self.gait_pose(start(0.0), cycle);
        let mut out = self.initiate(&first);
        let n = Self::ticks(cycle * steps as f32);
        let mut pause = 0;
        let mut k = 0;
        while k < n {
            let t = k as f32 * DT / cycle;
            let mut pose = self.gait_pose(start(t), cycle);
            if Some(t as u32) == stumble && t.fract() > 0.75 && pause < 150 {
                // The swing foot (left, in early swing at these phases) hits an obstacle: the
                // gait stalls, the blocked toe takes a knock.
                pause += 1;
                pose.toe[0] += 0.3 * self.weight;
                out.push(pose);
                continue;
            }
            out.push(pose);
            k += 1;
        }
        if let Some(last) = out.last() {
            self.pose = *last;
        }
        out.extend(self.terminate());
        out
    }

    /// Gait initiation toward `first` (the left leg in swing): the weight shifts onto the right
    /// foot with the posture kept (0.3 s), then the unloaded left leg swings into `first`
    /// (0.4 s).
    fn initiate(&mut self, first: &Pose) -> Vec<Pose> {
        let mut shifted = self.pose;
        shifted.heel = [0.0, 0.6 * self.weight];
        shifted.toe = [0.0, 0.4 * self.weight];
        let mut out = self.glide(shifted, 0.3);
        self.pose = shifted;
        let mut swing = *first;
        swing.heel[0] = 0.0;
        swing.toe[0] = 0.0;
        out.extend(self.glide(swing, 0.4));
        out
    }

    /// Gait termination from the current pose (the left leg in swing): the left leg comes down
    /// into the standing posture unloaded (0.4 s), then the weight returns to both feet (0.3 s).
    fn terminate(&mut self) -> Vec<Pose> {
        let standing = self.standing_pose(0.05);
        let mut down = standing;
        down.heel = [0.0, 0.6 * self.weight];
        down.toe = [0.0, 0.4 * self.weight];
        let mut out = self.glide(down, 0.4);
        self.pose = down;
        out.extend(self.glide(standing, 0.3));
        out
    }

    /// The first stair: the weight shifts onto the left foot (0.3 s), then the unloaded right
    /// leg lifts into `first` (0.5 s).
    fn initiate_stairs(&mut self, first: &Pose) -> Vec<Pose> {
        let mut shifted = self.pose;
        shifted.heel = [0.4 * self.weight, 0.0];
        shifted.toe = [0.6 * self.weight, 0.0];
        let mut out = self.glide(shifted, 0.3);
        self.pose = shifted;
        out.extend(self.glide(*first, 0.5));
        out
    }

    /// Step over step: each leg stands on its stair (0 … 0.6: forefoot first, extending the
    /// knee and hip), then lifts (hip up to 1.1 rad) and lands on the next stair bent.
    fn stairs(&mut self, steps: u32, cycle: f32) -> Vec<Pose> {
        let w = self.weight;
        let leg_pose = |p: f32| -> (f32, f32, f32, f32) {
            let (hip, knee) = if p < 0.6 {
                // Stance: from the landing posture (hip 1.0, knee 1.1) the leg extends.
                let x = smooth(p / 0.6);
                (1.0 - 0.95 * x, 1.1 - 1.0 * x)
            } else {
                // Swing: the hip lifts to 1.1 rad, the knee clears the nosing at 1.6 rad, and
                // the foot lands on the next stair in the landing posture.
                let x = (p - 0.6) / 0.4;
                let hip = if x < 0.6 {
                    0.05 + 1.05 * smooth(x / 0.6)
                } else {
                    1.1 - 0.1 * smooth((x - 0.6) / 0.4)
                };
                let knee = if x < 0.5 {
                    0.1 + 1.5 * smooth(x / 0.5)
                } else {
                    1.6 - 0.5 * smooth((x - 0.5) / 0.5)
                };
                (hip, knee)
            };
            let toe = w * bump(p, 0.0, 0.3, 0.62);
            let heel = 0.3 * w * bump(p, 0.05, 0.35, 0.6);
            (hip, knee, heel, toe)
        };
        let base = self.standing_pose(0.05);
        let at = |t: f32| -> Pose {
            let mut pose = base;
            for (leg, p) in [(0usize, (t + 0.5).fract()), (1usize, t.fract())] {
                let (hip, knee, heel, toe) = leg_pose(p);
                pose.angle[2 * leg] = hip;
                pose.angle[2 * leg + 1] = knee;
                pose.heel[leg] = heel;
                pose.toe[leg] = toe;
            }
            pose
        };
        // At t = 0 the left leg (phase 0.5) is in stance and the right (phase 0) lands: start a
        // quarter cycle in, with the right leg lifting from the floor.
        let t0 = 0.75;
        let mut out = self.initiate_stairs(&at(t0));
        let n = Self::ticks(cycle * steps as f32);
        for k in 0..n {
            out.push(at(t0 + k as f32 * DT / cycle));
        }
        if let Some(last) = out.last() {
            self.pose = *last;
        }
        out.extend(self.glide(self.standing_pose(0.05), 0.8));
        out
    }
}

/// The frame of a pose for `task`, with measurement noise from `noise` (σ ≈ 2 N, 0.5 mrad).
pub fn frame_of(pose: &Pose, task: Task, noise: &mut impl FnMut() -> f32) -> SensorFrame {
    let mut f = SensorFrame {
        task: task.code(),
        ..SensorFrame::default()
    };
    for j in 0..JOINTS {
        f.angle[j] = pose.angle[j] + 0.0005 * noise();
    }
    for l in 0..LEGS {
        f.frf_heel[l] = (pose.heel[l] + 2.0 * noise()).max(0.0);
        f.frf_toe[l] = (pose.toe[l] + 2.0 * noise()).max(0.0);
    }
    f
}
