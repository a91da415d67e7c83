//! Joint and leg indices: the one joint order used by every array in every frame.

/// Number of actuated joints: hip and knee on both legs.
pub const JOINTS: usize = 4;
/// Number of legs.
pub const LEGS: usize = 2;

/// A leg. `as usize` is its index in per-leg arrays (`frf_heel`, `frf_toe`, `phase`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Leg {
    /// Left leg, index 0.
    Left = 0,
    /// Right leg, index 1.
    Right = 1,
}

impl Leg {
    /// Both legs in array order.
    pub const ALL: [Leg; LEGS] = [Leg::Left, Leg::Right];

    /// The other leg: walking and stairs time one leg's phase shifts from the other foot's FRF.
    pub const fn other(self) -> Leg {
        match self {
            Leg::Left => Leg::Right,
            Leg::Right => Leg::Left,
        }
    }

    /// The hip joint of this leg.
    pub const fn hip(self) -> Joint {
        match self {
            Leg::Left => Joint::LeftHip,
            Leg::Right => Joint::RightHip,
        }
    }

    /// The knee joint of this leg.
    pub const fn knee(self) -> Joint {
        match self {
            Leg::Left => Joint::LeftKnee,
            Leg::Right => Joint::RightKnee,
        }
    }

    /// Lower-case name used in logs and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Leg::Left => "left",
            Leg::Right => "right",
        }
    }
}

/// An actuated joint. `as usize` is its index in every per-joint array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Joint {
    /// Left hip (flexion positive), index 0.
    LeftHip = 0,
    /// Left knee (flexion positive), index 1.
    LeftKnee = 1,
    /// Right hip (flexion positive), index 2.
    RightHip = 2,
    /// Right knee (flexion positive), index 3.
    RightKnee = 3,
}

impl Joint {
    /// All joints in array order.
    pub const ALL: [Joint; JOINTS] = [
        Joint::LeftHip,
        Joint::LeftKnee,
        Joint::RightHip,
        Joint::RightKnee,
    ];

    /// The leg this joint belongs to.
    pub const fn leg(self) -> Leg {
        match self {
            Joint::LeftHip | Joint::LeftKnee => Leg::Left,
            Joint::RightHip | Joint::RightKnee => Leg::Right,
        }
    }

    /// True for the two hips.
    pub const fn is_hip(self) -> bool {
        matches!(self, Joint::LeftHip | Joint::RightHip)
    }

    /// Snake-case name used in logs, CSV headers and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Joint::LeftHip => "left_hip",
            Joint::LeftKnee => "left_knee",
            Joint::RightHip => "right_hip",
            Joint::RightKnee => "right_knee",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_follow_the_one_joint_order() {
        for (i, j) in Joint::ALL.iter().enumerate() {
            assert_eq!(*j as usize, i);
        }
        assert_eq!(Leg::Left.hip() as usize, 0);
        assert_eq!(Leg::Right.knee() as usize, 3);
        assert_eq!(Joint::RightHip.leg(), Leg::Right);
        assert_eq!(Leg::Left.other(), Leg::Right);
    }
}
