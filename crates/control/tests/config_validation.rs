//! `Config::validate`: the papers' defaults are valid, and each rule has a test that breaks it
//! and expects its own `ConfigErrorKind`, the field it names, and a message that names it. A bad config never builds a controller.

use exo_control::config::ConfigErrorKind;
use exo_control::{Config, Controller};

#[test]
fn the_defaults_are_valid_and_are_the_papers_values_where_those_are_safe() {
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
    // Not the paper's 0.10 (a command-voltage gain): critical damping on the limb inertia.
    for g in [p.swing_gains, p.landing_gains, p.support_gains] {
        for j in 0..4 {
            let zeta = g.damping_ratio(j, p.limb_inertia[j]);
            assert!((zeta - 1.0).abs() < 1e-4, "joint {j}: ζ = {zeta}");
        }
    }
}

/// Issue 8 (H-SUPPORT-1): Suzuki et al. 2007's gains 100 and 0.10 read as N m/rad and
/// N m s/rad damp a hip with ζ ≈ 0.003: refused, naming the gain and the least allowed.
#[test]
fn the_papers_support_gains_in_torque_units_are_refused_as_underdamped() {
    let mut c = Config::default();
    c.walk_support.swing_gains.k_hat = [0.10; 4];
    let e = c.validate().expect_err("underdamped");
    assert_eq!(e.kind, ConfigErrorKind::DampingRatioTooLow, "{e}");
    assert_eq!(e.field.to_string(), "walk_support.swing_gains.k_hat[0]");
    let ratio = c
        .walk_support
        .swing_gains
        .damping_ratio(0, c.walk_support.limb_inertia[0]);
    assert!(ratio < 0.01, "{ratio}");
    assert!(e.to_string().contains("allowed: [24.9"), "{e}");
}

/// A lighter wearer gets thresholds and gains of their own body (issue 8: 640 N on the forefoot
/// is beyond a 50 kg wearer's push-off).
#[test]
fn a_lighter_wearer_gets_scaled_thresholds_and_rederived_gains() {
    let c = Config::for_body_mass(50.0);
    assert_eq!(c.validate(), Ok(()));
    let bw = 50.0 * 9.81;
    assert!(
        c.walk.front_threshold < 1.0 * bw,
        "{}",
        c.walk.front_threshold
    );
    let reference = exo_control::config::REFERENCE_BODY_MASS;
    assert!((c.walk.front_threshold / 640.0 - 50.0 / reference).abs() < 1e-6);
    let p = c.walk_support;
    assert!(p.limb_inertia[0] < Config::default().walk_support.limb_inertia[0]);
    for j in 0..4 {
        let zeta = p.swing_gains.damping_ratio(j, p.limb_inertia[j]);
        assert!((zeta - 1.0).abs() < 1e-4);
    }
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
rule!(
    lift_off_above_the_heel_strike,
    FrfThresholdOutOfRange,
    "walk.lift_off_threshold",
    |c| c.walk.lift_off_threshold = 200.0
);
rule!(
    lift_window_beyond_the_timeout,
    TimeoutOutOfRange,
    "stairs.lift_window_ticks",
    |c| c.stairs.lift_window_ticks = 4000
);
rule!(
    seated_hip_below_standing,
    AngleThresholdOutOfRange,
    "stand_up.seated_hip_threshold",
    |c| c.stand_up.seated_hip_threshold = 0.05
);
rule!(
    rearm_shorter_than_the_debounce,
    DebounceZero,
    "stand_up.rearm_ticks",
    |c| c.stand_up.rearm_ticks = 2
);
rule!(
    holding_limit_above_the_torque_limit,
    TorqueLimitOutOfRange,
    "safety.holding_limit[1]",
    |c| c.safety.holding_limit[1] = 50.0
);
rule!(
    full_extension_outside_the_range,
    AngleLimitsOutsideMechanical,
    "safety.full_extension[3]",
    |c| c.safety.full_extension[3] = -0.3
);
rule!(
    limb_inertia_implausible,
    LimbInertiaOutOfRange,
    "walk_support.limb_inertia[2]",
    |c| c.walk_support.limb_inertia[2] = 50.0
);
rule!(
    monitor_extension_limit_below_the_envelope,
    MonitorThresholdOutOfRange,
    "monitor.extension_limit",
    |c| c.monitor.extension_limit = 2.0
);
rule!(
    monitor_phase_bound_below_a_timeout,
    MonitorThresholdOutOfRange,
    "monitor.max_phase_ticks",
    |c| c.monitor.max_phase_ticks = 1000
);
rule!(
    monitor_not_finite,
    NotFinite,
    "monitor.opposing_torque",
    |c| c.monitor.opposing_torque = f32::NAN
);
rule!(
    inertia_gain_beyond_the_cuff_bound,
    InertiaGainOutOfRange,
    "compensation.left_knee.inertia.gain",
    |c| c.compensation.left_knee.inertia.gain = -0.125
);
rule!(
    wearer_damping_beyond_the_table,
    InertiaGainOutOfRange,
    "compensation.left_hip.inertia.min_wearer_damping",
    |c| c.compensation.left_hip.inertia.min_wearer_damping = 9.0
);
