//! The scenarios: for each task the world, the initial posture, the wearer's reference motion,
//! the stabiliser's share of the body weight, and the task code sent to the controller.
//!
//! The walk and the stairs are planned in the world (foot placement, a pelvis path, two-link
//! inverse kinematics), so that both legs agree with the ground in double support. The other
//! references are smooth periodic or piecewise-cosine curves shaped after normal adult
//! kinematics (walking support: hip +25° at heel strike to −10° at push-off, knee stance bump
//! 15° and swing peak 60°; sit-to-stand: trunk lean then simultaneous hip and knee extension).
//! Signs follow docs/conventions.md.

use crate::model::{Block, WorldSpec};
use crate::wearer::{Reference, WearerSpec};
use exo_frames::{JOINTS, Task};
use std::f32::consts::{FRAC_PI_2, PI, TAU};

/// Which assist condition of seed 002's race (§8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RaceMode {
    /// The leg swings without the exoskeleton.
    Uncoupled,
    /// Exoskeleton on, admittance control, no inertia compensation.
    Baseline,
    /// Exoskeleton on, admittance control and emulated inertia compensation.
    Assist,
}

/// The seated knee-swing variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KneeSwing {
    /// Free swing ±0.5 rad at 1 Hz (seeds 000 and 002).
    Free,
    /// Sinusoidal excitation at 0.33, 0.67 and 1.33 Hz, for identification (seed 000 §2).
    Identify,
    /// The race of seed 002 §8.
    Race(RaceMode),
}

/// A scenario's name on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Seated knee swing.
    KneeSwing(KneeSwing),
    /// HAL-3 walking (seed 000 §3.3.1).
    Walk,
    /// HAL-3 standing up (seed 000 §3.3.2).
    SitToStand,
    /// HAL-3 going up stairs (seed 000 §3.3.3).
    Stairs,
    /// HAL-5 intention-based walking support of a paraplegic wearer (seed 001).
    WalkSupport,
}

impl Kind {
    /// Parses `knee-swing`, `knee-swing-identify`, `knee-swing-race`, `walk`, `sit-to-stand`,
    /// `stairs`, `walk-support`. The race's mode comes from `race_mode`.
    pub fn parse(name: &str, race_mode: RaceMode) -> Option<Kind> {
        Some(match name {
            "knee-swing" => Kind::KneeSwing(KneeSwing::Free),
            "knee-swing-identify" => Kind::KneeSwing(KneeSwing::Identify),
            "knee-swing-race" => Kind::KneeSwing(KneeSwing::Race(race_mode)),
            "walk" => Kind::Walk,
            "sit-to-stand" => Kind::SitToStand,
            "stairs" => Kind::Stairs,
            "walk-support" => Kind::WalkSupport,
            _ => return None,
        })
    }

    /// Every scenario name.
    pub const NAMES: [&'static str; 7] = [
        "knee-swing",
        "knee-swing-identify",
        "knee-swing-race",
        "walk",
        "sit-to-stand",
        "stairs",
        "walk-support",
    ];

    /// The task code the wearer selects (the `task` of each sensor frame).
    pub fn task(self) -> Task {
        match self {
            Kind::KneeSwing(_) => Task::Standby,
            Kind::Walk => Task::Walk,
            Kind::SitToStand => Task::StandUp,
            Kind::Stairs => Task::Stairs,
            Kind::WalkSupport => Task::WalkSupport,
        }
    }
}

/// Staircase geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StairSpec {
    /// Riser height, m.
    pub step_height: f32,
    /// Tread depth, m.
    pub step_depth: f32,
    /// Number of steps.
    pub steps: usize,
}

impl Default for StairSpec {
    fn default() -> Self {
        Self {
            step_height: 0.15,
            step_depth: 0.30,
            steps: 8,
        }
    }
}

/// The trunk stabiliser: a virtual harness or walking frame acting on the trunk in the sagittal
/// plane. Balance is not what is studied, so it holds the trunk's pitch and guides its forward
/// motion; vertically it carries a constant share of the body weight (zero where the task allows)
/// and catches the trunk only if it sags below a floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabiliser {
    /// Share of the body weight carried, 0–1.
    pub weight_support: f32,
    /// Forward guidance stiffness, N/m, and damping, N s/m.
    pub kx: f32,
    /// Forward guidance damping, N s/m.
    pub dx: f32,
    /// Pitch stiffness, N m/rad.
    pub kp: f32,
    /// Pitch damping, N m s/rad.
    pub dp: f32,
    /// Height below which the harness catches the trunk, m.
    pub catch_height: f32,
    /// Catch stiffness, N/m, and damping, N s/m.
    pub kz: f32,
    /// Catch damping, N s/m.
    pub dz: f32,
    /// Hold the pelvis height at the reference too (seated tasks).
    pub hold_height: bool,
}

/// The trunk's reference: forward position and velocity of the pelvis, its height (used only
/// when held), and the trunk pitch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrunkReference {
    /// Pelvis forward position, m.
    pub x: f32,
    /// Pelvis forward velocity, m/s.
    pub vx: f32,
    /// Pelvis height, m.
    pub z: f32,
    /// Trunk pitch, rad.
    pub pitch: f32,
}

/// A fully specified scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Which one.
    pub kind: Kind,
    /// The world and the initial posture.
    pub world: WorldSpec,
    /// The wearer.
    pub wearer: WearerSpec,
    /// The stabiliser.
    pub stabiliser: Stabiliser,
    /// Default duration, s.
    pub default_duration: f32,
    /// Stairs, if any.
    pub stairs: Option<StairSpec>,
}

const HIP_Z: f32 = 0.9275; // standing hip height: thigh + shank + ankle height
const SEAT_PELVIS_Z: f32 = 0.50; // pelvis origin when seated on a 0.45 m seat

impl Scenario {
    /// Builds a scenario. `stairs` overrides the default staircase.
    pub fn new(kind: Kind, stairs: Option<StairSpec>) -> Scenario {
        let mut wearer = WearerSpec::healthy();
        let free = Stabiliser {
            weight_support: 0.0,
            kx: 400.0,
            dx: 300.0,
            kp: 3000.0,
            dp: 300.0,
            catch_height: HIP_Z - 0.15,
            kz: 20_000.0,
            dz: 2000.0,
            hold_height: false,
        };
        let mut world = WorldSpec {
            blocks: Vec::new(),
            pelvis: [0.0, HIP_Z],
            pitch: 0.0,
            angles: [0.0; JOINTS],
            exo_attached: true,
            passive_damping: wearer.passive_damping,
            foot_friction: 1.0,
        };
        let mut stair_spec = None;
        let (stabiliser, duration) = match kind {
            Kind::KneeSwing(v) => {
                // Seated high enough for the foot to hang free, thighs horizontal (the
                // stabiliser holds the pelvis), on a seat that ends 0.12 m behind the hips, so
                // that the heel clears it when the shank swings back past hanging: with the
                // edge under the thigh the heel struck it every swing (at 0.42 rad of flexion
                // with the edge 0.28 m behind the knee, 0.77 rad at 0.41 m) and set the swing.
                world.pelvis = [0.0, 0.75];
                world.angles = [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2];
                world.blocks.push(Block {
                    center: [-0.31, 0.35],
                    half: [0.19, 0.35],
                });
                // Seed 002 §7.3's k_h is the hanging shank's gravity, already in the model.
                for knee in [1, 3] {
                    wearer.passive_stiffness[knee] = 0.0;
                }
                if let KneeSwing::Race(RaceMode::Uncoupled) = v {
                    world.exo_attached = false;
                }
                let d = match v {
                    KneeSwing::Free => 10.0,
                    KneeSwing::Identify => 18.0,
                    KneeSwing::Race(_) => 15.0,
                };
                (
                    Stabiliser {
                        hold_height: true,
                        weight_support: 1.0,
                        kx: 20_000.0,
                        dx: 2000.0,
                        ..free
                    },
                    d,
                )
            }
            Kind::Walk => {
                world.angles = walk_plan(0.0);
                world.pelvis[1] = WALK_PELVIS_Z;
                (free, 20.0)
            }
            Kind::WalkSupport => {
                // Seed 001: a paraplegic wearer, weak left leg, the walking frame carries a
                // part of the body weight.
                wearer.strength = [0.3, 0.3, 0.8, 0.8];
                world.pelvis[1] = HIP_Z - 0.005;
                (
                    Stabiliser {
                        weight_support: 0.3,
                        ..free
                    },
                    20.0,
                )
            }
            Kind::SitToStand => {
                world.pelvis = [0.0, SEAT_PELVIS_Z];
                world.angles = [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2];
                world.blocks.push(Block {
                    center: [-0.10, 0.225],
                    half: [0.20, 0.225],
                });
                (free, 6.0)
            }
            Kind::Stairs => {
                let s = stairs.unwrap_or_default();
                stair_spec = Some(s);
                for i in 0..s.steps {
                    let top = s.step_height * (i + 1) as f32;
                    let x0 = STAIR_START + s.step_depth * i as f32;
                    world.blocks.push(Block {
                        center: [x0 + s.step_depth * 0.5 * (s.steps - i) as f32, top * 0.5],
                        half: [s.step_depth * 0.5 * (s.steps - i) as f32, top * 0.5],
                    });
                }
                world.pelvis[1] = HIP_Z - 0.005;
                // A handrail: firmer forward guidance (the feet must land on the treads) and
                // a fifth of the body weight.
                (
                    Stabiliser {
                        weight_support: 0.2,
                        kx: 3000.0,
                        dx: 800.0,
                        ..free
                    },
                    12.0,
                )
            }
        };
        Scenario {
            kind,
            world,
            wearer,
            stabiliser,
            default_duration: duration,
            stairs: stair_spec,
        }
    }

    /// The wearer's reference motion at time `t`, s.
    pub fn reference(&self, t: f32) -> Reference {
        self.reference_from(t, None)
    }

    /// The reference motion at time `t` given where the trunk actually is (pelvis x, z and
    /// pitch): on the stairs the wearer places the swinging foot on its tread wherever the body
    /// is, so the swing leg's angles come from the actual pelvis, the stance leg's from the plan.
    pub fn reference_from(&self, t: f32, actual: Option<([f32; 2], f32)>) -> Reference {
        let angle = |t: f32| match (self.kind, actual) {
            (Kind::Stairs, Some(a)) => stairs_plan(t, &self.stairs.unwrap_or_default(), Some(a)).0,
            _ => self.reference_angle(t),
        };
        let h = 1e-3;
        let a = angle(t);
        let (p, m) = (angle(t + h), angle((t - h).max(0.0)));
        let span = if t >= h { 2.0 * h } else { h };
        let mut velocity = [0.0; JOINTS];
        for j in 0..JOINTS {
            velocity[j] = (p[j] - m[j]) / span;
        }
        Reference { angle: a, velocity }
    }

    fn reference_angle(&self, t: f32) -> [f32; JOINTS] {
        match self.kind {
            Kind::KneeSwing(v) => {
                let knee = FRAC_PI_2 + knee_swing_offset(v, t);
                [FRAC_PI_2, knee, FRAC_PI_2, FRAC_PI_2]
            }
            Kind::Walk => walk_plan(t),
            Kind::WalkSupport => {
                // Stand still, shift weight, then walk slowly (patients' gait is slow).
                let start = 2.0;
                if t < start {
                    [0.0, 0.0, 0.0, 0.0]
                } else {
                    let ramp = ((t - start) / 0.8).min(1.0);
                    let mut a = walk_reference(t - start, SUPPORT_PERIOD, 0.25).angle;
                    for v in &mut a {
                        *v *= ramp;
                    }
                    a
                }
            }
            Kind::SitToStand => sit_to_stand(t).0,
            Kind::Stairs => stairs_plan(t, &self.stairs.unwrap_or_default(), None).0,
        }
    }

    /// The trunk's reference at time `t`, s.
    pub fn trunk(&self, t: f32) -> TrunkReference {
        match self.kind {
            Kind::KneeSwing(_) => TrunkReference {
                x: self.world.pelvis[0],
                vx: 0.0,
                z: self.world.pelvis[1],
                pitch: 0.0,
            },
            Kind::Walk => TrunkReference {
                x: WALK_SPEED * t,
                vx: WALK_SPEED,
                z: HIP_Z,
                pitch: 0.0,
            },
            Kind::WalkSupport => {
                let v = if t < 2.0 { 0.0 } else { SUPPORT_SPEED };
                TrunkReference {
                    x: v * (t - 2.0).max(0.0),
                    vx: v,
                    z: HIP_Z,
                    pitch: 0.0,
                }
            }
            Kind::SitToStand => {
                let (_, pitch, x) = sit_to_stand(t);
                TrunkReference {
                    x,
                    vx: 0.0,
                    z: HIP_Z,
                    pitch,
                }
            }
            Kind::Stairs => {
                let s = self.stairs.unwrap_or_default();
                let (_, x, z) = stairs_plan(t, &s, None);
                let (_, x2, _) = stairs_plan(t + 0.01, &s, None);
                TrunkReference {
                    x,
                    vx: (x2 - x) / 0.01,
                    z,
                    pitch: STAIR_PITCH,
                }
            }
        }
    }
}

/// Gait cycle of the walk, s.
pub const WALK_PERIOD: f32 = 1.1;
/// Forward speed of the walk, m/s (step length ≈ 0.5 m per half cycle).
pub const WALK_SPEED: f32 = 0.85;
/// Gait cycle of the walking-support scenario, s.
pub const SUPPORT_PERIOD: f32 = 1.8;
/// Forward speed of the walking-support scenario, m/s.
pub const SUPPORT_SPEED: f32 = 0.4;
/// Stride time on the stairs, s.
pub const STAIR_PERIOD: f32 = 2.2;
/// Where the first riser stands, m ahead of the start.
pub const STAIR_START: f32 = 0.30;

/// Periodic bump centred at phase `c` with width `w` (both in cycles).
fn bump(phase: f32, c: f32, w: f32) -> f32 {
    let mut d = phase - c;
    d -= d.round();
    (-0.5 * (d / w) * (d / w)).exp()
}

/// Walking kinematics, both legs (right leg half a cycle behind the left). `phase0` shifts the
/// start within the cycle.
pub fn walk_reference(t: f32, period: f32, phase0: f32) -> Reference {
    let leg = |phase: f32| -> (f32, f32) {
        let hip = 0.14 + 0.31 * (TAU * phase - 0.35).cos();
        let knee = 0.05 + 0.22 * bump(phase, 0.15, 0.07) + 0.95 * bump(phase, 0.72, 0.11);
        (hip, knee)
    };
    let p = (t / period + phase0).rem_euclid(1.0);
    let (lh, lk) = leg(p);
    let (rh, rk) = leg((p + 0.5).rem_euclid(1.0));
    Reference {
        angle: [lh, lk, rh, rk],
        velocity: [0.0; JOINTS],
    }
}

/// Smooth 0→1 over `[t0, t1]`.
fn smooth(t: f32, t0: f32, t1: f32) -> f32 {
    if t <= t0 {
        0.0
    } else if t >= t1 {
        1.0
    } else {
        0.5 - 0.5 * (PI * (t - t0) / (t1 - t0)).cos()
    }
}

/// Sit-to-stand: sit 0.8 s, lean the trunk forward 0.8 s, rise 1.4 s, stand. Returns the joint
/// angles, trunk pitch and pelvis forward guidance. The shank is kept vertical (knee = hip −
/// pitch, feet flat) until the last part of the rise.
fn sit_to_stand(t: f32) -> ([f32; JOINTS], f32, f32) {
    let lean = smooth(t, 0.8, 1.6);
    let rise = smooth(t, 1.6, 3.0);
    let pitch = 0.55 * lean * (1.0 - rise);
    let knee = FRAC_PI_2 * (1.0 - rise);
    let hip = knee + pitch;
    // The pelvis moves from above the seat to above the feet (the knee is 0.43 m ahead).
    let x = 0.33 * smooth(t, 0.9, 2.6);
    ([hip, knee, hip, knee], pitch, x)
}

/// Trunk lean on the stairs, rad.
const STAIR_PITCH: f32 = 0.1;
/// Thigh and shank lengths (Winter, Table 4.1, for 1.75 m), m, and the ankle height.
const THIGH: f32 = 0.4287;
const SHANK: f32 = 0.4305;
const ANKLE: f32 = 0.0683;

/// Hip and knee angles that put the ankle at `(dx, dz)` from the hip (dz < 0) with the trunk
/// at `pitch`: two-link inverse kinematics, knee flexed backward (conventions.md signs).
fn leg_ik(dx: f32, dz: f32, pitch: f32) -> (f32, f32) {
    let d = (dx * dx + dz * dz).sqrt().clamp(0.2, THIGH + SHANK - 1e-3);
    let cos_knee = (THIGH * THIGH + SHANK * SHANK - d * d) / (2.0 * THIGH * SHANK);
    let knee = PI - cos_knee.clamp(-1.0, 1.0).acos();
    let cos_a = (THIGH * THIGH + d * d - SHANK * SHANK) / (2.0 * THIGH * d);
    let thigh = dx.atan2(-dz) + cos_a.clamp(-1.0, 1.0).acos();
    (thigh + pitch, knee)
}

/// Stair ascent, step over step, planned in the world and turned into joint angles by inverse
/// kinematics: each half stride one foot swings up two treads (the first ones one and two)
/// while the other leg, on its tread, extends and lifts the body; the pelvis goes from above one
/// tread to above the next. Returns the joint angles and the pelvis's planned (x, z).
fn stairs_plan(
    t: f32,
    s: &StairSpec,
    actual: Option<([f32; 2], f32)>,
) -> ([f32; JOINTS], f32, f32) {
    let t0 = 1.0;
    let half = 0.5 * STAIR_PERIOD;
    // Ankle x on tread i (i = -1 is the floor at the start), and the tread's height.
    let foot_x = |i: i32| {
        if i < 0 {
            0.0
        } else {
            STAIR_START + s.step_depth * i as f32 + 0.09
        }
    };
    let top = |i: i32| {
        if i < 0 {
            0.0
        } else {
            s.step_height * (i + 1) as f32
        }
    };
    let last = s.steps as i32 - 1;
    // Which tread each foot is on after n half strides: left lands on 0, 2, 4…, right on 1, 3…
    let tread = |leg: usize, n: i32| -> i32 {
        let k = if leg == 0 {
            (n + 1) / 2 * 2 - 2
        } else {
            n / 2 * 2 - 1
        };
        k.clamp(-1, last)
    };
    let u = ((t - t0) / half).max(0.0);
    let n = u.floor() as i32; // half strides completed
    let f = u - n as f32; // progress within this one
    // Pelvis waypoints: after half stride n it stands over the tread the stance foot is on.
    let pelvis_at = |n: i32| -> (f32, f32) {
        if n <= 0 {
            return (0.0, HIP_Z - 0.005);
        }
        let stance = if n % 2 == 1 { tread(0, n) } else { tread(1, n) };
        (foot_x(stance) + 0.02, top(stance) + HIP_Z - 0.03)
    };
    let (pa, pb) = (pelvis_at(n), pelvis_at(n + 1));
    let w = smooth(f, 0.0, 1.0);
    let (px, pz) = (pa.0 + (pb.0 - pa.0) * w, pa.1 + (pb.1 - pa.1) * w);
    let mut angles = [0.0; JOINTS];
    for leg in 0..2 {
        let swinging = t >= t0 && (n % 2 == 0) == (leg == 0);
        let (from, to) = (tread(leg, n), tread(leg, n + 1));
        let (ax, az) = if swinging && to != from {
            // Swing in the first 60 % of the half stride: up first, then forward.
            let sw = (f / 0.6).min(1.0);
            let x = foot_x(from) + (foot_x(to) - foot_x(from)) * smooth(sw, 0.2, 1.0);
            let z =
                top(from) + (top(to) - top(from)) * smooth(sw, 0.0, 0.6) + 0.05 * (PI * sw).sin();
            (x, z)
        } else {
            let i = if swinging { to } else { tread(leg, n) };
            (foot_x(i), top(i))
        };
        let (hx, hz, pitch) = match actual {
            Some((p, pitch)) if swinging => (p[0], p[1], pitch),
            _ => (px, pz, STAIR_PITCH),
        };
        let (hip, knee) = leg_ik(ax - hx, az + ANKLE - hz, pitch);
        angles[2 * leg] = hip;
        angles[2 * leg + 1] = knee;
    }
    (angles, px, pz)
}

/// Pelvis height of the planned walk, m (legs slightly flexed so both reach the floor in
/// double support).
const WALK_PELVIS_Z: f32 = 0.87;
/// Share of the gait cycle a foot is on the floor (normal walking: 60 %).
const WALK_STANCE: f32 = 0.6;
/// How far ahead of the pelvis the heel lands, m.
const WALK_HEEL_AHEAD: f32 = 0.22;
/// Swing-foot clearance, m.
const WALK_CLEARANCE: f32 = 0.08;
/// The foot's contact spheres relative to the ankle (URDF `*_heel`, `*_toe`): forward offsets,
/// the common height offset, the radius.
const HEEL_X: f32 = -0.0665;
const TOE_X: f32 = 0.1995;
const SPHERE_Z: f32 = -0.0483;
const SPHERE_R: f32 = 0.02;

/// Ankle position of a stance foot whose heel sphere landed at `heel_x`, with the shank (and,
/// the ankle being rigid, the foot) pitched by `beta` (> 0: ankle behind the knee, toe down):
/// the foot rocks on the heel sphere before foot-flat and on the toe sphere after.
fn rocker_ankle(heel_x: f32, beta: f32) -> (f32, f32) {
    let (sb, cb) = beta.sin_cos();
    let (cx, pivot_x) = if beta < 0.0 {
        (HEEL_X, heel_x)
    } else {
        (TOE_X, heel_x + TOE_X - HEEL_X)
    };
    let ox = cb * cx + sb * SPHERE_Z;
    let oz = -sb * cx + cb * SPHERE_Z;
    (pivot_x - ox, SPHERE_R - oz)
}

/// Hip and knee angles of a stance leg (pelvis at `(px, pz)`, trunk at `pitch`) whose heel
/// landed at `heel_x`: inverse kinematics to the rocker's ankle, which depends on the shank's
/// pitch, so a few fixed-point iterations.
fn stance_leg(px: f32, pz: f32, pitch: f32, heel_x: f32) -> (f32, f32) {
    let mut beta = 0.0;
    let mut out = (0.0, 0.0);
    for _ in 0..6 {
        let (ax, az) = rocker_ankle(heel_x, beta);
        out = leg_ik(ax - px, az - pz, pitch);
        // Shank angle from the vertical, ankle forward positive: thigh − knee.
        beta = -(out.0 - pitch - out.1);
    }
    out
}

/// Level walking planned in the world, the way the stairs are: the pelvis moves at
/// [`WALK_SPEED`] at constant height; each foot lands [`WALK_HEEL_AHEAD`] ahead of the pelvis,
/// stays on the floor for [`WALK_STANCE`] of the cycle rocking heel-to-toe (rigid ankle), and
/// swings to its next landing; joint angles by inverse kinematics, so both legs agree with the
/// floor in double support. Left heel strike at t = 0, right half a cycle later.
fn walk_plan(t: f32) -> [f32; JOINTS] {
    let period = WALK_PERIOD;
    let pelvis = |t: f32| WALK_SPEED * t;
    let heel_at = |strike: f32| pelvis(strike) + WALK_HEEL_AHEAD;
    let mut angles = [0.0; JOINTS];
    for leg in 0..2 {
        let p = (t / period + 0.5 * leg as f32).rem_euclid(1.0);
        let (hip, knee) = if p < WALK_STANCE {
            stance_leg(pelvis(t), WALK_PELVIS_Z, 0.0, heel_at(t - p * period))
        } else {
            let lift = t - (p - WALK_STANCE) * period;
            let land = t + (1.0 - p) * period;
            let heel_lift = heel_at(lift - WALK_STANCE * period);
            let (h0, k0) = stance_leg(pelvis(lift), WALK_PELVIS_Z, 0.0, heel_lift);
            let a0 = ankle_of(pelvis(lift), WALK_PELVIS_Z, h0, k0);
            let (h1, k1) = stance_leg(pelvis(land), WALK_PELVIS_Z, 0.0, heel_at(land));
            let a1 = ankle_of(pelvis(land), WALK_PELVIS_Z, h1, k1);
            let sw = (p - WALK_STANCE) / (1.0 - WALK_STANCE);
            let x = a0.0 + (a1.0 - a0.0) * smooth(sw, 0.0, 1.0);
            // The foot arrives at the floor with zero vertical velocity (both terms have zero
            // slope at the ends of the swing), as a human heel does. With a `sin(π sw)`
            // clearance the plan still moved it down at ≈ 0.6 m/s at contact: the heel sphere
            // touched for only ≈ 20–40 ms at 100–190 N before the foot went on to its toe, so
            // the other leg's 2 -> 1 transition (heel FRF > 180 N, seed 000 §3.3.1) missed
            // every other step.
            let lift_then_lower = WALK_CLEARANCE * (PI * sw).sin().powi(2);
            let z = a0.1 + (a1.1 - a0.1) * smooth(sw, 0.0, 1.0) + lift_then_lower;
            leg_ik(x - pelvis(t), z - WALK_PELVIS_Z, 0.0)
        };
        angles[2 * leg] = hip;
        angles[2 * leg + 1] = knee;
    }
    angles
}

/// Ankle position of a leg at `(hip, knee)` with the pelvis at `(px, pz)`, trunk upright.
fn ankle_of(px: f32, pz: f32, hip: f32, knee: f32) -> (f32, f32) {
    (
        px + THIGH * hip.sin() + SHANK * (hip - knee).sin(),
        pz - THIGH * hip.cos() - SHANK * (hip - knee).cos(),
    )
}

/// The knee's offset from hanging for the seated swings, rad (flexion positive).
fn knee_swing_offset(v: KneeSwing, t: f32) -> f32 {
    match v {
        KneeSwing::Free => -0.5 * (TAU * 1.0 * t).sin() * smooth(t, 0.0, 1.0),
        KneeSwing::Identify => {
            // 6 s at each of 0.33, 0.67 and 1.33 Hz (seed 000 §2.3), smoothly faded in.
            let f = if t < 6.0 {
                0.33
            } else if t < 12.0 {
                0.67
            } else {
                1.33
            };
            let local = t % 6.0;
            -0.5 * (TAU * f * local).sin() * smooth(local, 0.0, 0.5)
        }
        KneeSwing::Race(_) => 0.0,
    }
}
