//! The scenarios: for each task the world, the initial posture, the wearer's reference motion,
//! the stabiliser's share of the body weight, and the task code sent to the controller.
//!
//! Reference trajectories are smooth periodic or piecewise-cosine curves shaped after normal
//! adult kinematics (walking: hip +25° at heel strike to −10° at push-off, knee stance bump
//! 15° and swing peak 60°; sit-to-stand: trunk lean then simultaneous hip and knee extension;
//! stair ascent: hip about 60° and knee about 65° at foot contact, knee 95° in swing). Signs
//! follow docs/conventions.md.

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
                // Seated high enough for the foot to hang free; thighs horizontal on the seat.
                world.pelvis = [0.0, 0.75];
                world.angles = [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2];
                world.blocks.push(Block {
                    center: [0.05, 0.35],
                    half: [0.25, 0.35],
                });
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
                let r = walk_reference(0.0, WALK_PERIOD, 0.0);
                world.angles = r.angle;
                world.pelvis[1] = stance_height(&r.angle);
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
                (free, 12.0)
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
        let angle = |t: f32| self.reference_angle(t);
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
            Kind::Walk => walk_reference(t, WALK_PERIOD, 0.0).angle,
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
            Kind::Stairs => stairs_reference(t),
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
                let v = s.step_depth / (0.5 * STAIR_PERIOD);
                let t0 = 1.0;
                TrunkReference {
                    x: v * (t - t0).max(0.0),
                    vx: if t > t0 { v } else { 0.0 },
                    z: HIP_Z,
                    pitch: 0.1,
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

/// Height of the hip above the floor with a leg in posture `a` standing on its foot.
fn stance_height(a: &[f32; JOINTS]) -> f32 {
    let (thigh, shank) = (0.4287, 0.4305);
    let h = |hip: f32, knee: f32| thigh * hip.cos() + shank * (hip - knee).cos() + 0.0683;
    h(a[0], a[1]).max(h(a[2], a[3]))
}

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

/// Stair ascent, step over step: hip ≈ 60° and knee ≈ 65° at foot contact, both extend in
/// stance to lift the body, knee flexes to ≈ 95° in swing.
fn stairs_reference(t: f32) -> [f32; JOINTS] {
    let t0 = 1.0;
    if t < t0 {
        return [0.0; JOINTS];
    }
    let leg = |phase: f32| -> (f32, f32) {
        // phase 0: foot contact on the next step
        let hip = 0.55 + 0.50 * (TAU * phase).cos() * 0.9 + 0.12 * (2.0 * TAU * phase).sin();
        let knee = 0.15 + 0.95 * bump(phase, 0.0, 0.16) + 0.55 * bump(phase, 0.78, 0.09);
        (hip.max(0.0), knee)
    };
    let ramp = smooth(t, t0, t0 + 0.6);
    let p = ((t - t0) / STAIR_PERIOD).rem_euclid(1.0);
    let (lh, lk) = leg((p + 0.6).rem_euclid(1.0));
    let (rh, rk) = leg((p + 0.1).rem_euclid(1.0));
    [lh * ramp, lk * ramp, rh * ramp, rk * ramp]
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
