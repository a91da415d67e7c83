//! [`Config::validate`]: every rule, in the order of the fields, each error naming its field.
//!
//! Besides the consistency rules (a minimum below its maximum, an assist inside the torque
//! limit), every safety-relevant number has a hard ceiling here, so that a typing slip such as
//! `torque_limit = 1e30` is refused instead of reaching the actuators. The ceilings are
//! constants, not configuration, and each has a row in docs/safety/hazards.md (H-CONFIG-1;
//! every assisting phase is time-bounded by [`MAX_ASSIST_TICKS`], H-TIME-1).

use super::error::{
    Allowed, Bound, ConfigError, ConfigErrorKind as K, Field, check_each, check_finite,
    check_finite_each, check_range,
};
use super::{Config, MIN_DAMPING_RATIO, PdGains};
use exo_frames::{JOINTS, LEGS};

/// Hard ceiling of any joint's torque limit, N m: about an adult's maximal isometric hip or
/// knee moment (Winter 2009), so the device can never out-push its wearer's strongest effort.
pub const TORQUE_CEILING: f32 = 150.0;
/// Hard ceiling of any joint's torque-rate limit, N m/s (a 40 N m step then takes ≥ 4 ms).
pub const RATE_CEILING: f32 = 10_000.0;
/// The longest any assist phase may last before its timeout, ticks (10 s).
pub const MAX_ASSIST_TICKS: u32 = 10_000;
/// The longest a stream may be silent before it is declared stale, ticks (50 ms).
pub const MAX_STALE_TICKS: u32 = 50;
/// The longest a plausibility check may take to judge a reading, frames (200 ms).
pub const MAX_PLAUSIBILITY_FRAMES: u32 = 200;
/// Body-mass range over which the FRF thresholds are scaled, kg.
pub const MIN_BODY_MASS: f32 = 30.0;
/// See [`MIN_BODY_MASS`].
pub const MAX_BODY_MASS: f32 = 150.0;
/// Ceiling of a PD angle gain, N m/rad.
const MAX_PD_K: f32 = 2000.0;
/// Ceiling of a PD velocity gain, N m s/rad.
const MAX_PD_K_HAT: f32 = 200.0;
/// Plausible range of a limb inertia about its joint, kg m² (a child's shank to a heavy adult's
/// whole leg with the exoskeleton).
const MIN_LIMB_INERTIA: f32 = 0.05;
const MAX_LIMB_INERTIA: f32 = 8.0;
/// Ceiling of a hysteresis band: FRF, N; angle, rad.
const MAX_FRF_HYSTERESIS: f32 = 100.0;
const MAX_ANGLE_HYSTERESIS: f32 = 0.2;

use Bound::{Exclusive as Ex, Inclusive as In, Unbounded};

fn ticks(kind: K, path: &'static str, value: u32, min: u32, max: u32) -> Result<(), ConfigError> {
    check_range(
        kind,
        Field::scalar(path),
        value as f32,
        In(min as f32),
        In(max as f32),
        "ticks",
    )
}

impl Config {
    /// Checks every value; a [`crate::Controller`] is only built from a valid configuration.
    /// Returns the first rule broken, in the order of the fields, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_finite()?;
        check_range(
            K::BodyMassOutOfRange,
            Field::scalar("wearer.body_mass"),
            self.wearer.body_mass,
            In(MIN_BODY_MASS),
            In(MAX_BODY_MASS),
            "kg",
        )?;
        self.validate_sensors()?;
        self.compensation.validate(self.device.torque_sensor)?;
        let d = &self.debounce;
        ticks(K::DebounceZero, "debounce.ticks", d.ticks.into(), 1, 1000)?;
        check_range(
            K::HysteresisOutOfRange,
            Field::scalar("debounce.frf_hysteresis"),
            d.frf_hysteresis,
            In(0.0),
            In(MAX_FRF_HYSTERESIS),
            "N",
        )?;
        check_range(
            K::HysteresisOutOfRange,
            Field::scalar("debounce.angle_hysteresis"),
            d.angle_hysteresis,
            In(0.0),
            In(MAX_ANGLE_HYSTERESIS),
            "rad",
        )?;
        ticks(
            K::RampZero,
            "ramp.assist_ticks",
            self.ramp.assist_ticks.into(),
            1,
            u16::MAX.into(),
        )?;
        self.validate_safety()?;
        self.validate_walk()?;
        self.validate_stand_up()?;
        self.validate_stairs()?;
        self.validate_walk_support()?;
        self.validate_gait()?;
        self.validate_monitor()?;
        self.validate_plausibility()
    }

    fn validate_plausibility(&self) -> Result<(), ConfigError> {
        let p = &self.plausibility;
        check_range(
            K::PlausibilityOutOfRange,
            Field::scalar("plausibility.moving_velocity"),
            p.moving_velocity,
            In(0.05),
            In(5.0),
            "rad/s",
        )?;
        for (path, value) in [
            ("plausibility.frf_stuck_frames", p.frf_stuck_frames),
            (
                "plausibility.encoder_frozen_frames",
                p.encoder_frozen_frames,
            ),
            ("plausibility.stream_frozen_frames", p.stream_frozen_frames),
        ] {
            ticks(
                K::PlausibilityOutOfRange,
                path,
                value,
                2,
                MAX_PLAUSIBILITY_FRAMES,
            )?;
        }
        Ok(())
    }

    fn validate_monitor(&self) -> Result<(), ConfigError> {
        let m = &self.monitor;
        let positive: [(&'static str, f32, f32, &'static str); 7] = [
            (
                "monitor.standing_load",
                m.standing_load,
                self.sensors.frf_max,
                "N",
            ),
            ("monitor.standing_knee", m.standing_knee, 1.0, "rad"),
            ("monitor.still_velocity", m.still_velocity, 5.0, "rad/s"),
            ("monitor.extension_epsilon", m.extension_epsilon, 0.3, "rad"),
            (
                "monitor.opposing_velocity",
                m.opposing_velocity,
                10.0,
                "rad/s",
            ),
            (
                "monitor.opposing_torque",
                m.opposing_torque,
                TORQUE_CEILING,
                "N m",
            ),
            (
                "monitor.safe_hold_limit",
                m.safe_hold_limit,
                TORQUE_CEILING,
                "N m",
            ),
        ];
        // A foot in the air is never one the monitor counts as standing.
        let lift_off = self
            .walk
            .lift_off_threshold
            .max(self.stairs.lift_off_threshold);
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("monitor.standing_load"),
            m.standing_load,
            Ex(lift_off),
            Unbounded,
            "N",
        )?;
        for (path, v, max, unit) in positive {
            check_range(
                K::MonitorThresholdOutOfRange,
                Field::scalar(path),
                v,
                Ex(0.0),
                In(max),
                unit,
            )?;
        }
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("monitor.standing_torque_limit"),
            m.standing_torque_limit,
            In(0.0),
            In(TORQUE_CEILING),
            "N m",
        )?;
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("monitor.upright_hip"),
            m.upright_hip,
            In(self.safety.angle_min[0].max(self.safety.angle_min[2])),
            In(0.5),
            "rad",
        )?;
        // The assist's motion gate acts before the monitor's opposing-motion threshold.
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("safety.opposing_fade_start"),
            self.safety.opposing_fade_start,
            In(0.0),
            Ex(self.safety.opposing_fade_end),
            "rad/s",
        )?;
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("safety.opposing_fade_end"),
            self.safety.opposing_fade_end,
            Ex(0.0),
            In(m.opposing_velocity),
            "rad/s",
        )?;
        // The monitor looks where the envelope holds: within the first half of the band.
        let narrowest_band = self
            .safety
            .extension_band
            .iter()
            .fold(f32::INFINITY, |a, b| a.min(*b));
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("monitor.extension_epsilon"),
            m.extension_epsilon,
            In(0.0),
            In(narrowest_band / 2.0),
            "rad",
        )?;
        // The monitor's extension limit is never below what the envelope lets through.
        let holding = self
            .safety
            .holding_limit
            .iter()
            .fold(0.0f32, |a, b| a.max(*b));
        check_range(
            K::MonitorThresholdOutOfRange,
            Field::scalar("monitor.extension_limit"),
            m.extension_limit,
            Ex(holding),
            In(TORQUE_CEILING),
            "N m",
        )?;
        ticks(
            K::MonitorThresholdOutOfRange,
            "monitor.still_ticks",
            m.still_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        ticks(
            K::MonitorThresholdOutOfRange,
            "monitor.opposing_ticks",
            m.opposing_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        // Every sequence's phases end before the monitor's bound on an assisting phase.
        let longest = self
            .walk
            .phase_timeout_ticks
            .max(self.stand_up.phase_timeout_ticks)
            .max(self.stairs.phase_timeout_ticks);
        ticks(
            K::MonitorThresholdOutOfRange,
            "monitor.max_phase_ticks",
            m.max_phase_ticks,
            longest.saturating_add(1),
            2 * MAX_ASSIST_TICKS,
        )
    }

    fn validate_finite(&self) -> Result<(), ConfigError> {
        let s = &self.sensors;
        let w = &self.walk;
        let u = &self.stand_up;
        let t = &self.stairs;
        let p = &self.walk_support;
        let y = &self.safety;
        let m = &self.monitor;
        let scalars: [(&'static str, f32); 43] = [
            ("wearer.body_mass", self.wearer.body_mass),
            ("sensors.velocity_max", s.velocity_max),
            ("sensors.interaction_torque_max", s.interaction_torque_max),
            ("sensors.frf_min", s.frf_min),
            ("sensors.frf_max", s.frf_max),
            ("debounce.frf_hysteresis", self.debounce.frf_hysteresis),
            ("debounce.angle_hysteresis", self.debounce.angle_hysteresis),
            ("walk.front_threshold", w.front_threshold),
            ("walk.rear_threshold", w.rear_threshold),
            ("walk.hip_assist", w.hip_assist),
            ("walk.lift_off_threshold", w.lift_off_threshold),
            ("stairs.lift_off_threshold", t.lift_off_threshold),
            ("stand_up.rear_threshold", u.rear_threshold),
            ("stand_up.v_max", u.v_max),
            ("stand_up.v_max_ratio", u.v_max_ratio),
            ("stand_up.hip_threshold", u.hip_threshold),
            ("stand_up.hip_assist", u.hip_assist),
            ("stand_up.knee_assist", u.knee_assist),
            ("stand_up.seated_hip_threshold", u.seated_hip_threshold),
            ("stand_up.seated_knee_threshold", u.seated_knee_threshold),
            (
                "stand_up.standing_knee_threshold",
                u.standing_knee_threshold,
            ),
            ("stairs.other_front_threshold", t.other_front_threshold),
            ("stairs.hip_threshold", t.hip_threshold),
            ("stairs.own_front_threshold", t.own_front_threshold),
            ("stairs.lift_hip_assist", t.lift_hip_assist),
            ("stairs.push_hip_assist", t.push_hip_assist),
            ("stairs.push_knee_assist", t.push_knee_assist),
            ("gait.swing_start", self.gait.swing_start),
            ("gait.swing_end", self.gait.swing_end),
            ("safety.fade_band", y.fade_band),
            ("safety.opposing_fade_start", y.opposing_fade_start),
            ("safety.opposing_fade_end", y.opposing_fade_end),
            ("monitor.standing_load", m.standing_load),
            ("monitor.standing_knee", m.standing_knee),
            ("monitor.still_velocity", m.still_velocity),
            ("monitor.standing_torque_limit", m.standing_torque_limit),
            ("monitor.upright_hip", m.upright_hip),
            ("monitor.extension_epsilon", m.extension_epsilon),
            ("monitor.extension_limit", m.extension_limit),
            ("monitor.opposing_velocity", m.opposing_velocity),
            ("monitor.opposing_torque", m.opposing_torque),
            ("monitor.safe_hold_limit", m.safe_hold_limit),
            (
                "plausibility.moving_velocity",
                self.plausibility.moving_velocity,
            ),
        ];
        for (path, v) in scalars {
            check_finite(path, v)?;
        }
        let arrays: [(&'static str, &[f32]); 24] = [
            ("sensors.angle_min", &s.angle_min),
            ("sensors.angle_max", &s.angle_max),
            ("walk_support.alpha_heel", &p.alpha_heel),
            ("walk_support.alpha_toe", &p.alpha_toe),
            ("walk_support.beta_heel", &p.beta_heel),
            ("walk_support.beta_toe", &p.beta_toe),
            ("walk_support.swing_gains.k", &p.swing_gains.k),
            ("walk_support.swing_gains.k_hat", &p.swing_gains.k_hat),
            ("walk_support.landing_gains.k", &p.landing_gains.k),
            ("walk_support.landing_gains.k_hat", &p.landing_gains.k_hat),
            ("walk_support.support_gains.k", &p.support_gains.k),
            ("walk_support.support_gains.k_hat", &p.support_gains.k_hat),
            ("walk_support.c", &p.c),
            ("walk_support.support_posture", &p.support_posture),
            ("walk_support.limb_inertia", &p.limb_inertia),
            ("gait.hip", &self.gait.hip),
            ("gait.knee", &self.gait.knee),
            ("safety.torque_limit", &y.torque_limit),
            ("safety.rate_limit", &y.rate_limit),
            ("safety.angle_min", &y.angle_min),
            ("safety.angle_max", &y.angle_max),
            ("safety.full_extension", &y.full_extension),
            ("safety.extension_band", &y.extension_band),
            ("safety.holding_limit", &y.holding_limit),
        ];
        for (path, values) in arrays {
            check_finite_each(path, values)?;
        }
        Ok(())
    }

    fn validate_sensors(&self) -> Result<(), ConfigError> {
        let s = &self.sensors;
        check_range(
            K::SensorLimitsInverted,
            Field::scalar("sensors.frf_max"),
            s.frf_max,
            Ex(s.frf_min),
            Unbounded,
            "N",
        )?;
        check_range(
            K::SensorLimitsInverted,
            Field::scalar("sensors.velocity_max"),
            s.velocity_max,
            Ex(0.0),
            Unbounded,
            "rad/s",
        )?;
        check_range(
            K::SensorLimitsInverted,
            Field::scalar("sensors.interaction_torque_max"),
            s.interaction_torque_max,
            Ex(0.0),
            Unbounded,
            "N m",
        )?;
        for j in 0..JOINTS {
            check_range(
                K::SensorLimitsInverted,
                Field::element("sensors.angle_max", j),
                s.angle_max[j],
                Ex(s.angle_min[j]),
                Unbounded,
                "rad",
            )?;
        }
        Ok(())
    }

    fn validate_safety(&self) -> Result<(), ConfigError> {
        let y = &self.safety;
        check_each(
            K::TorqueLimitOutOfRange,
            "safety.torque_limit",
            &y.torque_limit,
            Ex(0.0),
            In(TORQUE_CEILING),
            "N m",
        )?;
        check_each(
            K::RateLimitOutOfRange,
            "safety.rate_limit",
            &y.rate_limit,
            Ex(0.0),
            In(RATE_CEILING),
            "N m/s",
        )?;
        let s = &self.sensors;
        for j in 0..JOINTS {
            check_range(
                K::AngleLimitsInverted,
                Field::element("safety.angle_max", j),
                y.angle_max[j],
                Ex(y.angle_min[j]),
                Unbounded,
                "rad",
            )?;
            check_range(
                K::AngleLimitsOutsideMechanical,
                Field::element("safety.angle_min", j),
                y.angle_min[j],
                In(s.angle_min[j]),
                Unbounded,
                "rad",
            )?;
            check_range(
                K::AngleLimitsOutsideMechanical,
                Field::element("safety.angle_max", j),
                y.angle_max[j],
                Unbounded,
                In(s.angle_max[j]),
                "rad",
            )?;
        }
        let narrowest = (0..JOINTS)
            .map(|j| y.angle_max[j] - y.angle_min[j])
            .fold(f32::INFINITY, f32::min);
        check_range(
            K::FadeBandOutOfRange,
            Field::scalar("safety.fade_band"),
            y.fade_band,
            In(0.0),
            In(narrowest / 2.0),
            "rad",
        )?;
        for j in 0..JOINTS {
            check_range(
                K::AngleLimitsOutsideMechanical,
                Field::element("safety.full_extension", j),
                y.full_extension[j],
                In(y.angle_min[j]),
                Ex(y.angle_max[j]),
                "rad",
            )?;
            check_range(
                K::FadeBandOutOfRange,
                Field::element("safety.extension_band", j),
                y.extension_band[j],
                In(0.0),
                In(y.angle_max[j] - y.full_extension[j]),
                "rad",
            )?;
            check_range(
                K::TorqueLimitOutOfRange,
                Field::element("safety.holding_limit", j),
                y.holding_limit[j],
                In(0.0),
                In(y.torque_limit[j]),
                "N m",
            )?;
        }
        ticks(
            K::StaleTicksOutOfRange,
            "safety.stale_ticks",
            y.stale_ticks,
            1,
            MAX_STALE_TICKS,
        )?;
        ticks(
            K::RecoveryFramesZero,
            "safety.recovery_frames",
            y.recovery_frames,
            1,
            u32::MAX,
        )
    }

    fn frf(&self, path: &'static str, threshold: f32) -> Result<(), ConfigError> {
        check_range(
            K::FrfThresholdOutOfRange,
            Field::scalar(path),
            threshold,
            Ex(0.0),
            Ex(self.sensors.frf_max),
            "N",
        )
    }

    fn hip_angle(&self, path: &'static str, angle: f32) -> Result<(), ConfigError> {
        let y = &self.safety;
        let lo = y.angle_min[0].max(y.angle_min[2]);
        let hi = y.angle_max[0].min(y.angle_max[2]);
        check_range(
            K::AngleThresholdOutOfRange,
            Field::scalar(path),
            angle,
            Ex(lo),
            Ex(hi),
            "rad",
        )
    }

    fn assist(&self, path: &'static str, magnitude: f32, hip: bool) -> Result<(), ConfigError> {
        check_range(
            K::AssistNegative,
            Field::scalar(path),
            magnitude,
            In(0.0),
            Unbounded,
            "N m",
        )?;
        let y = &self.safety;
        let limit = if hip {
            y.torque_limit[0].min(y.torque_limit[2])
        } else {
            y.torque_limit[1].min(y.torque_limit[3])
        };
        check_range(
            K::AssistAboveLimit,
            Field::scalar(path),
            magnitude,
            In(0.0),
            In(limit),
            "N m",
        )
    }

    fn validate_walk(&self) -> Result<(), ConfigError> {
        let w = &self.walk;
        self.frf("walk.front_threshold", w.front_threshold)?;
        self.frf("walk.rear_threshold", w.rear_threshold)?;
        self.assist("walk.hip_assist", w.hip_assist, true)?;
        ticks(
            K::TimeoutOutOfRange,
            "walk.phase_timeout_ticks",
            w.phase_timeout_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        // "In the air" must lie below the heel strike it arms.
        check_range(
            K::FrfThresholdOutOfRange,
            Field::scalar("walk.lift_off_threshold"),
            w.lift_off_threshold,
            Ex(0.0),
            Ex(w.rear_threshold),
            "N",
        )?;
        ticks(
            K::TimeoutOutOfRange,
            "walk.lift_window_ticks",
            w.lift_window_ticks,
            1,
            w.phase_timeout_ticks,
        )
    }

    fn validate_stand_up(&self) -> Result<(), ConfigError> {
        let u = &self.stand_up;
        check_range(
            K::StandUpRatioOutOfRange,
            Field::scalar("stand_up.v_max_ratio"),
            u.v_max_ratio,
            Ex(0.0),
            In(1.0),
            "",
        )?;
        self.frf("stand_up.rear_threshold", u.rear_threshold)?;
        check_range(
            K::FrfThresholdOutOfRange,
            Field::scalar("stand_up.v_max"),
            u.peak_threshold(),
            Ex(0.0),
            Ex(self.sensors.frf_max),
            "N",
        )?;
        check_range(
            K::StandUpThresholdsOutOfOrder,
            Field::scalar("stand_up.rear_threshold"),
            u.rear_threshold,
            Ex(0.0),
            Ex(u.peak_threshold()),
            "N",
        )?;
        self.hip_angle("stand_up.hip_threshold", u.hip_threshold)?;
        self.assist("stand_up.hip_assist", u.hip_assist, true)?;
        self.assist("stand_up.knee_assist", u.knee_assist, false)?;
        ticks(
            K::TimeoutOutOfRange,
            "stand_up.phase_timeout_ticks",
            u.phase_timeout_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        // The seated range lies above standing (V_th) and inside the anthropometric range.
        self.hip_angle("stand_up.seated_hip_threshold", u.seated_hip_threshold)?;
        check_range(
            K::AngleThresholdOutOfRange,
            Field::scalar("stand_up.seated_hip_threshold"),
            u.seated_hip_threshold,
            Ex(u.hip_threshold),
            Unbounded,
            "rad",
        )?;
        let y = &self.safety;
        let knee_lo = y.angle_min[1].max(y.angle_min[3]);
        let knee_hi = y.angle_max[1].min(y.angle_max[3]);
        check_range(
            K::AngleThresholdOutOfRange,
            Field::scalar("stand_up.seated_knee_threshold"),
            u.seated_knee_threshold,
            Ex(knee_lo),
            Ex(knee_hi),
            "rad",
        )?;
        // The rise is complete with the knee straighter than the seated range.
        check_range(
            K::AngleThresholdOutOfRange,
            Field::scalar("stand_up.standing_knee_threshold"),
            u.standing_knee_threshold,
            Ex(knee_lo),
            Ex(u.seated_knee_threshold),
            "rad",
        )?;
        ticks(
            K::DebounceZero,
            "stand_up.rearm_ticks",
            u.rearm_ticks.into(),
            u32::from(self.debounce.ticks),
            u16::MAX.into(),
        )
    }

    fn validate_stairs(&self) -> Result<(), ConfigError> {
        let t = &self.stairs;
        self.frf("stairs.other_front_threshold", t.other_front_threshold)?;
        self.frf("stairs.own_front_threshold", t.own_front_threshold)?;
        self.hip_angle("stairs.hip_threshold", t.hip_threshold)?;
        self.assist("stairs.lift_hip_assist", t.lift_hip_assist, true)?;
        self.assist("stairs.push_hip_assist", t.push_hip_assist, true)?;
        self.assist("stairs.push_knee_assist", t.push_knee_assist, false)?;
        ticks(
            K::TimeoutOutOfRange,
            "stairs.phase_timeout_ticks",
            t.phase_timeout_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        check_range(
            K::FrfThresholdOutOfRange,
            Field::scalar("stairs.lift_off_threshold"),
            t.lift_off_threshold,
            Ex(0.0),
            Ex(t.own_front_threshold),
            "N",
        )?;
        ticks(
            K::TimeoutOutOfRange,
            "stairs.lift_window_ticks",
            t.lift_window_ticks,
            1,
            t.phase_timeout_ticks,
        )
    }

    fn validate_walk_support(&self) -> Result<(), ConfigError> {
        let p = &self.walk_support;
        let thresholds: [(&'static str, &[f32; LEGS]); 4] = [
            ("walk_support.alpha_heel", &p.alpha_heel),
            ("walk_support.alpha_toe", &p.alpha_toe),
            ("walk_support.beta_heel", &p.beta_heel),
            ("walk_support.beta_toe", &p.beta_toe),
        ];
        for (path, values) in thresholds {
            check_each(
                K::FrfThresholdOutOfRange,
                path,
                values,
                Ex(0.0),
                Ex(self.sensors.frf_max),
                "N",
            )?;
        }
        for l in 0..LEGS {
            check_range(
                K::SupportThresholdsOutOfOrder,
                Field::element("walk_support.beta_heel", l),
                p.beta_heel[l],
                Unbounded,
                In(p.alpha_heel[l]),
                "N",
            )?;
            check_range(
                K::SupportThresholdsOutOfOrder,
                Field::element("walk_support.beta_toe", l),
                p.beta_toe[l],
                Unbounded,
                In(p.alpha_toe[l]),
                "N",
            )?;
        }
        ticks(
            K::SupportDurationZero,
            "walk_support.swing_ticks",
            p.swing_ticks,
            1,
            MAX_ASSIST_TICKS,
        )?;
        ticks(
            K::SupportDurationZero,
            "walk_support.t_wait_ticks",
            p.t_wait_ticks,
            1,
            u32::MAX,
        )?;
        ticks(
            K::SupportDurationZero,
            "walk_support.blend_ticks",
            p.blend_ticks,
            1,
            u32::MAX,
        )?;
        check_range(
            K::WaitShorterThanSwing,
            Field::scalar("walk_support.t_wait_ticks"),
            p.t_wait_ticks as f32,
            Ex(p.swing_ticks as f32),
            Unbounded,
            "ticks",
        )?;
        check_each(
            K::LimbInertiaOutOfRange,
            "walk_support.limb_inertia",
            &p.limb_inertia,
            In(MIN_LIMB_INERTIA),
            In(MAX_LIMB_INERTIA),
            "kg m²",
        )?;
        let gains: [(&'static str, &'static str, &PdGains); 3] = [
            (
                "walk_support.swing_gains.k",
                "walk_support.swing_gains.k_hat",
                &p.swing_gains,
            ),
            (
                "walk_support.landing_gains.k",
                "walk_support.landing_gains.k_hat",
                &p.landing_gains,
            ),
            (
                "walk_support.support_gains.k",
                "walk_support.support_gains.k_hat",
                &p.support_gains,
            ),
        ];
        for (k_path, k_hat_path, g) in gains {
            let unit_k = "N m/rad";
            check_each(
                K::GainOutOfRange,
                k_path,
                &g.k,
                In(0.0),
                In(MAX_PD_K),
                unit_k,
            )?;
            check_each(
                K::GainOutOfRange,
                k_hat_path,
                &g.k_hat,
                In(0.0),
                In(MAX_PD_K_HAT),
                "N m s/rad",
            )?;
            for j in 0..JOINTS {
                // K̂ ≥ 2 ζ_min √(K I): the PD damps the limb it moves (H-SUPPORT-1).
                let inertia = p.limb_inertia[j];
                if g.damping_ratio(j, inertia) < MIN_DAMPING_RATIO {
                    let least = 2.0 * MIN_DAMPING_RATIO * libm::sqrtf(g.k[j] * inertia);
                    return Err(ConfigError::new(
                        K::DampingRatioTooLow,
                        Field::element(k_hat_path, j),
                        g.k_hat[j],
                        Allowed::Range {
                            min: In(least),
                            max: In(MAX_PD_K_HAT),
                            unit: "N m s/rad",
                        },
                    ));
                }
            }
        }
        check_each(
            K::ReferenceGainNotPositive,
            "walk_support.c",
            &p.c,
            Ex(0.0),
            Unbounded,
            "",
        )?;
        for j in 0..JOINTS {
            let y = &self.safety;
            let c = p.c[j];
            // The held posture is c · posture (eq (17)): inside the anthropometric range.
            check_range(
                K::PostureOutOfRange,
                Field::element("walk_support.support_posture", j),
                p.support_posture[j],
                In(y.angle_min[j] / c),
                In(y.angle_max[j] / c),
                "rad",
            )?;
        }
        Ok(())
    }

    fn validate_gait(&self) -> Result<(), ConfigError> {
        let g = &self.gait;
        check_range(
            K::SwingSegmentInvalid,
            Field::scalar("gait.swing_start"),
            g.swing_start,
            In(0.0),
            Ex(g.swing_end),
            "",
        )?;
        check_range(
            K::SwingSegmentInvalid,
            Field::scalar("gait.swing_end"),
            g.swing_end,
            Unbounded,
            In(1.0),
            "",
        )?;
        // The tracked reference is c · table: it must stay inside the anthropometric range of
        // both legs' joints.
        let y = &self.safety;
        let c = &self.walk_support.c;
        for leg in 0..LEGS {
            let (h, k) = (2 * leg, 2 * leg + 1);
            let tables: [(&'static str, &[f32], usize); 2] =
                [("gait.hip", &g.hip, h), ("gait.knee", &g.knee, k)];
            for (path, table, j) in tables {
                check_each(
                    K::GaitTableOutOfRange,
                    path,
                    table,
                    In(y.angle_min[j] / c[j]),
                    In(y.angle_max[j] / c[j]),
                    "rad",
                )?;
            }
        }
        Ok(())
    }
}
