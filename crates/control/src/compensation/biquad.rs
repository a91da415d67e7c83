//! Second-order sections in direct form II transposed: the one IIR filter of the compensation.
//!
//! Coefficients are `[b0, b1, b2, a0, a1, a2]` with `a0 = 1`, the convention of
//! `exo design filter` and of common signal-processing tools (scipy's `sos`), so a cascade is
//! copied from the design output into a profile unchanged. Direct form II transposed keeps two
//! states per section and has the best round-off behaviour of the two-state forms in floating
//! point, which matters for the 4 Hz sections whose poles sit close to z = 1 at 1 kHz.

/// One section's coefficients, `[b0, b1, b2, a0, a1, a2]`, `a0 = 1`.
pub type Sos = [f32; 6];

/// The state of one second-order section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Biquad {
    s1: f32,
    s2: f32,
}

impl Biquad {
    /// One sample through the section (`a0` is taken to be 1, as [`super::CompensationConfig::validate`] checks).
    #[inline]
    pub fn step(&mut self, c: &Sos, x: f32) -> f32 {
        let y = c[0] * x + self.s1;
        self.s1 = c[1] * x - c[4] * y + self.s2;
        self.s2 = c[2] * x - c[5] * y;
        y
    }

    /// Puts the section in its steady state for a constant input `x`, so a filter started on a
    /// non-zero signal does not ring. Returns the steady output.
    pub fn settle(&mut self, c: &Sos, x: f32) -> f32 {
        let y = dc_gain(c) * x;
        self.s1 = y - c[0] * x;
        self.s2 = c[2] * x - c[5] * y;
        y
    }

    /// Zero state.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// True if both states are finite.
    pub fn is_finite(&self) -> bool {
        self.s1.is_finite() && self.s2.is_finite()
    }

    /// The sum of every state [`Self::is_finite`] checks: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.s1 + self.s2
    }
}

/// A cascade of `N` sections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade<const N: usize> {
    sections: [Biquad; N],
}

impl<const N: usize> Default for Cascade<N> {
    fn default() -> Self {
        Self {
            sections: [Biquad::default(); N],
        }
    }
}

impl<const N: usize> Cascade<N> {
    /// One sample through all sections in order.
    #[inline]
    pub fn step(&mut self, c: &[Sos; N], x: f32) -> f32 {
        let mut y = x;
        for (s, c) in self.sections.iter_mut().zip(c.iter()) {
            y = s.step(c, y);
        }
        y
    }

    /// Steady state for a constant input (see [`Biquad::settle`]); returns the steady output.
    pub fn settle(&mut self, c: &[Sos; N], x: f32) -> f32 {
        let mut y = x;
        for (s, c) in self.sections.iter_mut().zip(c.iter()) {
            y = s.settle(c, y);
        }
        y
    }

    /// Zero state.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// True if every state is finite.
    pub fn is_finite(&self) -> bool {
        self.sections.iter().all(Biquad::is_finite)
    }

    /// The sum of every state of the sections: finite only if each of them is (an
    /// infinite or NaN term makes the sum infinite or NaN), so one comparison clears the
    /// common case; a non-finite sum may still be an overflow of finite states.
    pub fn state_sum(&self) -> f32 {
        self.sections.iter().map(Biquad::state_sum).sum()
    }
}

/// Gain at DC (z = 1): `(b0 + b1 + b2) / (1 + a1 + a2)`; 0 if the section has a pole at z = 1.
pub fn dc_gain(c: &Sos) -> f32 {
    let den = c[3] + c[4] + c[5];
    if den == 0.0 {
        0.0
    } else {
        (c[0] + c[1] + c[2]) / den
    }
}

/// Magnitude of the section's response at `f_hz` for sample rate `rate_hz` (for tests and docs;
/// not on the tick path).
pub fn magnitude(c: &Sos, f_hz: f32, rate_hz: f32) -> f32 {
    let w = 2.0 * core::f32::consts::PI * f_hz / rate_hz;
    let (s1, c1) = (libm::sinf(w), libm::cosf(w));
    let (s2, c2) = (libm::sinf(2.0 * w), libm::cosf(2.0 * w));
    // H(e^{jw}) = (b0 + b1 e^{-jw} + b2 e^{-2jw}) / (a0 + a1 e^{-jw} + a2 e^{-2jw})
    let nr = c[0] + c[1] * c1 + c[2] * c2;
    let ni = -(c[1] * s1 + c[2] * s2);
    let dr = c[3] + c[4] * c1 + c[5] * c2;
    let di = -(c[4] * s1 + c[5] * s2);
    libm::sqrtf((nr * nr + ni * ni) / (dr * dr + di * di))
}

/// True if the section's poles are strictly inside the unit circle (Jury: |a2| < 1 and
/// |a1| < 1 + a2, with a0 = 1).
pub fn is_stable(c: &Sos) -> bool {
    let (a1, a2) = (f64::from(c[4]), f64::from(c[5]));
    a2.abs() < 1.0 && a1.abs() < 1.0 + a2
}
