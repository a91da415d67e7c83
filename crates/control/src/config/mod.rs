//! Controller configuration: plain data, the papers' values by default, validated once.
//!
//! Every threshold, torque, gain, limit, ramp and reference table the controller uses lives
//! here, so a subject profile (TOML, read by `exo-profile`) can change any of them. Durations
//! are counted in ticks of [`crate::DT`] (1 ms), because the controller never reads a clock.
//! [`Config::validate`] checks every rule once, before a [`crate::Controller`] exists; a broken
//! rule is a [`ConfigError`] naming the field, the value and what is allowed.

mod error;
pub mod params;
mod safety;
mod sequences;
mod validate;

pub use error::{Allowed, Bound, ConfigError, ConfigErrorKind, Field};
pub(crate) use error::{check_condition, check_finite, check_finite_each, check_range};
pub use safety::{MonitorConfig, PlausibilityConfig, SafetyConfig};
pub use sequences::{
    DEFAULT_PD_STIFFNESS, DESIGN_DAMPING_RATIO, EXO_SEGMENT_INERTIA, MIN_DAMPING_RATIO, PdGains,
    REFERENCE_LIMB_INERTIA, StairsConfig, StandUpConfig, WalkConfig, WalkSupportConfig,
};
pub use validate::{
    MAX_ASSIST_TICKS, MAX_BODY_MASS, MAX_PLAUSIBILITY_FRAMES, MAX_STALE_TICKS, MIN_BODY_MASS,
    RATE_CEILING, TORQUE_CEILING,
};

use crate::compensation::CompensationConfig;
use crate::gait::GaitTable;
use exo_frames::SensorLimits;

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
    /// HAL-3 walking (Kawamoto & Sankai 2005 §3.3.1, §4.2.1).
    pub walk: WalkConfig,
    /// HAL-3 standing up (Kawamoto & Sankai 2005 §3.3.2, §4.2.2).
    pub stand_up: StandUpConfig,
    /// HAL-3 going up stairs (Kawamoto & Sankai 2005 §3.3.3, §4.2.3).
    pub stairs: StairsConfig,
    /// HAL-5 intention-based walking support (Suzuki et al. 2007 §4.2–4.3, §5.1).
    pub walk_support: WalkSupportConfig,
    /// Reference gait table tracked in the walking-support swing phase.
    pub gait: GaitTable,
    /// Safety envelope applied after every controller.
    pub safety: SafetyConfig,
    /// The independent safety monitor run after the envelope.
    pub monitor: MonitorConfig,
    /// Plausibility checks of readings that are valid one by one (stuck, frozen).
    pub plausibility: PlausibilityConfig,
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
/// numbers. Kawamoto & Sankai 2005 give no subject mass. A threshold must be crossed reliably
/// in every step, so `exo design calibrate` puts the walking front threshold at 80 % of the
/// subject's forefoot push-off peak, which is about 1.0 body weight (Perry 2010); 640 N is that
/// for 80 kg (0.82 body weight), and the other thresholds follow the same rules
/// (docs/safety/hazards.md, H-WALK-2; docs/control/design-tools.md).
pub const REFERENCE_BODY_MASS: f32 = 80.0;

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
    /// The defaults for a wearer of `body_mass` kg (H-CONFIG-2): every load-level FRF threshold
    /// (walking,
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
            c.monitor.standing_load *= k;
            let p = &mut c.walk_support;
            p.limb_inertia = WalkSupportConfig::limb_inertia_for(body_mass);
            let gains = PdGains::for_damping_ratio(
                DEFAULT_PD_STIFFNESS,
                DESIGN_DAMPING_RATIO,
                &p.limb_inertia,
            );
            p.swing_gains = gains;
            p.landing_gains = gains;
            p.support_gains = gains;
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
