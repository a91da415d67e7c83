//! `Config::validate`: the seed defaults are valid, and each rule has a test that breaks it
//! and expects its own `ConfigError` variant. A bad config never builds a controller.

use exo_control::{Config, ConfigError, Controller};

#[test]
fn the_seed_defaults_are_valid_and_are_the_seed_values() {
    let c = Config::default();
    assert_eq!(c.validate(), Ok(()));
    assert_eq!(
        (c.walk.front_threshold, c.walk.rear_threshold),
        (640.0, 180.0)
    );
    assert_eq!(c.walk.hip_assist, 8.0);
    assert_eq!(c.stand_up.rear_threshold, 60.0);
    assert_eq!(c.stand_up.peak_threshold(), 350.0);
    assert_eq!(c.stand_up.hip_threshold, 0.1);
    assert_eq!(
        (c.stand_up.hip_assist, c.stand_up.knee_assist),
        (24.0, 24.0)
    );
    assert_eq!(c.stairs.other_front_threshold, 160.0);
    assert_eq!(c.stairs.hip_threshold, 0.9);
    assert_eq!(c.stairs.own_front_threshold, 160.0);
    assert_eq!(c.stairs.lift_hip_assist, 16.0);
    assert_eq!(
        (c.stairs.push_hip_assist, c.stairs.push_knee_assist),
        (12.0, 20.0)
    );
    let p = c.walk_support;
    assert_eq!(
        [p.alpha_heel, p.alpha_toe, p.beta_heel, p.beta_toe],
        [[50.0; 2]; 4]
    );
    assert_eq!(p.t_wait_ticks, 5000);
    assert_eq!(p.swing_ticks, 900);
    assert_eq!(p.swing_gains.k, [100.0; 4]);
    assert_eq!(p.swing_gains.k_hat, [0.10; 4]);
}

/// Defines one test: mutate a default config, expect `error` from validate and from new.
macro_rules! rule {
    ($name:ident, $error:expr, |$c:ident| $mutate:expr) => {
        #[test]
        fn $name() {
            let mut $c = Config::default();
            $mutate;
            assert_eq!($c.validate(), Err($error));
            assert_eq!(Controller::new(&$c).err(), Some($error));
        }
    };
}

rule!(nan_is_rejected, ConfigError::NotFinite, |c| c
    .walk
    .hip_assist =
    f32::NAN);
rule!(infinity_is_rejected, ConfigError::NotFinite, |c| c
    .gait
    .knee[3] =
    f32::INFINITY);
rule!(
    sensor_limits_inverted,
    ConfigError::SensorLimitsInverted,
    |c| c.sensors.frf_max = -10.0
);
rule!(debounce_zero, ConfigError::DebounceZero, |c| c
    .debounce
    .ticks = 0);
rule!(hysteresis_negative, ConfigError::HysteresisNegative, |c| {
    c.debounce.frf_hysteresis = -1.0
});
rule!(ramp_zero, ConfigError::RampZero, |c| c.ramp.assist_ticks =
    0);
rule!(
    walk_threshold_beyond_sensor,
    ConfigError::FrfThresholdOutOfRange,
    |c| c.walk.front_threshold = 2500.0
);
rule!(
    walk_threshold_not_positive,
    ConfigError::FrfThresholdOutOfRange,
    |c| c.walk.rear_threshold = 0.0
);
rule!(assist_negative, ConfigError::AssistNegative, |c| c
    .walk
    .hip_assist =
    -8.0);
rule!(assist_above_limit, ConfigError::AssistAboveLimit, |c| c
    .stairs
    .push_knee_assist =
    45.0);
rule!(timeout_zero, ConfigError::TimeoutZero, |c| c
    .stairs
    .phase_timeout_ticks =
    0);
rule!(
    stand_up_thresholds_out_of_order,
    ConfigError::StandUpThresholdsOutOfOrder,
    |c| c.stand_up.rear_threshold = 400.0
);
rule!(
    stand_up_ratio_out_of_range,
    ConfigError::StandUpRatioOutOfRange,
    |c| c.stand_up.v_max_ratio = 1.2
);
rule!(
    hip_threshold_out_of_range,
    ConfigError::AngleThresholdOutOfRange,
    |c| c.stairs.hip_threshold = 2.5
);
rule!(
    support_thresholds_out_of_order,
    ConfigError::SupportThresholdsOutOfOrder,
    |c| c.walk_support.beta_toe[1] = 80.0
);
rule!(
    support_duration_zero,
    ConfigError::SupportDurationZero,
    |c| c.walk_support.swing_ticks = 0
);
rule!(
    wait_shorter_than_swing,
    ConfigError::WaitShorterThanSwing,
    |c| c.walk_support.t_wait_ticks = 800
);
rule!(gain_negative, ConfigError::GainNegative, |c| c
    .walk_support
    .landing_gains
    .k_hat[2] =
    -0.1);
rule!(
    reference_gain_not_positive,
    ConfigError::ReferenceGainNotPositive,
    |c| c.walk_support.c[0] = 0.0
);
rule!(posture_out_of_range, ConfigError::PostureOutOfRange, |c| {
    c.walk_support.support_posture[1] = -0.5
});
rule!(
    gait_table_out_of_range,
    ConfigError::GaitTableOutOfRange,
    |c| c.gait.hip[5] = 2.1
);
rule!(
    gait_table_scaled_out_of_range,
    ConfigError::GaitTableOutOfRange,
    |c| c.walk_support.c[1] = 3.0
);
rule!(
    swing_segment_invalid,
    ConfigError::SwingSegmentInvalid,
    |c| c.gait.swing_start = 1.0
);
rule!(
    torque_limit_not_positive,
    ConfigError::TorqueLimitNotPositive,
    |c| c.safety.torque_limit[3] = 0.0
);
rule!(
    rate_limit_not_positive,
    ConfigError::RateLimitNotPositive,
    |c| c.safety.rate_limit[0] = -1.0
);
rule!(
    angle_limits_inverted,
    ConfigError::AngleLimitsInverted,
    |c| c.safety.angle_min[2] = 2.1
);
rule!(
    angle_limits_outside_mechanical,
    ConfigError::AngleLimitsOutsideMechanical,
    |c| c.safety.angle_max[1] = 2.5
);
rule!(
    fade_band_out_of_range,
    ConfigError::FadeBandOutOfRange,
    |c| c.safety.fade_band = 2.0
);
rule!(stale_ticks_zero, ConfigError::StaleTicksZero, |c| c
    .safety
    .stale_ticks =
    0);
rule!(recovery_frames_zero, ConfigError::RecoveryFramesZero, |c| {
    c.safety.recovery_frames = 0
});
