//! The configuration error: which rule, which field, the value found and what is allowed.
//!
//! A profile is written by a person, so an error must say, in the profile's own words, what to
//! change: `walk.front_threshold = 2500 N: an FRF threshold must lie inside the load cell's
//! range; allowed: (0, 2000) N`. The error is a small `Copy` value (no heap: the firmware's
//! build script and the firmware itself use it too); its [`core::fmt::Display`] writes that
//! sentence. [`ConfigErrorKind`] has an explicit, stable discriminant per rule, so programs (and
//! tests) can match on the rule while people read the sentence.

use core::fmt;

/// The rule a configuration breaks: one variant per rule, codes stable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ConfigErrorKind {
    /// A value is NaN or infinite.
    NotFinite = 1,
    /// `sensors`: a minimum is not below its maximum, or a range is not positive.
    SensorLimitsInverted = 2,
    /// `debounce.ticks` is 0.
    DebounceZero = 3,
    /// A hysteresis band is negative or wider than the threshold it guards.
    HysteresisOutOfRange = 4,
    /// `ramp.assist_ticks` is 0.
    RampZero = 5,
    /// An FRF threshold is not inside (0, sensors.frf_max).
    FrfThresholdOutOfRange = 6,
    /// An assist torque magnitude is negative.
    AssistNegative = 7,
    /// An assist torque magnitude exceeds the joint's torque limit.
    AssistAboveLimit = 8,
    /// A phase timeout is 0 or longer than the longest assist the hazard log allows.
    TimeoutOutOfRange = 9,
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
    /// A PD gain is negative or beyond its ceiling.
    GainOutOfRange = 16,
    /// Walking support: a reference gain c is not positive.
    ReferenceGainNotPositive = 17,
    /// The support posture lies outside the anthropometric range.
    PostureOutOfRange = 18,
    /// The gait table leaves the anthropometric range.
    GaitTableOutOfRange = 19,
    /// The swing segment is not 0 ≤ start < end ≤ 1.
    SwingSegmentInvalid = 20,
    /// A torque limit is not in (0, the hard ceiling].
    TorqueLimitOutOfRange = 21,
    /// A torque-rate limit is not in (0, the hard ceiling].
    RateLimitOutOfRange = 22,
    /// An anthropometric minimum is not below its maximum.
    AngleLimitsInverted = 23,
    /// An anthropometric limit lies outside the mechanical (sensor) range.
    AngleLimitsOutsideMechanical = 24,
    /// The fade band is negative or wider than half a joint's range.
    FadeBandOutOfRange = 25,
    /// `safety.stale_ticks` is 0 or too long for the rate limit to matter.
    StaleTicksOutOfRange = 26,
    /// `safety.recovery_frames` is 0.
    RecoveryFramesZero = 27,
    /// `wearer.body_mass` is outside the range the thresholds are designed for.
    BodyMassOutOfRange = 28,
    /// A swing PD's damping ratio on the limb inertia is below the floor.
    DampingRatioTooLow = 29,
    /// A limb inertia is not positive or not plausible.
    LimbInertiaOutOfRange = 30,
    /// A safety-monitor threshold is out of its range.
    MonitorThresholdOutOfRange = 31,
    /// A compensation filter section's `a0` is not 1.
    FilterNotNormalised = 32,
    /// A compensation filter section has a pole on or outside the unit circle.
    FilterUnstable = 33,
    /// An identified parameter is out of range (inertia ≤ 0, or a negative viscous, gravity or
    /// Coulomb value).
    IdentifiedOutOfRange = 34,
    /// A virtual impedance value is below the lower end of Lee & Sankai 2005 Table 2.
    VirtualBelowTable2 = 35,
    /// The smooth-sign velocity `ε` is not positive.
    CoulombSmoothingNotPositive = 36,
    /// `gravity_sign` is not ±1 or `gravity_hip_coupling` is outside [−1, 1].
    GravityReferenceInvalid = 37,
    /// The admittance model's virtual inertia is not positive.
    AdmittanceInertiaNotPositive = 38,
    /// `phi`/`gamma` are not the zero-order-hold discretisation of the model at 1 kHz.
    AdmittanceDiscretisationMismatch = 39,
    /// The LQ tracker does not stabilise the observer's plant.
    TrackerUnstable = 40,
    /// A Kalman gain gives unstable estimation-error dynamics.
    ObserverUnstable = 41,
    /// An admittance limit (integral, tracking, torque) is not positive.
    LimitNotPositive = 42,
    /// `I_c` is positive or beyond the stability bound for the torque-sensor location.
    InertiaGainOutOfRange = 43,
    /// A plausibility check's threshold is out of its range.
    PlausibilityOutOfRange = 44,
    /// A virtual impedance value is above the upper end of Lee & Sankai 2005 Table 2 (the
    /// identified value itself).
    VirtualAboveTable2 = 45,
}

impl ConfigErrorKind {
    /// Why the rule exists, in a few words, for the message.
    pub const fn reason(self) -> &'static str {
        use ConfigErrorKind as K;
        match self {
            K::NotFinite => "every value must be a finite number",
            K::SensorLimitsInverted => "a sensor range needs its minimum below its maximum",
            K::DebounceZero => "a threshold must hold for at least one tick",
            K::HysteresisOutOfRange => {
                "a hysteresis band must be non-negative and narrower than its threshold"
            }
            K::RampZero => "an assist ramp must last at least one tick",
            K::FrfThresholdOutOfRange => "an FRF threshold must lie inside the load cell's range",
            K::AssistNegative => "an assist magnitude is a magnitude (its sign is the phase's)",
            K::AssistAboveLimit => "an assist must fit inside the joint's torque limit",
            K::TimeoutOutOfRange => {
                "every assist phase must end within the hazard log's longest assist"
            }
            K::StandUpThresholdsOutOfOrder => {
                "V_r must be below v_max_ratio · v_max, or phases 2 and 3 coincide"
            }
            K::StandUpRatioOutOfRange => "v_max_ratio is a fraction of V_max",
            K::AngleThresholdOutOfRange => {
                "an angle threshold must lie inside the anthropometric range"
            }
            K::SupportThresholdsOutOfOrder => {
                "a contact threshold α must not be below its release threshold β"
            }
            K::SupportDurationZero => "a duration must last at least one tick",
            K::WaitShorterThanSwing => "T_wait must be longer than the swing span",
            K::GainOutOfRange => "a PD gain must be non-negative and below its ceiling",
            K::ReferenceGainNotPositive => "a reference gain c must be positive",
            K::PostureOutOfRange => "the support posture must lie inside the anthropometric range",
            K::GaitTableOutOfRange => {
                "the tracked gait (c · table) must stay inside the anthropometric range"
            }
            K::SwingSegmentInvalid => "the swing segment needs 0 ≤ swing_start < swing_end ≤ 1",
            K::TorqueLimitOutOfRange => "a torque limit must be positive and below the ceiling",
            K::RateLimitOutOfRange => "a rate limit must be positive and below the ceiling",
            K::AngleLimitsInverted => "an angle limit needs its minimum below its maximum",
            K::AngleLimitsOutsideMechanical => {
                "an anthropometric limit must lie inside the mechanical stops (sensors)"
            }
            K::FadeBandOutOfRange => "the fade band must fit twice inside every joint's range",
            K::StaleTicksOutOfRange => {
                "a stale stream must be detected within a few ticks, and after at least one"
            }
            K::RecoveryFramesZero => "recovery needs at least one good frame",
            K::BodyMassOutOfRange => {
                "the FRF thresholds scale with body mass only over an adult range"
            }
            K::DampingRatioTooLow => {
                "the PD must damp the limb it moves (damping ratio on the limb inertia)"
            }
            K::LimbInertiaOutOfRange => "a limb inertia must be positive and plausible",
            K::MonitorThresholdOutOfRange => "a safety-monitor threshold must lie in its range",
            K::FilterNotNormalised => "a filter section's a0 must be 1",
            K::FilterUnstable => "a filter section must be stable (poles inside the unit circle)",
            K::IdentifiedOutOfRange => {
                "identified parameters need inertia > 0 and non-negative friction and gravity"
            }
            K::VirtualBelowTable2 => {
                "a virtual impedance must not go below Lee & Sankai 2005 Table 2's lowest setting"
            }
            K::VirtualAboveTable2 => {
                "a virtual impedance must not go above Lee & Sankai 2005 Table 2's highest \
                 setting, the identified value: more would make the exoskeleton add inertia, \
                 damping, weight or friction to the leg"
            }
            K::CoulombSmoothingNotPositive => "the smooth-sign velocity ε must be positive",
            K::GravityReferenceInvalid => {
                "gravity_sign must be ±1 and gravity_hip_coupling within [−1, 1]"
            }
            K::AdmittanceInertiaNotPositive => "the admittance model's inertia must be positive",
            K::AdmittanceDiscretisationMismatch => {
                "phi and gamma must be the zero-order hold of the model (regenerate with exo design lq)"
            }
            K::TrackerUnstable => {
                "the LQ gain must stabilise the observer's plant (regenerate with exo design lq)"
            }
            K::ObserverUnstable => {
                "the Kalman gain must give stable estimation error (regenerate with exo design kalman)"
            }
            K::LimitNotPositive => "an admittance limit must be positive",
            K::PlausibilityOutOfRange => {
                "a plausibility check must judge within a few tens of ms, above the sensors' \
                 noise, and cannot be switched off"
            }
            K::InertiaGainOutOfRange => {
                "I_c must be ≤ 0 and inside the stability bound for the torque-sensor location, \
                 with margin (Aguirre-Ollinger et al. 2010, eq (13))"
            }
        }
    }
}

/// The profile field an error is about: a dotted path as in the TOML profile, and the index
/// into an array field (joint order LH, LK, RH, RK; leg order left, right).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Field {
    /// Dotted path, e.g. `walk.front_threshold` or `compensation.left_knee.inertia.gain`.
    pub path: &'static str,
    /// Index into the array at `path`, if it is one.
    pub index: Option<u8>,
}

impl Field {
    /// A scalar field.
    pub const fn scalar(path: &'static str) -> Self {
        Self { path, index: None }
    }

    /// Element `index` of an array field.
    pub const fn element(path: &'static str, index: usize) -> Self {
        Self {
            path,
            index: Some(index as u8),
        }
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(i) => write!(f, "{}[{i}]", self.path),
            None => f.write_str(self.path),
        }
    }
}

/// A number as a person writes it: plain for everyday magnitudes, `1e30` for absurd ones.
struct Number(f32);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// One end of an allowed interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// No bound on this side.
    Unbounded,
    /// The value itself is allowed.
    Inclusive(f32),
    /// Only values strictly inside are allowed.
    Exclusive(f32),
}

impl Bound {
    /// True if `x` satisfies this bound as a lower bound.
    pub fn admits_from_below(self, x: f32) -> bool {
        match self {
            Bound::Unbounded => true,
            Bound::Inclusive(b) => x >= b,
            Bound::Exclusive(b) => x > b,
        }
    }

    /// True if `x` satisfies this bound as an upper bound.
    pub fn admits_from_above(self, x: f32) -> bool {
        match self {
            Bound::Unbounded => true,
            Bound::Inclusive(b) => x <= b,
            Bound::Exclusive(b) => x < b,
        }
    }
}

/// What the field may be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Allowed {
    /// Any finite number.
    Finite,
    /// An interval, with the unit of the field (empty for a ratio or a count).
    Range {
        /// Lower end.
        min: Bound,
        /// Upper end.
        max: Bound,
        /// Unit, e.g. `N`, `rad`, `kg m²`, `ticks`.
        unit: &'static str,
    },
    /// A condition on several values that no interval states (a matrix, a filter), in words.
    Condition(&'static str),
}

impl fmt::Display for Allowed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Allowed::Finite => f.write_str("a finite number"),
            Allowed::Condition(text) => f.write_str(text),
            Allowed::Range { min, max, unit } => {
                let sep = if unit.is_empty() { "" } else { " " };
                match (min, max) {
                    (Bound::Unbounded, Bound::Unbounded) => f.write_str("any value")?,
                    (Bound::Inclusive(a), Bound::Unbounded) => write!(f, "≥ {}", Number(a))?,
                    (Bound::Exclusive(a), Bound::Unbounded) => write!(f, "> {}", Number(a))?,
                    (Bound::Unbounded, Bound::Inclusive(b)) => write!(f, "≤ {}", Number(b))?,
                    (Bound::Unbounded, Bound::Exclusive(b)) => write!(f, "< {}", Number(b))?,
                    (lo, hi) => {
                        let (open, a) = match lo {
                            Bound::Inclusive(a) => ('[', a),
                            Bound::Exclusive(a) => ('(', a),
                            Bound::Unbounded => ('(', f32::NEG_INFINITY),
                        };
                        let (close, b) = match hi {
                            Bound::Inclusive(b) => (']', b),
                            Bound::Exclusive(b) => (')', b),
                            Bound::Unbounded => (')', f32::INFINITY),
                        };
                        write!(f, "{open}{}, {}{close}", Number(a), Number(b))?;
                    }
                }
                write!(f, "{sep}{unit}")
            }
        }
    }
}

/// A configuration value that breaks a rule: which rule, which field, the value found and what
/// is allowed. [`core::fmt::Display`] writes one sentence a profile's author can act on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConfigError {
    /// The rule broken.
    pub kind: ConfigErrorKind,
    /// The field that breaks it (for a rule between fields, the one to change).
    pub field: Field,
    /// The value found (NaN where the rule is about a whole matrix or filter).
    pub value: f32,
    /// What the field may be.
    pub allowed: Allowed,
}

impl ConfigError {
    /// An error for `field` holding `value`, allowed `allowed`.
    pub const fn new(kind: ConfigErrorKind, field: Field, value: f32, allowed: Allowed) -> Self {
        Self {
            kind,
            field,
            value,
            allowed,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.field)?;
        if !self.value.is_nan() || self.kind == ConfigErrorKind::NotFinite {
            write!(f, " = {}", Number(self.value))?;
            if let Allowed::Range { unit, .. } = self.allowed
                && !unit.is_empty()
                && self.value.is_finite()
            {
                write!(f, " {unit}")?;
            }
        }
        write!(f, ": {}; allowed: {}", self.kind.reason(), self.allowed)
    }
}

impl core::error::Error for ConfigError {}

/// Checks `value` against `[min, max]`; the error names `field`.
#[cfg_attr(feature = "checks-out-of-line", inline(never))]
pub(crate) fn check_range(
    kind: ConfigErrorKind,
    field: Field,
    value: f32,
    min: Bound,
    max: Bound,
    unit: &'static str,
) -> Result<(), ConfigError> {
    if min.admits_from_below(value) && max.admits_from_above(value) {
        Ok(())
    } else {
        Err(ConfigError::new(
            kind,
            field,
            value,
            Allowed::Range { min, max, unit },
        ))
    }
}

/// Checks every element of an array field against `[min, max]`.
#[cfg_attr(feature = "checks-out-of-line", inline(never))]
pub(crate) fn check_each(
    kind: ConfigErrorKind,
    path: &'static str,
    values: &[f32],
    min: Bound,
    max: Bound,
    unit: &'static str,
) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        check_range(kind, Field::element(path, i), *v, min, max, unit)?;
    }
    Ok(())
}

/// Checks that a scalar field is finite.
#[cfg_attr(feature = "checks-out-of-line", inline(never))]
pub(crate) fn check_finite(path: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(
            ConfigErrorKind::NotFinite,
            Field::scalar(path),
            value,
            Allowed::Finite,
        ))
    }
}

/// Checks that every element of an array field is finite (a matrix is flattened row by row).
#[cfg_attr(feature = "checks-out-of-line", inline(never))]
pub(crate) fn check_finite_each(path: &'static str, values: &[f32]) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(ConfigError::new(
                ConfigErrorKind::NotFinite,
                Field::element(path, i),
                *v,
                Allowed::Finite,
            ));
        }
    }
    Ok(())
}

/// An error about a condition no interval states (a matrix, a filter, a design).
#[cfg_attr(feature = "checks-out-of-line", inline(never))]
pub(crate) fn check_condition(
    ok: bool,
    kind: ConfigErrorKind,
    field: Field,
    condition: &'static str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::new(
            kind,
            field,
            f32::NAN,
            Allowed::Condition(condition),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Buf {
        bytes: [u8; 512],
        len: usize,
    }

    impl fmt::Write for Buf {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            let end = self.len + s.len();
            if end > self.bytes.len() {
                return Err(fmt::Error);
            }
            self.bytes[self.len..end].copy_from_slice(s.as_bytes());
            self.len = end;
            Ok(())
        }
    }

    fn text(e: &ConfigError) -> Buf {
        let mut b = Buf {
            bytes: [0; 512],
            len: 0,
        };
        fmt::write(&mut b, format_args!("{e}")).expect("fits");
        b
    }

    #[test]
    fn a_range_error_reads_as_one_sentence_with_field_value_and_interval() {
        let e = check_range(
            ConfigErrorKind::FrfThresholdOutOfRange,
            Field::scalar("walk.front_threshold"),
            2500.0,
            Bound::Exclusive(0.0),
            Bound::Exclusive(2000.0),
            "N",
        )
        .unwrap_err();
        let b = text(&e);
        assert_eq!(
            core::str::from_utf8(&b.bytes[..b.len]).unwrap(),
            "walk.front_threshold = 2500 N: an FRF threshold must lie inside the load cell's \
             range; allowed: (0, 2000) N"
        );
    }

    #[test]
    fn an_array_element_and_a_non_finite_value_are_named() {
        let e = check_finite_each("safety.torque_limit", &[1.0, 2.0, f32::NAN]).unwrap_err();
        let b = text(&e);
        assert_eq!(
            core::str::from_utf8(&b.bytes[..b.len]).unwrap(),
            "safety.torque_limit[2] = NaN: every value must be a finite number; allowed: a \
             finite number"
        );
    }
}
