//! A hyperbolic tangent for the tick path: the smooth sign of the Coulomb friction term.
//!
//! `libm::tanhf` (musl's) is exact to an ulp but general: it calls `expm1f` for every
//! argument below 9, ≈ 67 instructions a call on the image, two calls a tick with the hips'
//! impedance compensation on. This one is Cephes' `tanhf` (Moshier) with Cephes' `expf`
//! inlined: below |x| = 0.625 its odd degree-11 polynomial; up to 9.5 `1 − 2 / (eˣ⁺ˣ + 1)`
//! with `e^y` reduced by `ln 2` split in two parts and a degree-6 polynomial scaled by an exact
//! power of two built from its bits; beyond 9.5 ±1, which is what `f32` rounds tanh to there.
//! All in `f32` `+ − × ÷`, which Rust never fuses and which host and FPv4-SP round alike, so
//! host and MCU compute the same bits (as [`super::sine`]). Accuracy: within 3 ulp of the true
//! tanh over |x| ≤ 20 (tested against `f64` below); NaN gives NaN.

/// Below this |x| the polynomial; at and above it the exponential.
const SMALL: f32 = 0.625;
/// From here on tanh x rounds to ±1 in `f32`.
const SATURATED: f32 = 9.5;
/// log₂ e.
const LOG2E: f32 = core::f32::consts::LOG2_E;
/// ln 2 in two parts (Cephes C1, C2): `n · LN2_HI` is exact for the `n` used here.
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;

/// tanh x, in `f32` arithmetic only (see the module doc). NaN gives NaN.
pub fn tanh(x: f32) -> f32 {
    let ax = x.abs();
    if ax < SMALL {
        let z = x * x;
        return ((((-5.704_988_7e-3 * z + 2.063_909e-2) * z - 5.373_971_6e-2) * z
            + 1.333_144_2e-1)
            * z
            - 3.333_328e-1)
            * z
            * x
            + x;
    }
    // NaN fails this comparison too, and leaves as NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let t = if !(ax < SATURATED) {
        if x.is_nan() {
            return x;
        }
        1.0
    } else {
        1.0 - 2.0 / (exp(ax + ax) + 1.0)
    };
    if x < 0.0 { -t } else { t }
}

/// e^y for 1.25 ≤ y < 19 (Cephes `expf`): `y = n ln 2 + r` with |r| ≤ ln 2 / 2, a degree-6
/// polynomial in r, scaled by 2ⁿ built from the exponent bits (n ≤ 28, so no overflow).
fn exp(y: f32) -> f32 {
    // y > 0, so the truncation is the floor.
    let n = (LOG2E * y + 0.5) as i32;
    let nf = n as f32;
    let r = (y - nf * LN2_HI) - nf * LN2_LO;
    let z = r * r;
    let p = (((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2)
        * r
        + 1.666_666_5e-1)
        * r
        + 0.5)
        * z
        + r
        + 1.0;
    p * f32::from_bits(((n + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::tanh;
    use crate::compensation::sine::tests::ulps;

    #[test]
    fn within_three_ulp_of_the_f64_tanh() {
        let mut worst = (0.0f64, 0.0f32);
        let mut x = -20.0f32;
        while x < 20.0 {
            let err = ulps(tanh(x), (x as f64).tanh());
            if err > worst.0 {
                worst = (err, x);
            }
            x += 1.0e-4;
        }
        // And densely where the two formulas meet and where it saturates.
        for base in [super::SMALL, super::SATURATED] {
            let mut x = base - 1e-3;
            while x < base + 1e-3 {
                let err = ulps(tanh(x), (x as f64).tanh());
                if err > worst.0 {
                    worst = (err, x);
                }
                x = f32::from_bits(x.to_bits() + 1);
            }
        }
        assert!(worst.0 <= 3.0, "worst error {} ulp at {}", worst.0, worst.1);
    }

    #[test]
    fn odd_monotonic_bounded_and_nan_through() {
        let mut last = -1.0f32;
        let mut x = -12.0f32;
        while x < 12.0 {
            let t = tanh(x);
            assert_eq!(tanh(-x).to_bits(), (-t).to_bits(), "odd at {x}");
            assert!(t >= last && t.abs() <= 1.0, "tanh({x}) = {t} after {last}");
            last = t;
            x += 1.0e-3;
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert_eq!(tanh(f32::MAX), 1.0);
        assert!(tanh(f32::NAN).is_nan());
    }
}
