//! The sensor model: what the exoskeleton's sensors read of the physics state.
//!
//! - encoders: true exoskeleton joint angle + N(0, 0.0005 rad); tachometers (bits 0–3 of
//!   `velocity_measured`): true velocity + N(0, 0.005 rad/s);
//! - FRF load cells: the heel and forefoot normal contact forces + N(0, 2 N), clipped to the
//!   load cell's 0–1800 N;
//! - joint torque sensors, at the location the controller's configuration names
//!   (`device.torque_sensor`), positive in the joint's positive direction:
//!   - **cuff** (between the exoskeleton arm and the wearer): the torque the wearer applies to
//!     the exoskeleton, from the arm and drive's own dynamics (Lee & Sankai 2005 eq (1)):
//!     `I θ̈ + D θ̇ + C sgn θ̇ − G(θ) − τ_a`, I = link + rotor inertia;
//!   - **drive side** (between the drive and the arm, Aguirre-Ollinger et al. 2010's port S):
//!     the torque the arm and the wearer together apply to the drive,
//!     `τ_cuff − I_arm θ̈ + G(θ) = I_rotor θ̈ + D θ̇ + C sgn θ̇ − τ_a` (the drive's friction
//!     and rotor are on the drive's side of the sensor);
//!
//!   θ̈ is the backward difference of the physics velocity; the whole sum goes through a 50 Hz
//!   first-order low-pass (the sensor's bandwidth), + N(0, 0.05 N m), clipped to ±150 N m.
//!
//! The noise comes from a seeded SplitMix64, so a seed fixes the run.

use crate::body::{ARMATURE, BodyState, DT};
use exo_control::config::TorqueSensorLocation;
use exo_frames::{JOINTS, LEGS, SensorFrame};

/// Deterministic Gaussian noise (SplitMix64 + Box–Muller).
#[derive(Clone, Debug)]
pub struct Noise {
    state: u64,
    on: bool,
}

impl Noise {
    /// Noise from `seed`; `on = false` gives exact readings.
    pub fn new(seed: u64, on: bool) -> Self {
        Self {
            state: seed ^ 0x5eed_0e70,
            on,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A sample of U[0, 1) (whether or not the noise is on: for injected faults' rates).
    pub fn uniform(&mut self) -> f32 {
        ((self.next_u64() >> 40) as f32) / (1u64 << 24) as f32
    }

    /// A sample of N(0, σ²).
    pub fn gauss(&mut self, sigma: f32) -> f32 {
        if !self.on {
            return 0.0;
        }
        let u1 = ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let u2 = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (sigma as f64 * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
    }
}

/// Sensor noise levels: encoder 0.0005 rad, tachometer 0.005 rad/s, torque sensor 0.05 N m,
/// FRF 2 N (σ).
const NOISE: [f32; 4] = [0.0005, 0.005, 0.05, 2.0];
/// Range of the FRF load cells, N: they saturate there.
const FRF_RANGE: f32 = 1800.0;
/// Range of the joint torque sensors, N m.
const TORQUE_SENSOR_RANGE: f32 = 150.0;
/// Low-pass coefficient of the torque sensor model, 50 Hz at 1 kHz.
const SENSOR_ALPHA: f32 = 0.2391;

/// The exoskeleton's own joint dynamics, as the torque-sensor model needs them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExoDynamics {
    /// Link (arm) inertia about each joint, kg m²; for the knee the shank link's 0.1238 (with
    /// the armature, Lee & Sankai 2005 Table 1's I = 0.17); the hip's coupling to the moving
    /// knee is left out.
    pub arm_inertia: [f32; JOINTS],
    /// Reflected rotor inertia, kg m².
    pub rotor_inertia: [f32; JOINTS],
    /// Viscous coefficient, N m s/rad.
    pub damping: [f32; JOINTS],
    /// Coulomb friction, N m.
    pub coulomb: [f32; JOINTS],
}

impl ExoDynamics {
    /// The shipped exoskeleton, or nothing when it is not worn.
    pub fn new(worn: bool, damping: [f32; JOINTS], coulomb: [f32; JOINTS]) -> Self {
        if worn {
            Self {
                arm_inertia: [0.17 - ARMATURE[0]; JOINTS],
                rotor_inertia: ARMATURE,
                damping,
                coulomb,
            }
        } else {
            Self {
                arm_inertia: [0.0; JOINTS],
                rotor_inertia: [0.0; JOINTS],
                damping: [0.0; JOINTS],
                coulomb: [0.0; JOINTS],
            }
        }
    }
}

/// The sensor model's state.
#[derive(Clone, Debug)]
pub struct SensorModel {
    noise: Noise,
    location: TorqueSensorLocation,
    exo: ExoDynamics,
    previous_velocity: [f32; JOINTS],
    sensed: [f32; JOINTS],
    task: u8,
}

/// Sign with a ±0.01 rad/s linear zone (the Coulomb term of the torque-sensor model).
fn smooth_sign(v: f32) -> f32 {
    (v / 0.01).clamp(-1.0, 1.0)
}

impl SensorModel {
    /// A sensor model.
    pub fn new(noise: Noise, location: TorqueSensorLocation, exo: ExoDynamics, task: u8) -> Self {
        Self {
            noise,
            location,
            exo,
            previous_velocity: [0.0; JOINTS],
            sensed: [0.0; JOINTS],
            task,
        }
    }

    /// The sensor frame of tick `k` from the state at its start, with the actuator torque
    /// applied during the previous tick.
    pub fn read(&mut self, k: u64, st: &BodyState, last_actuator: &[f32; JOINTS]) -> SensorFrame {
        let mut f = SensorFrame {
            seq: k,
            tick: k,
            task: self.task,
            velocity_measured: 0x0f,
            ..SensorFrame::default()
        };
        let e = &self.exo;
        for j in 0..JOINTS {
            let v = st.exo_velocity[j];
            let acc = (v - self.previous_velocity[j]) / DT;
            let drive = e.rotor_inertia[j] * acc + e.damping[j] * v + e.coulomb[j] * smooth_sign(v)
                - last_actuator[j];
            let torque = match self.location {
                TorqueSensorLocation::Cuff => drive + e.arm_inertia[j] * acc - st.exo_gravity[j],
                TorqueSensorLocation::DriveSide => drive,
            };
            self.sensed[j] += (torque - self.sensed[j]) * SENSOR_ALPHA;
            f.angle[j] = st.exo_angle[j] + self.noise.gauss(NOISE[0]);
            f.velocity[j] = v + self.noise.gauss(NOISE[1]);
            f.interaction_torque[j] = (self.sensed[j] + self.noise.gauss(NOISE[2]))
                .clamp(-TORQUE_SENSOR_RANGE, TORQUE_SENSOR_RANGE);
        }
        self.previous_velocity = st.exo_velocity;
        for leg in 0..LEGS {
            f.frf_heel[leg] = (st.heel[leg] + self.noise.gauss(NOISE[3])).clamp(0.0, FRF_RANGE);
            f.frf_toe[leg] = (st.toe[leg] + self.noise.gauss(NOISE[3])).clamp(0.0, FRF_RANGE);
        }
        f
    }

    /// The exoskeleton's passive joint torque acting (friction and gravity), N m.
    pub fn exo_passive(&self, st: &BodyState) -> [f32; JOINTS] {
        let mut out = [0.0; JOINTS];
        for j in 0..JOINTS {
            let v = st.exo_velocity[j];
            out[j] =
                -self.exo.damping[j] * v - self.exo.coulomb[j] * smooth_sign(v) + st.exo_gravity[j];
        }
        out
    }
}
