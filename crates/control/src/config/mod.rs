//! Controller configuration: plain data, seed values by default, validated once.
//!
//! Every threshold, torque, gain, limit, ramp and reference table the controller uses lives
//! here, so a subject profile (TOML, read by `exo-profile`) can change any of them. Durations
//! are counted in ticks of [`crate::DT`] (1 ms), because the controller never reads a clock.
//! [`Config::validate`] checks every rule once, before a [`crate::Controller`] exists; a broken
//! rule is a [`ConfigError`] naming the field, the value and what is allowed.

mod error;
mod validate;

pub use error::{Allowed, Bound, ConfigError, ConfigErrorKind, Field};
pub(crate) use error::{check_condition, check_finite, check_finite_each, check_range};
pub use validate::{
    MAX_ASSIST_TICKS, MAX_BODY_MASS, MAX_STALE_TICKS, MIN_BODY_MASS, RATE_CEILING, TORQUE_CEILING,
};

use crate::compensation::CompensationConfig;
use crate::gait::GaitTable;
use exo_frames::{JOINTS, LEGS, SensorLimits};

/// Everything the controller needs to know, as plain data.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Config {
    /// The exoskeleton's hardware facts the controller depends on.
    pub device: DeviceConfig,
    /// The wearer's facts the defaults scale with.
    pub wearer: WearerConfig,
    /// Sensor ranges beyond which a reading is invalid.
    pub sensors: SensorLimits,
    /// Joint-level compensation (impedance, admittance, inertia compensation).
    pub compensation: CompensationConfig,
    /// Debounce / hysteresis rule for every threshold transition (see [`crate::debounce`]).
    pub debounce: DebounceConfig,
    /// Ramp of the rectangular assist torques (see [`crate::ramp`]).
    pub ramp: RampConfig,
    /// HAL-3 walking (seed 000 §3.3.1, §4.2.1).
    pub walk: WalkConfig,
    /// HAL-3 standing up (seed 000 §3.3.2, §4.2.2).
    pub stand_up: StandUpConfig,
    /// HAL-3 going up stairs (seed 000 §3.3.3, §4.2.3).
    pub stairs: StairsConfig,
    /// HAL-5 intention-based walking support (seed 001 §4.2–4.3, §5.1).
    pub walk_support: WalkSupportConfig,
    /// Reference gait table tracked in the walking-support swing phase.
    pub gait: GaitTable,
    /// Safety envelope applied after every controller.
    pub safety: SafetyConfig,
}

/// Where the joint torque sensor sits, which decides the stability bound of emulated inertia
/// compensation (Aguirre-Ollinger et al. 2010, eq (13), and docs/control/stability.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TorqueSensorLocation {
    /// Between the drive and the exoskeleton arm, as in Aguirre-Ollinger et al. 2010: the
    /// sensor sees the wearer and the arm; the looser bound.
    DriveSide,
    /// At the cuff, between the arm and the wearer's limb: the sensor sees only the wearer; the
    /// tighter bound, and the conservative default.
    #[default]
    Cuff,
}

impl TorqueSensorLocation {
    /// Snake-case name, as in profiles and logs.
    pub const fn name(self) -> &'static str {
        match self {
            TorqueSensorLocation::DriveSide => "drive_side",
            TorqueSensorLocation::Cuff => "cuff",
        }
    }
}

/// The exoskeleton's hardware facts the controller depends on.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DeviceConfig {
    /// Where the joint torque sensors sit (all four joints alike).
    pub torque_sensor: TorqueSensorLocation,
}

/// Body mass of the reference subject, kg, for which the default FRF thresholds are the papers'
/// numbers. Kawamoto & Sankai 2005 give no subject mass; 640 N on the forefoot in push-off is
/// 0.93 body weight for 70 kg, just below the normative forefoot push-off peak of 1.0–1.3 body
/// weight (Winter 2009, Perry 2010), and 70 kg is the reference body of Winter's anthropometric
/// tables (docs/safety/hazards.md, "FRF thresholds").
pub const REFERENCE_BODY_MASS: f32 = 70.0;

/// The wearer's facts that the defaults scale with.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WearerConfig {
    /// Body mass, kg. A profile that gives it and leaves an FRF threshold out gets that
    /// threshold scaled from [`REFERENCE_BODY_MASS`] ([`Config::for_body_mass`]).
    pub body_mass: f32,
}

impl Default for WearerConfig {
    fn default() -> Self {
        Self {
            body_mass: REFERENCE_BODY_MASS,
        }
    }
}

impl Config {
    /// The defaults for a wearer of `body_mass` kg: every load-level FRF threshold (walking,
    /// standing up, stairs) scaled by `body_mass / REFERENCE_BODY_MASS`, so each fires at the
    /// same fraction of body weight as the papers' thresholds do for the reference subject. The
    /// walking-support contact thresholds α, β (50 N) detect touch and release, not a load
    /// level, and stay fixed. A mass outside the valid range is kept as given, so that
    /// [`Config::validate`] reports it.
    pub fn for_body_mass(body_mass: f32) -> Self {
        let mut c = Config::default();
        c.wearer.body_mass = body_mass;
        let valid = (MIN_BODY_MASS..=MAX_BODY_MASS).contains(&body_mass);
        if valid {
            let k = body_mass / REFERENCE_BODY_MASS;
            c.walk.front_threshold *= k;
            c.walk.rear_threshold *= k;
            c.stand_up.rear_threshold *= k;
            c.stand_up.v_max *= k;
            c.stairs.other_front_threshold *= k;
            c.stairs.own_front_threshold *= k;
        }
        c
    }
}

/// The debounce and hysteresis rule shared by every FRF and angle threshold.
///
/// A threshold condition must hold for `ticks` consecutive ticks before its transition fires.
/// Cyclic transitions (walking, stairs, the toe-off of walking support) are additionally
/// *armed* only after the signal has been on the far side of the threshold by more than the
/// hysteresis band since the phase was entered, so a signal that stays above a threshold
/// cannot fire the same transition again and again (see `docs/control/state-machines.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DebounceConfig {
    /// Consecutive ticks a condition must hold, ≥ 1 (1 = no debounce).
    pub ticks: u16,
    /// Hysteresis band of FRF thresholds, N.
    pub frf_hysteresis: f32,
    /// Hysteresis band of angle thresholds, rad.
    pub angle_hysteresis: f32,
}

impl Default for DebounceConfig {
    fn default() -> Self {
        Self {
            ticks: 5,
            frf_hysteresis: 20.0,
            angle_hysteresis: 0.02,
        }
    }
}

/// The ramp that turns each rectangular assist step into a linear slope.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RampConfig {
    /// Ticks a change of assist torque takes, ≥ 1 (50 = 50 ms).
    pub assist_ticks: u16,
}

impl Default for RampConfig {
    fn default() -> Self {
        Self { assist_ticks: 50 }
    }
}

/// HAL-3 walking: two phases per leg, timed by the other foot (seed 000 §3.3.1, Fig. 6a, 7a).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WalkConfig {
    /// V_lf / V_rf: other foot's front FRF for phase 1 → 2, N (seed §4.2.1: 640 N).
    pub front_threshold: f32,
    /// V_lr / V_rr: other foot's rear FRF for phase 2 → 1, N (seed §4.2.1: 180 N).
    pub rear_threshold: f32,
    /// Hip assist magnitude in phases 1 (flexion) and 2 (extension), N m (seed §4.2.1: 8).
    pub hip_assist: f32,
    /// A phase lasting longer than this ends the sequence (both legs idle), ticks.
    pub phase_timeout_ticks: u32,
}

impl Default for WalkConfig {
    fn default() -> Self {
        Self {
            front_threshold: 640.0,
            rear_threshold: 180.0,
            hip_assist: 8.0,
            phase_timeout_ticks: 2000,
        }
    }
}

/// HAL-3 standing up: four phases (seed 000 §3.3.2, Fig. 6b, 7b).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StandUpConfig {
    /// V_r: rear FRF of the right foot for phase 1 → 2, N (seed §4.2.2: 60 N).
    pub rear_threshold: f32,
    /// V_max: the largest rear FRF of an unassisted stand-up, N (350 N / 0.8).
    pub v_max: f32,
    /// Fraction of V_max that shifts phase 2 → 3 (seed §3.3.2: 80 %).
    pub v_max_ratio: f32,
    /// V_th: the right hip angle below which phase 3 → 4, rad (seed §4.2.2: 0.1 rad).
    pub hip_threshold: f32,
    /// Hip assist magnitude in phases 2 and 3, N m (seed §4.2.2: 24).
    pub hip_assist: f32,
    /// Knee assist magnitude in phases 2 and 3, N m (seed §4.2.2: 24).
    pub knee_assist: f32,
    /// Phase 2 or 3 lasting longer than this returns to phase 1 (the wearer sat back), ticks.
    pub phase_timeout_ticks: u32,
}

impl StandUpConfig {
    /// The phase 2 → 3 threshold, `v_max_ratio · v_max` (350 N by default).
    pub fn peak_threshold(&self) -> f32 {
        self.v_max_ratio * self.v_max
    }
}

impl Default for StandUpConfig {
    fn default() -> Self {
        Self {
            rear_threshold: 60.0,
            v_max: 437.5,
            v_max_ratio: 0.8,
            hip_threshold: 0.1,
            hip_assist: 24.0,
            knee_assist: 24.0,
            phase_timeout_ticks: 5000,
        }
    }
}

/// HAL-3 going up stairs: three phases per leg (seed 000 §3.3.3, Fig. 6c, 7c).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StairsConfig {
    /// V_lf: the other foot's front FRF that starts phase 1, N (seed §4.2.3: 160 N).
    pub other_front_threshold: f32,
    /// V_th: own hip angle for phase 1 → 2, rad (seed §4.2.3: 0.9 rad).
    pub hip_threshold: f32,
    /// V_rf: own front FRF for phase 2 → 3, N (seed §4.2.3: 160 N).
    pub own_front_threshold: f32,
    /// Hip flexion assist in phase 1, N m (seed §4.2.3: 16).
    pub lift_hip_assist: f32,
    /// Hip extension assist in phase 3, N m (seed §4.2.3: 12).
    pub push_hip_assist: f32,
    /// Knee extension assist in phase 3, N m (seed §4.2.3: 20).
    pub push_knee_assist: f32,
    /// A phase lasting longer than this ends the sequence (both legs idle), ticks.
    pub phase_timeout_ticks: u32,
}

impl Default for StairsConfig {
    fn default() -> Self {
        Self {
            other_front_threshold: 160.0,
            hip_threshold: 0.9,
            own_front_threshold: 160.0,
            lift_hip_assist: 16.0,
            push_hip_assist: 12.0,
            push_knee_assist: 20.0,
            phase_timeout_ticks: 3000,
        }
    }
}

/// PD gains per joint, the diagonals of seed 001 eq (16).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PdGains {
    /// K: angle-error gain per joint, N m/rad (seed 001 appendix: 100).
    pub k: [f32; JOINTS],
    /// K̂: velocity-error gain per joint, N m s/rad (seed 001 appendix: 0.10).
    pub k_hat: [f32; JOINTS],
}

impl Default for PdGains {
    fn default() -> Self {
        Self {
            k: [100.0; JOINTS],
            k_hat: [0.10; JOINTS],
        }
    }
}

/// HAL-5 intention-based walking support (seed 001 §4.2–4.3, §5.1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WalkSupportConfig {
    /// α_*h: heel-on (contact) threshold per foot's heel, N (seed §5.1: 50).
    pub alpha_heel: [f32; LEGS],
    /// α_*t: contact threshold per foot's toe, N (seed §5.1: 50).
    pub alpha_toe: [f32; LEGS],
    /// β_*h: toe-off (release) threshold per foot's heel, N (seed §5.1: 50).
    pub beta_heel: [f32; LEGS],
    /// β_*t: toe-off threshold per foot's toe, N (seed §5.1: 50).
    pub beta_toe: [f32; LEGS],
    /// T_wait of eq (9)–(10), ticks (seed §4.2: 5.0 s).
    pub t_wait_ticks: u32,
    /// Swing span, ticks (seed §5.1: 0.9 s).
    pub swing_ticks: u32,
    /// Ticks over which a new phase's reference blends in from the previous reference.
    pub blend_ticks: u32,
    /// Swing-phase PD gains (eq (11)–(12), (16)).
    pub swing_gains: PdGains,
    /// Landing-phase constant-value control gains.
    pub landing_gains: PdGains,
    /// Support- and standing-phase constant-value control gains.
    pub support_gains: PdGains,
    /// c_*: gains on the reference angle and velocity per joint, eq (17) (1 = the table).
    pub c: [f32; JOINTS],
    /// The constant reference of the support and standing phases per joint, rad ("almost
    /// zero", seed §4.2–4.3).
    pub support_posture: [f32; JOINTS],
}

impl Default for WalkSupportConfig {
    fn default() -> Self {
        Self {
            alpha_heel: [50.0; LEGS],
            alpha_toe: [50.0; LEGS],
            beta_heel: [50.0; LEGS],
            beta_toe: [50.0; LEGS],
            t_wait_ticks: 5000,
            swing_ticks: 900,
            blend_ticks: 150,
            swing_gains: PdGains::default(),
            landing_gains: PdGains::default(),
            support_gains: PdGains::default(),
            c: [1.0; JOINTS],
            support_posture: [0.0; JOINTS],
        }
    }
}

/// The safety envelope (see [`crate::safety`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SafetyConfig {
    /// Largest |commanded torque| per joint, N m.
    pub torque_limit: [f32; JOINTS],
    /// Largest |change of commanded torque| per joint, N m/s (× DT per tick).
    pub rate_limit: [f32; JOINTS],
    /// Anthropometric lower angle limit per joint, rad (inside the mechanical range).
    pub angle_min: [f32; JOINTS],
    /// Anthropometric upper angle limit per joint, rad.
    pub angle_max: [f32; JOINTS],
    /// Width of the band inside each angle limit over which torque toward it fades to 0, rad.
    pub fade_band: f32,
    /// Ticks without a new frame after which the input is stale (safe torque).
    pub stale_ticks: u32,
    /// Consecutive good frames needed to leave the safe torque after a fault.
    pub recovery_frames: u32,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            torque_limit: [40.0; JOINTS],
            rate_limit: [1000.0; JOINTS],
            // Hip: 23° extension … 115° flexion (sitting needs ≈ 1.5 rad); knee: 6° hyper-
            // extension … 126° flexion. Inside SensorLimits::DEFAULT's mechanical stops.
            angle_min: [-0.4, -0.1, -0.4, -0.1],
            angle_max: [2.0, 2.2, 2.0, 2.2],
            fade_band: 0.1,
            stale_ticks: 3,
            recovery_frames: 10,
        }
    }
}
