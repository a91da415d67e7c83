//! The safety envelope's and the safety monitor's configuration.

use super::MAX_ASSIST_TICKS;
use exo_frames::JOINTS;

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
    /// Full extension per joint, rad: the knee straight (0) and the hip at the end of its
    /// normal extension range (−0.35 rad, 20°; the anthropometric limit is −0.4).
    pub full_extension: [f32; JOINTS],
    /// Band before full extension over which extension *assist* fades to zero and the whole
    /// extension torque is capped toward `holding_limit`, rad (H-EXT-1).
    pub extension_band: [f32; JOINTS],
    /// The largest extension torque at full extension, N m: small holding torques toward a
    /// straight posture (walking support's stance hold) stay allowed up to it.
    pub holding_limit: [f32; JOINTS],
    /// A rectangular assist starts to fade when its joint moves against it faster than this,
    /// rad/s (H-MOTION-1) …
    pub opposing_fade_start: f32,
    /// … and is zero from this opposing speed on, rad/s (at most the monitor's
    /// `opposing_velocity`, so the controller yields before the monitor would latch).
    pub opposing_fade_end: f32,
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
            full_extension: [-0.35, 0.0, -0.35, 0.0],
            extension_band: [0.15; JOINTS],
            holding_limit: [5.0; JOINTS],
            opposing_fade_start: 0.2,
            opposing_fade_end: 0.4,
        }
    }
}

/// The safety monitor's thresholds (see [`crate::monitor`], docs/safety/hazards.md). Fixed for a
/// run: they never change at run time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MonitorConfig {
    /// A foot carrying more than this is standing on the floor, N (≈ 0.2 body weight for the
    /// reference subject; scaled with body mass).
    pub standing_load: f32,
    /// Both knees straighter than this (with both feet loaded) is a standing posture, rad: a
    /// seated lean or a half squat loads the feet too, but is not standing.
    pub standing_knee: f32,
    /// Every joint slower than this is still, rad/s.
    pub still_velocity: f32,
    /// Standing still on both feet for this long arms the standing invariant, ticks.
    pub still_ticks: u32,
    /// The largest hip flexion torque (any mode, M1) and active-mode torque (M5) on a wearer
    /// standing still, N m.
    pub standing_torque_limit: f32,
    /// A hip flexed beyond this counts as upright or flexed for M1, rad (a hip extended further
    /// gets corrective flexion toward upright, which is no hazard).
    pub upright_hip: f32,
    /// Within this of full extension a joint is at full extension for M2, rad.
    pub extension_epsilon: f32,
    /// The largest extension torque at full extension, N m (M2); at least the envelope's
    /// `safety.holding_limit`.
    pub extension_limit: f32,
    /// A joint faster than this is moving, for M3, rad/s.
    pub opposing_velocity: f32,
    /// An active-mode torque above this against the motion counts for M3, N m.
    pub opposing_torque: f32,
    /// Opposing the motion for longer than this breaks M3, ticks.
    pub opposing_ticks: u32,
    /// An assisting phase lasting longer than this breaks M4, ticks (longer than every
    /// sequence's timeout, which is at most `MAX_ASSIST_TICKS`).
    pub max_phase_ticks: u32,
    /// Torque limit of walking support's safe state, a hold of the posture at the violation,
    /// N m.
    pub safe_hold_limit: f32,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            standing_load: 140.0,
            standing_knee: 0.4,
            still_velocity: 0.3,
            still_ticks: 1000,
            standing_torque_limit: 5.0,
            upright_hip: -0.05,
            extension_epsilon: 0.05,
            extension_limit: 6.0,
            opposing_velocity: 0.5,
            opposing_torque: 5.0,
            opposing_ticks: 300,
            max_phase_ticks: MAX_ASSIST_TICKS + 1000,
            safe_hold_limit: 30.0,
        }
    }
}

/// The plausibility checks (see [`crate::plausibility`], docs/safety/hazards.md H-SENSOR-2,
/// H-SENSOR-3, H-STREAM-2). Each count is of frames in which the reading's limb moves; none can
/// be switched off.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PlausibilityConfig {
    /// A joint whose tachometer reads faster than this is moving, rad/s (well above the
    /// tachometer's noise, well below a step's joint speeds of 1–5 rad/s).
    pub moving_velocity: f32,
    /// A non-zero FRF reading bit-identical over this many frames while its leg moves is
    /// stuck, frames (50 ms).
    pub frf_stuck_frames: u32,
    /// An angle bit-identical over this many frames while its joint moves is frozen, frames
    /// (20 ms: at 0.2 rad/s a 14-bit encoder counts every 2 ms).
    pub encoder_frozen_frames: u32,
    /// Every reading bit-identical over this many frames while a joint moves is a frozen
    /// stream, frames (10 ms).
    pub stream_frozen_frames: u32,
}

impl Default for PlausibilityConfig {
    fn default() -> Self {
        Self {
            moving_velocity: 0.2,
            frf_stuck_frames: 50,
            encoder_frozen_frames: 20,
            stream_frozen_frames: 10,
        }
    }
}
