//! `Config::validate`: the seed defaults are valid, and each rule has a test that breaks it
//! and expects its own `ConfigErrorKind`, the field it names, and a message that names it. A bad config never builds a controller.

use exo_control::config::ConfigErrorKind;
use exo_control::{Config, Controller};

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

/// Defines one test: mutate a default config, expect the rule `kind` broken at `field` from
/// validate and from new, and a message that names the field.
macro_rules! rule {
    ($name:ident, $kind:ident, $field:literal, |$c:ident| $mutate:expr) => {
        #[test]
        fn $name() {
            let mut $c = Config::default();
            $mutate;
            let e = $c.validate().expect_err("the rule is broken");
            assert_eq!(e.kind, ConfigErrorKind::$kind, "{e}");
            assert_eq!(e.field.to_string(), $field, "{e}");
            assert!(e.to_string().starts_with($field), "{e}");
            assert_eq!(Controller::new(&$c).err().map(|e| e.kind), Some(e.kind));
        }
    };
}

rule!(nan_is_rejected, NotFinite, "walk.hip_assist", |c| c
    .walk
    .hip_assist =
    f32::NAN);
rule!(infinity_is_rejected, NotFinite, "gait.knee[3]", |c| c
    .gait
    .knee[3] =
    f32::INFINITY);
rule!(
    sensor_limits_inverted,
    SensorLimitsInverted,
    "sensors.frf_max",
    |c| c.sensors.frf_max = -10.0
);
rule!(debounce_zero, DebounceZero, "debounce.ticks", |c| c
    .debounce
    .ticks =
    0);
rule!(
    hysteresis_negative,
    HysteresisOutOfRange,
    "debounce.frf_hysteresis",
    |c| c.debounce.frf_hysteresis = -1.0
);
rule!(
    hysteresis_too_wide,
    HysteresisOutOfRange,
    "debounce.angle_hysteresis",
    |c| c.debounce.angle_hysteresis = 0.5
);
rule!(ramp_zero, RampZero, "ramp.assist_ticks", |c| c
    .ramp
    .assist_ticks =
    0);
rule!(
    walk_threshold_beyond_sensor,
    FrfThresholdOutOfRange,
    "walk.front_threshold",
    |c| c.walk.front_threshold = 2500.0
);
rule!(
    walk_threshold_not_positive,
    FrfThresholdOutOfRange,
    "walk.rear_threshold",
    |c| c.walk.rear_threshold = 0.0
);
rule!(
    stairs_threshold_names_which,
    FrfThresholdOutOfRange,
    "stairs.own_front_threshold",
    |c| c.stairs.own_front_threshold = -3.0
);
rule!(assist_negative, AssistNegative, "walk.hip_assist", |c| c
    .walk
    .hip_assist =
    -8.0);
rule!(
    assist_above_limit,
    AssistAboveLimit,
    "stairs.push_knee_assist",
    |c| c.stairs.push_knee_assist = 45.0
);
rule!(
    assist_absurd_is_refused_by_the_limit,
    AssistAboveLimit,
    "stand_up.knee_assist",
    |c| c.stand_up.knee_assist = 1e29
);
rule!(
    timeout_zero,
    TimeoutOutOfRange,
    "stairs.phase_timeout_ticks",
    |c| c.stairs.phase_timeout_ticks = 0
);
rule!(
    timeout_beyond_the_longest_assist,
    TimeoutOutOfRange,
    "walk.phase_timeout_ticks",
    |c| c.walk.phase_timeout_ticks = 60_000
);
rule!(
    stand_up_thresholds_out_of_order,
    StandUpThresholdsOutOfOrder,
    "stand_up.rear_threshold",
    |c| c.stand_up.rear_threshold = 400.0
);
rule!(
    stand_up_ratio_out_of_range,
    StandUpRatioOutOfRange,
    "stand_up.v_max_ratio",
    |c| c.stand_up.v_max_ratio = 1.2
);
rule!(
    hip_threshold_out_of_range,
    AngleThresholdOutOfRange,
    "stairs.hip_threshold",
    |c| c.stairs.hip_threshold = 2.5
);
rule!(
    support_thresholds_out_of_order,
    SupportThresholdsOutOfOrder,
    "walk_support.beta_toe[1]",
    |c| c.walk_support.beta_toe[1] = 80.0
);
rule!(
    support_duration_zero,
    SupportDurationZero,
    "walk_support.swing_ticks",
    |c| c.walk_support.swing_ticks = 0
);
rule!(
    wait_shorter_than_swing,
    WaitShorterThanSwing,
    "walk_support.t_wait_ticks",
    |c| c.walk_support.t_wait_ticks = 800
);
rule!(
    gain_negative,
    GainOutOfRange,
    "walk_support.landing_gains.k_hat[2]",
    |c| c.walk_support.landing_gains.k_hat[2] = -0.1
);
rule!(
    gain_absurd,
    GainOutOfRange,
    "walk_support.swing_gains.k[0]",
    |c| c.walk_support.swing_gains.k[0] = 1e9
);
rule!(
    reference_gain_not_positive,
    ReferenceGainNotPositive,
    "walk_support.c[0]",
    |c| c.walk_support.c[0] = 0.0
);
rule!(
    posture_out_of_range,
    PostureOutOfRange,
    "walk_support.support_posture[1]",
    |c| c.walk_support.support_posture[1] = -0.5
);
rule!(
    gait_table_out_of_range,
    GaitTableOutOfRange,
    "gait.hip[5]",
    |c| c.gait.hip[5] = 2.1
);
rule!(
    gait_table_scaled_out_of_range,
    GaitTableOutOfRange,
    "gait.knee[0]",
    |c| c.walk_support.c[1] = 30.0
);
rule!(
    swing_segment_invalid,
    SwingSegmentInvalid,
    "gait.swing_start",
    |c| c.gait.swing_start = 1.0
);
rule!(
    torque_limit_not_positive,
    TorqueLimitOutOfRange,
    "safety.torque_limit[3]",
    |c| c.safety.torque_limit[3] = 0.0
);
rule!(
    torque_limit_absurd,
    TorqueLimitOutOfRange,
    "safety.torque_limit[0]",
    |c| c.safety.torque_limit[0] = 1e30
);
rule!(
    rate_limit_not_positive,
    RateLimitOutOfRange,
    "safety.rate_limit[0]",
    |c| c.safety.rate_limit[0] = -1.0
);
rule!(
    rate_limit_absurd,
    RateLimitOutOfRange,
    "safety.rate_limit[2]",
    |c| c.safety.rate_limit[2] = 1e30
);
rule!(
    angle_limits_inverted,
    AngleLimitsInverted,
    "safety.angle_max[2]",
    |c| c.safety.angle_min[2] = 2.1
);
rule!(
    angle_limits_outside_mechanical,
    AngleLimitsOutsideMechanical,
    "safety.angle_max[1]",
    |c| c.safety.angle_max[1] = 2.5
);
rule!(
    fade_band_out_of_range,
    FadeBandOutOfRange,
    "safety.fade_band",
    |c| c.safety.fade_band = 2.0
);
rule!(
    stale_ticks_zero,
    StaleTicksOutOfRange,
    "safety.stale_ticks",
    |c| c.safety.stale_ticks = 0
);
rule!(
    stale_ticks_too_long,
    StaleTicksOutOfRange,
    "safety.stale_ticks",
    |c| c.safety.stale_ticks = 1000
);
rule!(
    recovery_frames_zero,
    RecoveryFramesZero,
    "safety.recovery_frames",
    |c| c.safety.recovery_frames = 0
);
rule!(
    body_mass_out_of_range,
    BodyMassOutOfRange,
    "wearer.body_mass",
    |c| c.wearer.body_mass = 5.0
);
rule!(
    compensation_field_is_named,
    InertiaGainOutOfRange,
    "compensation.right_knee.inertia.gain",
    |c| c.compensation.right_knee.inertia.gain = 0.2
);
