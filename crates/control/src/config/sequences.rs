//! The task sequences' configuration: HAL-3 walking, standing up and stairs (Kawamoto &
//! Sankai 2005) and HAL-5 walking support (Suzuki et al. 2007).

use super::REFERENCE_BODY_MASS;
use exo_frames::{JOINTS, LEGS};

/// HAL-3 walking: two phases per leg, timed by the other foot (Kawamoto & Sankai 2005 §3.3.1, Fig. 6a, 7a).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WalkConfig {
    /// V_lf / V_rf: other foot's front FRF for phase 1 → 2, N (Kawamoto & Sankai 2005 §4.2.1: 640 N).
    pub front_threshold: f32,
    /// V_lr / V_rr: other foot's rear FRF for phase 2 → 1, N (Kawamoto & Sankai 2005 §4.2.1: 180 N).
    pub rear_threshold: f32,
    /// Hip assist magnitude in phases 1 (flexion) and 2 (extension), N m (Kawamoto & Sankai 2005 §4.2.1: 8).
    pub hip_assist: f32,
    /// A phase lasting longer than this ends the sequence (both legs idle), ticks.
    pub phase_timeout_ticks: u32,
    /// A foot carrying less than this is in the air, N: a heel strike counts only after it
    /// (H-WALK-1), a phase-1 leg must get there within `lift_window_ticks`, and phase 1's hip
    /// flexion acts only on a leg in the air (H-WALK-3).
    pub lift_off_threshold: f32,
    /// Phase 1 ends (idle) if its leg has not lifted off within this many ticks (H-WALK-2).
    pub lift_window_ticks: u32,
}

impl Default for WalkConfig {
    fn default() -> Self {
        Self {
            front_threshold: 640.0,
            rear_threshold: 180.0,
            hip_assist: 8.0,
            phase_timeout_ticks: 2000,
            lift_off_threshold: 50.0,
            lift_window_ticks: 600,
        }
    }
}

/// HAL-3 standing up: four phases (Kawamoto & Sankai 2005 §3.3.2, Fig. 6b, 7b).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StandUpConfig {
    /// V_r: rear FRF of the right foot for phase 1 → 2, N (Kawamoto & Sankai 2005 §4.2.2: 60 N).
    pub rear_threshold: f32,
    /// V_max: the largest rear FRF of an unassisted stand-up, N (350 N / 0.8).
    pub v_max: f32,
    /// Fraction of V_max that shifts phase 2 → 3 (Kawamoto & Sankai 2005 §3.3.2: 80 %).
    pub v_max_ratio: f32,
    /// V_th: the right hip angle below which phase 3 → 4, rad (Kawamoto & Sankai 2005 §4.2.2: 0.1 rad).
    pub hip_threshold: f32,
    /// Hip assist magnitude in phases 2 and 3, N m (Kawamoto & Sankai 2005 §4.2.2: 24).
    pub hip_assist: f32,
    /// Knee assist magnitude in phases 2 and 3, N m (Kawamoto & Sankai 2005 §4.2.2: 24).
    pub knee_assist: f32,
    /// Phase 2 or 3 lasting longer than this ends the assist (idle, disarmed), ticks.
    pub phase_timeout_ticks: u32,
    /// The right hip is in the seated range above this flexion, rad (H-STAND-1, -2): ≈ 69°,
    /// below the ≈ 80–90° of sitting on a chair, above any standing posture but a deep bow.
    pub seated_hip_threshold: f32,
    /// The right knee is in the seated range above this flexion, rad (≈ 57°; standing bent
    /// over keeps the knee far straighter).
    pub seated_knee_threshold: f32,
    /// Ticks of seated posture (hip and knee seated, rear FRF below V_r) that arm phase 1.
    pub rearm_ticks: u16,
    /// Phase 3 also ends (phase 4) when the right knee is straighter than this, rad: the rise
    /// is complete whatever the hip does (a wearer standing with the hip at ≥ V_th, H-STAND-1).
    pub standing_knee_threshold: f32,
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
            seated_hip_threshold: 1.2,
            seated_knee_threshold: 1.0,
            rearm_ticks: 500,
            standing_knee_threshold: 0.2,
        }
    }
}

/// HAL-3 going up stairs: three phases per leg (Kawamoto & Sankai 2005 §3.3.3, Fig. 6c, 7c).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct StairsConfig {
    /// V_lf: the other foot's front FRF that starts phase 1, N (Kawamoto & Sankai 2005 §4.2.3: 160 N).
    pub other_front_threshold: f32,
    /// V_th: own hip angle for phase 1 → 2, rad (Kawamoto & Sankai 2005 §4.2.3: 0.9 rad).
    pub hip_threshold: f32,
    /// V_rf: own front FRF for phase 2 → 3, N (Kawamoto & Sankai 2005 §4.2.3: 160 N).
    pub own_front_threshold: f32,
    /// Hip flexion assist in phase 1, N m (Kawamoto & Sankai 2005 §4.2.3: 16).
    pub lift_hip_assist: f32,
    /// Hip extension assist in phase 3, N m (Kawamoto & Sankai 2005 §4.2.3: 12).
    pub push_hip_assist: f32,
    /// Knee extension assist in phase 3, N m (Kawamoto & Sankai 2005 §4.2.3: 20).
    pub push_knee_assist: f32,
    /// A phase lasting longer than this ends the sequence (both legs idle), ticks.
    pub phase_timeout_ticks: u32,
    /// A foot carrying less than this is in the air, N: phase 1's hip flexion acts only on a
    /// leg in the air, and the leg landing again (above it) ends phase 1 (H-STAIRS-1).
    pub lift_off_threshold: f32,
    /// Phase 1 ends (idle) if its foot has not lifted off within this many ticks, and phase 3
    /// if the other foot has not (the wearer stopped on a tread or at the top, H-STAIRS-2).
    pub lift_window_ticks: u32,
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
            lift_off_threshold: 50.0,
            lift_window_ticks: 600,
        }
    }
}

/// PD gains per joint, the diagonals of Suzuki et al. 2007, eq (16), in N m/rad and
/// N m s/rad.
///
/// The paper's gains (100 and 0.10) act on motor command voltages and it gives no conversion
/// to torque; read as 100 N m/rad and 0.10 N m s/rad they damp a hip or knee with a ratio of
/// 0.005–0.01, so a flaccid leg would ring (H-SUPPORT-1). The defaults keep the paper's
/// stiffness, 100 N m/rad, and derive the damping for a damping ratio of [`DESIGN_DAMPING_RATIO`]
/// on the limb inertia the PD moves ([`WalkSupportConfig::limb_inertia`]):
/// `K̂ = 2 ζ √(K I)`. [`Config::validate`] refuses any gain set below [`MIN_DAMPING_RATIO`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PdGains {
    /// K: angle-error gain per joint, N m/rad.
    pub k: [f32; JOINTS],
    /// K̂: velocity-error gain per joint, N m s/rad.
    pub k_hat: [f32; JOINTS],
}

/// The stiffness of the default PD gains, N m/rad (the paper's number, read as a torque gain).
pub const DEFAULT_PD_STIFFNESS: f32 = 100.0;
/// The damping ratio the default PD gains are designed for (critical damping: no overshoot of
/// a limb the wearer cannot brake).
pub const DESIGN_DAMPING_RATIO: f32 = 1.0;
/// The smallest damping ratio a profile's PD gains may give on the limb inertia.
pub const MIN_DAMPING_RATIO: f32 = 0.7;

impl PdGains {
    /// Stiffness `k` on every joint and the damping that gives `zeta` on `inertia`.
    pub fn for_damping_ratio(k: f32, zeta: f32, inertia: &[f32; JOINTS]) -> Self {
        Self {
            k: [k; JOINTS],
            k_hat: inertia.map(|i| 2.0 * zeta * libm::sqrtf(k * i)),
        }
    }

    /// The damping ratio of joint `j` on `inertia`, `K̂ / (2 √(K I))` (infinite for K = 0).
    pub fn damping_ratio(&self, j: usize, inertia: f32) -> f32 {
        let k = self.k[j];
        if k <= 0.0 {
            f32::INFINITY
        } else {
            self.k_hat[j] / (2.0 * libm::sqrtf(k * inertia))
        }
    }
}

impl Default for PdGains {
    fn default() -> Self {
        Self::for_damping_ratio(
            DEFAULT_PD_STIFFNESS,
            DESIGN_DAMPING_RATIO,
            &WalkSupportConfig::limb_inertia_for(REFERENCE_BODY_MASS),
        )
    }
}

/// The wearer's limb inertia about each joint for the reference subject, kg m², the leg
/// straight (the largest, so the damping ratio is at its lowest): the whole leg about the hip
/// and the shank and foot about the knee, from the segment masses, centre-of-mass positions and
/// radii of gyration of Winter 2009, Table 4.1, for 1.75 m (2.48 and 0.40 kg m² at 70 kg),
/// scaled to the reference body mass.
pub const REFERENCE_LIMB_INERTIA: [f32; JOINTS] = [2.83, 0.457, 2.83, 0.457];
/// The exoskeleton segment the PD moves with the limb, kg m²: the identified defaults of
/// `compensation.*.impedance.inertia` (hip 0.35, knee Lee & Sankai 2005 Table 1: 0.17).
pub const EXO_SEGMENT_INERTIA: [f32; JOINTS] = [0.35, 0.17, 0.35, 0.17];

/// HAL-5 intention-based walking support (Suzuki et al. 2007 §4.2–4.3, §5.1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct WalkSupportConfig {
    /// α_*h: heel-on (contact) threshold per foot's heel, N (Suzuki et al. 2007 §5.1: 50).
    pub alpha_heel: [f32; LEGS],
    /// α_*t: contact threshold per foot's toe, N (Suzuki et al. 2007 §5.1: 50).
    pub alpha_toe: [f32; LEGS],
    /// β_*h: toe-off (release) threshold per foot's heel, N (Suzuki et al. 2007 §5.1: 50).
    pub beta_heel: [f32; LEGS],
    /// β_*t: toe-off threshold per foot's toe, N (Suzuki et al. 2007 §5.1: 50).
    pub beta_toe: [f32; LEGS],
    /// T_wait of eq (9)–(10), ticks (Suzuki et al. 2007 §4.2: 5.0 s).
    pub t_wait_ticks: u32,
    /// Swing span, ticks (Suzuki et al. 2007 §5.1: 0.9 s).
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
    /// zero", Suzuki et al. 2007 §4.2–4.3).
    pub support_posture: [f32; JOINTS],
    /// The inertia each PD moves, kg m²: the wearer's limb beyond the joint plus the
    /// exoskeleton segment. The gains are checked against it for [`MIN_DAMPING_RATIO`].
    pub limb_inertia: [f32; JOINTS],
}

impl WalkSupportConfig {
    /// The limb inertia for a wearer of `body_mass` kg: the reference limb scaled by mass (at
    /// the reference height), plus the exoskeleton segment.
    pub fn limb_inertia_for(body_mass: f32) -> [f32; JOINTS] {
        let k = body_mass / REFERENCE_BODY_MASS;
        let mut out = [0.0; JOINTS];
        for (j, o) in out.iter_mut().enumerate() {
            *o = REFERENCE_LIMB_INERTIA[j] * k + EXO_SEGMENT_INERTIA[j];
        }
        out
    }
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
            limb_inertia: Self::limb_inertia_for(REFERENCE_BODY_MASS),
        }
    }
}
