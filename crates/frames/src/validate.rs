//! Validation of a sensor frame: every non-finite or out-of-range field, without allocation.

use crate::codes::Task;
use crate::joint::{JOINTS, Joint, Leg};
use crate::sensor::SensorFrame;

/// The ranges a valid sensor reading lies in. These are sensor and mechanism ranges (a
/// reading outside them is a broken sensor or cable), not the narrower anthropometric limits
/// the controller's safety envelope enforces.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SensorLimits {
    /// Lowest angle the mechanism can reach, per joint, rad.
    pub angle_min: [f32; JOINTS],
    /// Highest angle the mechanism can reach, per joint, rad.
    pub angle_max: [f32; JOINTS],
    /// Largest measurable |velocity|, rad/s.
    pub velocity_max: f32,
    /// Largest measurable |interaction torque|, N m.
    pub interaction_torque_max: f32,
    /// Lowest FRF accepted, N: a little below zero to allow for the sensor's offset noise.
    pub frf_min: f32,
    /// Full-scale FRF of the sensor, N.
    pub frf_max: f32,
}

impl SensorLimits {
    /// Defaults for a hip/knee exoskeleton: hip −0.6…2.2 rad, knee −0.2…2.4 rad (mechanical
    /// stops, flexion positive), 25 rad/s, 200 N m, FRF −5…2000 N.
    pub const DEFAULT: SensorLimits = SensorLimits {
        angle_min: [-0.6, -0.2, -0.6, -0.2],
        angle_max: [2.2, 2.4, 2.2, 2.4],
        velocity_max: 25.0,
        interaction_torque_max: 200.0,
        frf_min: -5.0,
        frf_max: 2000.0,
    };
}

impl Default for SensorLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One field of a [`SensorFrame`] that validation can reject.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FieldId {
    /// `angle[j]`.
    Angle(Joint),
    /// `velocity[j]` (checked only where measured).
    Velocity(Joint),
    /// `interaction_torque[j]`.
    InteractionTorque(Joint),
    /// `frf_heel[leg]`.
    FrfHeel(Leg),
    /// `frf_toe[leg]`.
    FrfToe(Leg),
    /// `task` names no [`Task`].
    Task,
    /// `velocity_measured` has bits above the joint count.
    VelocityMask,
}

impl FieldId {
    /// The bit of this field in [`InvalidFields`].
    pub const fn bit(self) -> u32 {
        let i = match self {
            FieldId::Angle(j) => j as u32,
            FieldId::Velocity(j) => 4 + j as u32,
            FieldId::InteractionTorque(j) => 8 + j as u32,
            FieldId::FrfHeel(l) => 12 + l as u32,
            FieldId::FrfToe(l) => 14 + l as u32,
            FieldId::Task => 16,
            FieldId::VelocityMask => 17,
        };
        1 << i
    }

    /// Every field, in bit order.
    pub const ALL: [FieldId; 18] = [
        FieldId::Angle(Joint::LeftHip),
        FieldId::Angle(Joint::LeftKnee),
        FieldId::Angle(Joint::RightHip),
        FieldId::Angle(Joint::RightKnee),
        FieldId::Velocity(Joint::LeftHip),
        FieldId::Velocity(Joint::LeftKnee),
        FieldId::Velocity(Joint::RightHip),
        FieldId::Velocity(Joint::RightKnee),
        FieldId::InteractionTorque(Joint::LeftHip),
        FieldId::InteractionTorque(Joint::LeftKnee),
        FieldId::InteractionTorque(Joint::RightHip),
        FieldId::InteractionTorque(Joint::RightKnee),
        FieldId::FrfHeel(Leg::Left),
        FieldId::FrfHeel(Leg::Right),
        FieldId::FrfToe(Leg::Left),
        FieldId::FrfToe(Leg::Right),
        FieldId::Task,
        FieldId::VelocityMask,
    ];

    /// The field's name as in the frame (`angle`, `frf_heel`, …).
    pub const fn field_name(self) -> &'static str {
        match self {
            FieldId::Angle(_) => "angle",
            FieldId::Velocity(_) => "velocity",
            FieldId::InteractionTorque(_) => "interaction_torque",
            FieldId::FrfHeel(_) => "frf_heel",
            FieldId::FrfToe(_) => "frf_toe",
            FieldId::Task => "task",
            FieldId::VelocityMask => "velocity_measured",
        }
    }

    /// The joint whose reading this is, for per-joint fields.
    pub const fn joint(self) -> Option<Joint> {
        match self {
            FieldId::Angle(j) | FieldId::Velocity(j) | FieldId::InteractionTorque(j) => Some(j),
            _ => None,
        }
    }

    /// The foot whose reading this is, for FRF fields.
    pub const fn leg(self) -> Option<Leg> {
        match self {
            FieldId::FrfHeel(l) | FieldId::FrfToe(l) => Some(l),
            _ => None,
        }
    }
}

/// The set of invalid fields of one frame, as a bit set (`FieldId::bit`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct InvalidFields(pub u32);

impl InvalidFields {
    /// True if every field was valid.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// True if this field was invalid.
    pub const fn contains(self, field: FieldId) -> bool {
        self.0 & field.bit() != 0
    }

    /// The invalid fields, in bit order.
    pub fn iter(self) -> impl Iterator<Item = FieldId> {
        FieldId::ALL.into_iter().filter(move |f| self.contains(*f))
    }

    /// True if any reading of this joint (angle, measured velocity, torque) was invalid.
    pub fn joint_invalid(self, joint: Joint) -> bool {
        self.iter().any(|f| f.joint() == Some(joint))
    }

    /// True if any FRF reading of this foot was invalid.
    pub fn foot_invalid(self, leg: Leg) -> bool {
        self.iter().any(|f| f.leg() == Some(leg))
    }

    fn mark(&mut self, field: FieldId, ok: bool) {
        if !ok {
            self.0 |= field.bit();
        }
    }
}

/// [`SensorLimits`] made ready for [`validate_prepared`]: every infinite bound replaced by the
/// largest finite `f32` of its sign. Then `lo ≤ x ≤ hi` alone rejects a NaN reading (it fails
/// both comparisons) and an infinite one (it fails one), so the tick needs no finiteness test
/// per reading; a NaN bound stays NaN and rejects every reading, as it does in the comparisons
/// of the original bound. The controller prepares its limits once per configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLimits(SensorLimits);

impl PreparedLimits {
    /// `limits` with each infinite bound made the largest finite one of its sign.
    pub fn new(limits: &SensorLimits) -> Self {
        // NaN fails both comparisons, so it is kept.
        let lower = |x: f32| if x < -f32::MAX { -f32::MAX } else { x };
        let upper = |x: f32| if x > f32::MAX { f32::MAX } else { x };
        Self(SensorLimits {
            angle_min: limits.angle_min.map(lower),
            angle_max: limits.angle_max.map(upper),
            velocity_max: upper(limits.velocity_max),
            interaction_torque_max: upper(limits.interaction_torque_max),
            frf_min: lower(limits.frf_min),
            frf_max: upper(limits.frf_max),
        })
    }
}

impl Default for PreparedLimits {
    fn default() -> Self {
        Self(SensorLimits::DEFAULT)
    }
}

/// `lo ≤ x ≤ hi`, which with finite or NaN bounds ([`PreparedLimits`]) also means `x` is
/// finite.
#[inline(always)]
fn within(x: f32, lo: f32, hi: f32) -> bool {
    x >= lo && x <= hi
}

/// `within(x, −max, max)` by one comparison: `|x| ≤ max` holds exactly when both bounds do
/// (NaN fails either way, a negative or NaN `max` admits nothing, `max = −0` only ±0 in both).
#[inline(always)]
fn within_magnitude(x: f32, max: f32) -> bool {
    x.abs() <= max
}

/// Lists every non-finite or out-of-range field of `frame` under `limits`.
pub fn validate(frame: &SensorFrame, limits: &SensorLimits) -> InvalidFields {
    validate_prepared(frame, &PreparedLimits::new(limits))
}

/// [`validate`] under limits prepared beforehand.
pub fn validate_prepared(frame: &SensorFrame, limits: &PreparedLimits) -> InvalidFields {
    let limits = &limits.0;
    let mut bad = InvalidFields::default();
    for j in Joint::ALL {
        let i = j as usize;
        bad.mark(
            FieldId::Angle(j),
            within(frame.angle[i], limits.angle_min[i], limits.angle_max[i]),
        );
        if frame.velocity_is_measured(i) {
            let v = limits.velocity_max;
            bad.mark(FieldId::Velocity(j), within_magnitude(frame.velocity[i], v));
        }
        let t = limits.interaction_torque_max;
        bad.mark(
            FieldId::InteractionTorque(j),
            within_magnitude(frame.interaction_torque[i], t),
        );
    }
    for l in Leg::ALL {
        let i = l as usize;
        bad.mark(
            FieldId::FrfHeel(l),
            within(frame.frf_heel[i], limits.frf_min, limits.frf_max),
        );
        bad.mark(
            FieldId::FrfToe(l),
            within(frame.frf_toe[i], limits.frf_min, limits.frf_max),
        );
    }
    bad.mark(FieldId::Task, Task::from_code(frame.task).is_some());
    bad.mark(
        FieldId::VelocityMask,
        frame.velocity_measured >> JOINTS == 0,
    );
    bad
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;

    fn good() -> SensorFrame {
        SensorFrame {
            angle: [0.1, 0.2, -0.1, 0.3],
            frf_heel: [300.0, 0.0],
            frf_toe: [10.0, 400.0],
            ..SensorFrame::default()
        }
    }

    #[test]
    fn a_plausible_frame_is_valid() {
        assert!(validate(&good(), &SensorLimits::DEFAULT).is_empty());
    }

    #[test]
    fn every_bad_field_is_listed() {
        let mut f = good();
        f.angle[1] = f32::NAN;
        f.interaction_torque[3] = f32::INFINITY;
        f.frf_heel[0] = -50.0;
        f.frf_toe[1] = 5000.0;
        f.task = 99;
        let bad = validate(&f, &SensorLimits::DEFAULT);
        let listed: [FieldId; 5] = [
            FieldId::Angle(Joint::LeftKnee),
            FieldId::InteractionTorque(Joint::RightKnee),
            FieldId::FrfHeel(Leg::Left),
            FieldId::FrfToe(Leg::Right),
            FieldId::Task,
        ];
        assert_eq!(bad.iter().count(), listed.len());
        for field in listed {
            assert!(bad.contains(field), "{field:?} not listed");
        }
        assert!(bad.joint_invalid(Joint::LeftKnee));
        assert!(!bad.joint_invalid(Joint::LeftHip));
        assert!(bad.foot_invalid(Leg::Right));
    }

    #[test]
    fn velocity_is_checked_only_where_measured() {
        let mut f = good();
        f.velocity[2] = f32::NAN;
        assert!(validate(&f, &SensorLimits::DEFAULT).is_empty());
        f.velocity_measured = 1 << 2;
        let bad = validate(&f, &SensorLimits::DEFAULT);
        assert!(bad.contains(FieldId::Velocity(Joint::RightHip)));
        f.velocity_measured = 1 << 6;
        assert!(validate(&f, &SensorLimits::DEFAULT).contains(FieldId::VelocityMask));
    }

    /// The plain definition: finite and within the bounds.
    fn within_by_definition(x: f32, lo: f32, hi: f32) -> bool {
        x.is_finite() && x >= lo && x <= hi
    }

    #[test]
    fn prepared_limits_decide_as_the_definition_does() {
        // Bounds finite (±0 too), infinite and NaN; readings at, just inside and just outside each
        // finite bound, and the non-finite and extreme ones.
        let bounds = [
            -0.6,
            2.4,
            25.0,
            -25.0,
            2000.0,
            -5.0,
            0.0,
            -0.0,
            f32::MAX,
            -f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let near = bounds
            .iter()
            .filter(|b| b.is_finite())
            .flat_map(|&v| [v, v.next_up(), v.next_down()]);
        let far = [
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            -0.0,
        ];
        let readings: std::vec::Vec<f32> = near.chain(far).collect();
        for &lo in &bounds {
            for &hi in &bounds {
                let limits = SensorLimits {
                    angle_min: [lo; JOINTS],
                    angle_max: [hi; JOINTS],
                    frf_min: lo,
                    frf_max: hi,
                    velocity_max: hi,
                    interaction_torque_max: hi,
                };
                for &x in &readings {
                    let mut f = good();
                    f.velocity_measured = 0b1111;
                    f.angle = [x; JOINTS];
                    f.velocity = [x; JOINTS];
                    f.interaction_torque = [x; JOINTS];
                    f.frf_heel = [x; 2];
                    f.frf_toe = [x; 2];
                    let bad = validate(&f, &limits);
                    let fields = [
                        (FieldId::Angle(Joint::LeftKnee), lo, hi),
                        (FieldId::FrfToe(Leg::Right), lo, hi),
                        (FieldId::Velocity(Joint::RightHip), -hi, hi),
                        (FieldId::InteractionTorque(Joint::LeftHip), -hi, hi),
                    ];
                    for (field, l, h) in fields {
                        assert_eq!(
                            bad.contains(field),
                            !within_by_definition(x, l, h),
                            "{field:?}: {x} in [{l}, {h}]"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn frames_round_trip_through_bytes() {
        use zerocopy::{FromBytes, IntoBytes};
        let f = good();
        let bytes = f.as_bytes();
        assert_eq!(bytes.len(), 88);
        let back = SensorFrame::read_from_bytes(bytes).expect("exact size");
        assert_eq!(back, f);
        assert!(SensorFrame::read_from_bytes(&bytes[..87]).is_err());
    }
}
