//! The trunk stabiliser: a virtual harness or walking frame acting on the trunk in the sagittal
//! plane. It holds the trunk's pitch and guides its forward motion; vertically it carries a
//! constant share of the body weight (zero where the task allows) and catches the trunk only if
//! it sags below a floor. Scaled down (`--stabiliser`), a push the wrong way shows as a fall or
//! a stumble instead of being absorbed.

use crate::body::BodyState;
use crate::scenario::motion::TrunkReference;

/// The stabiliser's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabiliser {
    /// Share of the body weight carried, 0–1.
    pub weight_support: f32,
    /// Forward guidance stiffness, N/m.
    pub kx: f32,
    /// Forward guidance damping, N s/m.
    pub dx: f32,
    /// Pitch stiffness, N m/rad.
    pub kp: f32,
    /// Pitch damping, N m s/rad.
    pub dp: f32,
    /// How far below the trunk's reference height the harness catches it, m.
    pub catch_depth: f32,
    /// Catch stiffness, N/m.
    pub kz: f32,
    /// Catch damping, N s/m.
    pub dz: f32,
    /// Hold the pelvis height at the reference too (seated tasks).
    pub hold_height: bool,
}

impl Stabiliser {
    /// A harness that holds the trunk's pitch and guides it forward, catching a fall 0.15 m
    /// below the planned pelvis height.
    pub fn harness() -> Self {
        Self {
            weight_support: 0.0,
            kx: 400.0,
            dx: 300.0,
            kp: 600.0,
            dp: 120.0,
            catch_depth: 0.15,
            kz: 20_000.0,
            dz: 2000.0,
            hold_height: false,
        }
    }

    /// Every stiffness and damping (and the weight support) multiplied by `s` (≥ 0); the catch
    /// floor stays where it is.
    pub fn scaled(&self, s: f32) -> Self {
        let s = s.max(0.0);
        Self {
            weight_support: self.weight_support * s,
            kx: self.kx * s,
            dx: self.dx * s,
            kp: self.kp * s,
            dp: self.dp * s,
            kz: self.kz * s,
            dz: self.dz * s,
            ..*self
        }
    }

    /// The force (forward, up) and pitch torque on the trunk, given the trunk's reference and
    /// state and the body's weight (N).
    pub fn force(&self, r: &TrunkReference, st: &BodyState, weight: f32) -> ([f32; 2], f32) {
        let fx = self.kx * (r.x - st.pelvis[0]) + self.dx * (r.vx - st.pelvis_velocity[0]);
        let mut fz = self.weight_support * weight;
        if self.hold_height {
            fz += self.kz * (r.z - st.pelvis[1]) - self.dz * st.pelvis_velocity[1];
        } else if st.pelvis[1] < r.z - self.catch_depth {
            fz += self.kz * (r.z - self.catch_depth - st.pelvis[1])
                - self.dz * st.pelvis_velocity[1].min(0.0);
        }
        let ty = self.kp * (r.pitch - st.pitch) - self.dp * st.pitch_rate;
        ([fx, fz], ty)
    }
}
