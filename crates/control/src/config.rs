//! Controller configuration: plain data, seed values by default, validated once.
//!
//! Every threshold, torque, gain, limit, ramp and reference table the controller uses lives
//! here, so a subject profile (TOML, read by `exo-profile`) can change any of them. Durations
//! are counted in ticks of [`crate::DT`] (1 ms), because the controller never reads a clock.
//! [`Config::validate`] checks every rule once, before a [`crate::Controller`] exists; each rule
//! has its own [`ConfigError`] variant so a profile error names exactly what is wrong.

use crate::compensation::{CompensationConfig, CompensationConfigError};
use crate::gait::GaitTable;
use exo_frames::{JOINTS, LEGS, SensorLimits};

/// Everything the controller needs to know, as plain data.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Config {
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

/// A configuration value that is out of range or inconsistent: one variant per rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ConfigError {
    /// A compensation parameter is bad.
    Compensation(CompensationConfigError) = 0,
    /// A value is NaN or infinite.
    NotFinite = 1,
    /// `sensors`: a minimum is not below its maximum.
    SensorLimitsInverted = 2,
    /// `debounce.ticks` is 0.
    DebounceZero = 3,
    /// A hysteresis band is negative.
    HysteresisNegative = 4,
    /// `ramp.assist_ticks` is 0.
    RampZero = 5,
    /// An FRF threshold is not inside (0, sensors.frf_max).
    FrfThresholdOutOfRange = 6,
    /// An assist torque magnitude is negative.
    AssistNegative = 7,
    /// An assist torque magnitude exceeds the joint's torque limit.
    AssistAboveLimit = 8,
    /// A phase timeout is 0.
    TimeoutZero = 9,
    /// Stand up: V_r is not below `v_max_ratio · v_max` (phases 2 and 3 would coincide).
    StandUpThresholdsOutOfOrder = 10,
    /// Stand up: `v_max_ratio` is not in (0, 1].
    StandUpRatioOutOfRange = 11,
    /// A hip angle threshold lies outside the anthropometric range.
    AngleThresholdOutOfRange = 12,
    /// Walking support: a contact threshold α is below its release threshold β.
    SupportThresholdsOutOfOrder = 13,
    /// Walking support: `swing_ticks`, `t_wait_ticks` or `blend_ticks` is 0.
    SupportDurationZero = 14,
    /// Walking support: T_wait is not longer than the swing span.
    WaitShorterThanSwing = 15,
    /// A PD gain is negative.
    GainNegative = 16,
    /// Walking support: a reference gain c is not positive.
    ReferenceGainNotPositive = 17,
    /// The support posture lies outside the anthropometric range.
    PostureOutOfRange = 18,
    /// The gait table leaves the anthropometric range.
    GaitTableOutOfRange = 19,
    /// The swing segment is not 0 ≤ start < end ≤ 1.
    SwingSegmentInvalid = 20,
    /// A torque limit is not positive.
    TorqueLimitNotPositive = 21,
    /// A torque-rate limit is not positive.
    RateLimitNotPositive = 22,
    /// An anthropometric minimum is not below its maximum.
    AngleLimitsInverted = 23,
    /// An anthropometric limit lies outside the mechanical (sensor) range.
    AngleLimitsOutsideMechanical = 24,
    /// The fade band is negative or wider than half a joint's range.
    FadeBandOutOfRange = 25,
    /// `safety.stale_ticks` is 0.
    StaleTicksZero = 26,
    /// `safety.recovery_frames` is 0.
    RecoveryFramesZero = 27,
}

fn check(ok: bool, error: ConfigError) -> Result<(), ConfigError> {
    if ok { Ok(()) } else { Err(error) }
}

fn all_finite(values: &[f32]) -> bool {
    values.iter().all(|v| v.is_finite())
}

impl Config {
    /// Checks every value; a [`crate::Controller`] is only built from a valid configuration.
    /// Returns the first rule broken, in the order of the fields.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_finite()?;
        self.validate_sensors()?;
        self.compensation
            .validate()
            .map_err(ConfigError::Compensation)?;
        let d = &self.debounce;
        check(d.ticks >= 1, ConfigError::DebounceZero)?;
        check(
            d.frf_hysteresis >= 0.0 && d.angle_hysteresis >= 0.0,
            ConfigError::HysteresisNegative,
        )?;
        check(self.ramp.assist_ticks >= 1, ConfigError::RampZero)?;
        self.validate_safety()?;
        self.validate_walk()?;
        self.validate_stand_up()?;
        self.validate_stairs()?;
        self.validate_walk_support()?;
        self.validate_gait()
    }

    fn validate_finite(&self) -> Result<(), ConfigError> {
        let s = &self.sensors;
        let w = &self.walk;
        let u = &self.stand_up;
        let t = &self.stairs;
        let p = &self.walk_support;
        let y = &self.safety;
        let scalars = [
            s.velocity_max,
            s.interaction_torque_max,
            s.frf_min,
            s.frf_max,
            self.debounce.frf_hysteresis,
            self.debounce.angle_hysteresis,
            w.front_threshold,
            w.rear_threshold,
            w.hip_assist,
            u.rear_threshold,
            u.v_max,
            u.v_max_ratio,
            u.hip_threshold,
            u.hip_assist,
            u.knee_assist,
            t.other_front_threshold,
            t.hip_threshold,
            t.own_front_threshold,
            t.lift_hip_assist,
            t.push_hip_assist,
            t.push_knee_assist,
            self.gait.swing_start,
            self.gait.swing_end,
            y.fade_band,
        ];
        let ok = all_finite(&scalars)
            && all_finite(&s.angle_min)
            && all_finite(&s.angle_max)
            && all_finite(&p.alpha_heel)
            && all_finite(&p.alpha_toe)
            && all_finite(&p.beta_heel)
            && all_finite(&p.beta_toe)
            && [p.swing_gains, p.landing_gains, p.support_gains]
                .iter()
                .all(|g| all_finite(&g.k) && all_finite(&g.k_hat))
            && all_finite(&p.c)
            && all_finite(&p.support_posture)
            && all_finite(&self.gait.hip)
            && all_finite(&self.gait.knee)
            && all_finite(&y.torque_limit)
            && all_finite(&y.rate_limit)
            && all_finite(&y.angle_min)
            && all_finite(&y.angle_max);
        check(ok, ConfigError::NotFinite)
    }

    fn validate_sensors(&self) -> Result<(), ConfigError> {
        let s = &self.sensors;
        let ok = s.frf_min < s.frf_max
            && s.velocity_max > 0.0
            && s.interaction_torque_max > 0.0
            && s.angle_min.iter().zip(&s.angle_max).all(|(lo, hi)| lo < hi);
        check(ok, ConfigError::SensorLimitsInverted)
    }

    fn validate_safety(&self) -> Result<(), ConfigError> {
        let y = &self.safety;
        check(
            y.torque_limit.iter().all(|l| *l > 0.0),
            ConfigError::TorqueLimitNotPositive,
        )?;
        check(
            y.rate_limit.iter().all(|l| *l > 0.0),
            ConfigError::RateLimitNotPositive,
        )?;
        check(
            y.angle_min.iter().zip(&y.angle_max).all(|(lo, hi)| lo < hi),
            ConfigError::AngleLimitsInverted,
        )?;
        let s = &self.sensors;
        let inside = (0..JOINTS)
            .all(|j| y.angle_min[j] >= s.angle_min[j] && y.angle_max[j] <= s.angle_max[j]);
        check(inside, ConfigError::AngleLimitsOutsideMechanical)?;
        let band_ok = y.fade_band >= 0.0
            && y.angle_min
                .iter()
                .zip(&y.angle_max)
                .all(|(lo, hi)| 2.0 * y.fade_band <= hi - lo);
        check(band_ok, ConfigError::FadeBandOutOfRange)?;
        check(y.stale_ticks >= 1, ConfigError::StaleTicksZero)?;
        check(y.recovery_frames >= 1, ConfigError::RecoveryFramesZero)
    }

    fn frf_ok(&self, threshold: f32) -> bool {
        threshold > 0.0 && threshold < self.sensors.frf_max
    }

    fn hip_angle_ok(&self, angle: f32) -> bool {
        let y = &self.safety;
        let lo = y.angle_min[0].max(y.angle_min[2]);
        let hi = y.angle_max[0].min(y.angle_max[2]);
        angle > lo && angle < hi
    }

    fn assist_ok(&self, magnitude: f32, joint_is_hip: bool) -> Result<(), ConfigError> {
        check(magnitude >= 0.0, ConfigError::AssistNegative)?;
        let y = &self.safety;
        let limit = if joint_is_hip {
            y.torque_limit[0].min(y.torque_limit[2])
        } else {
            y.torque_limit[1].min(y.torque_limit[3])
        };
        check(magnitude <= limit, ConfigError::AssistAboveLimit)
    }

    fn validate_walk(&self) -> Result<(), ConfigError> {
        let w = &self.walk;
        check(
            self.frf_ok(w.front_threshold) && self.frf_ok(w.rear_threshold),
            ConfigError::FrfThresholdOutOfRange,
        )?;
        self.assist_ok(w.hip_assist, true)?;
        check(w.phase_timeout_ticks >= 1, ConfigError::TimeoutZero)
    }

    fn validate_stand_up(&self) -> Result<(), ConfigError> {
        let u = &self.stand_up;
        check(
            u.v_max_ratio > 0.0 && u.v_max_ratio <= 1.0,
            ConfigError::StandUpRatioOutOfRange,
        )?;
        check(
            self.frf_ok(u.rear_threshold) && self.frf_ok(u.peak_threshold()),
            ConfigError::FrfThresholdOutOfRange,
        )?;
        check(
            u.rear_threshold < u.peak_threshold(),
            ConfigError::StandUpThresholdsOutOfOrder,
        )?;
        check(
            self.hip_angle_ok(u.hip_threshold),
            ConfigError::AngleThresholdOutOfRange,
        )?;
        self.assist_ok(u.hip_assist, true)?;
        self.assist_ok(u.knee_assist, false)?;
        check(u.phase_timeout_ticks >= 1, ConfigError::TimeoutZero)
    }

    fn validate_stairs(&self) -> Result<(), ConfigError> {
        let t = &self.stairs;
        check(
            self.frf_ok(t.other_front_threshold) && self.frf_ok(t.own_front_threshold),
            ConfigError::FrfThresholdOutOfRange,
        )?;
        check(
            self.hip_angle_ok(t.hip_threshold),
            ConfigError::AngleThresholdOutOfRange,
        )?;
        self.assist_ok(t.lift_hip_assist, true)?;
        self.assist_ok(t.push_hip_assist, true)?;
        self.assist_ok(t.push_knee_assist, false)?;
        check(t.phase_timeout_ticks >= 1, ConfigError::TimeoutZero)
    }

    fn validate_walk_support(&self) -> Result<(), ConfigError> {
        let p = &self.walk_support;
        let thresholds = p
            .alpha_heel
            .iter()
            .chain(&p.alpha_toe)
            .chain(&p.beta_heel)
            .chain(&p.beta_toe);
        let mut in_range = true;
        for v in thresholds {
            in_range &= self.frf_ok(*v);
        }
        check(in_range, ConfigError::FrfThresholdOutOfRange)?;
        let ordered =
            (0..LEGS).all(|l| p.alpha_heel[l] >= p.beta_heel[l] && p.alpha_toe[l] >= p.beta_toe[l]);
        check(ordered, ConfigError::SupportThresholdsOutOfOrder)?;
        check(
            p.swing_ticks >= 1 && p.t_wait_ticks >= 1 && p.blend_ticks >= 1,
            ConfigError::SupportDurationZero,
        )?;
        check(
            p.t_wait_ticks > p.swing_ticks,
            ConfigError::WaitShorterThanSwing,
        )?;
        let gains_ok = [p.swing_gains, p.landing_gains, p.support_gains]
            .iter()
            .all(|g| g.k.iter().chain(&g.k_hat).all(|v| *v >= 0.0));
        check(gains_ok, ConfigError::GainNegative)?;
        check(
            p.c.iter().all(|c| *c > 0.0),
            ConfigError::ReferenceGainNotPositive,
        )?;
        check(
            self.reference_within_limits(&p.support_posture),
            ConfigError::PostureOutOfRange,
        )
    }

    fn validate_gait(&self) -> Result<(), ConfigError> {
        let g = &self.gait;
        check(
            g.swing_start >= 0.0 && g.swing_start < g.swing_end && g.swing_end <= 1.0,
            ConfigError::SwingSegmentInvalid,
        )?;
        // The tracked reference is c · table: it must stay inside the anthropometric range.
        let y = &self.safety;
        let c = &self.walk_support.c;
        let mut ok = true;
        for leg in 0..LEGS {
            let (h, k) = (2 * leg, 2 * leg + 1);
            for v in g.hip {
                ok &= within(v * c[h], y.angle_min[h], y.angle_max[h]);
            }
            for v in g.knee {
                ok &= within(v * c[k], y.angle_min[k], y.angle_max[k]);
            }
        }
        check(ok, ConfigError::GaitTableOutOfRange)
    }

    /// True if `c · angles` (the tracked reference, eq (11)) is inside the anthropometric range.
    fn reference_within_limits(&self, angles: &[f32; JOINTS]) -> bool {
        let y = &self.safety;
        let c = &self.walk_support.c;
        (0..JOINTS).all(|j| within(angles[j] * c[j], y.angle_min[j], y.angle_max[j]))
    }
}

fn within(x: f32, lo: f32, hi: f32) -> bool {
    x >= lo && x <= hi
}
