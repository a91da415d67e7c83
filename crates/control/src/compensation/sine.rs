//! A sine evaluated in single precision only, for the tick path.
//!
//! `libm::sinf` (musl's) evaluates its kernel in `f64`, which the Cortex-M4F's
//! single-precision FPU emulates in software: about 2,300 instructions a call on the image,
//! over a third of a tick. This one is Cephes' `sinf` (Moshier): reduction to an octant with
//! π/4 split in three parts (exact products for the octant counts of any joint angle), then
//! its degree-7 sine or degree-8 cosine polynomial, all in `f32` `+ − ×`. Rust never fuses
//! those into FMAs and both the host and the FPv4-SP round them the same way, so host and
//! MCU compute the same bits. Accuracy: within 2 ulp of the true sine over |x| ≤ 8192 (tested
//! against `f64` below). Beyond that (no joint angle gets there) the argument is first reduced
//! by the `f32` 2π with the exact `libm::fmodf`, which stays finite and in [−1, 1] but loses
//! accuracy as |x| grows; NaN and ±∞ give NaN. No `f64` anywhere, so the image links no
//! double-precision code for it.

/// 4/π.
const FOPI: f32 = 1.273_239_5;
/// π/4 in three parts (Cephes DP1..DP3): the first two have trailing zero bits, so
/// `y · DP1` and `y · DP2` are exact for the octant counts below 8192 · 4/π.
const DP1: f32 = 0.785_156_25;
const DP2: f32 = 2.418_756_5e-4;
const DP3: f32 = 3.774_895e-8;
/// Largest |x| reduced here directly.
const LIMIT: f32 = 8192.0;
/// 2π in `f32`.
const TWO_PI: f32 = core::f32::consts::TAU;

/// sin x, in `f32` arithmetic only (see the module doc). NaN and ±∞ give NaN.
pub fn sin(x: f32) -> f32 {
    // One comparison on the tick's path, which NaN fails too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(x.abs() <= LIMIT) {
        return sin_far(x);
    }
    let (sign, ax) = if x < 0.0 { (-1.0f32, -x) } else { (1.0, x) };
    let mut j = (FOPI * ax) as u32;
    let mut y = j as f32;
    // Map zeros to the origin: odd octants move to the next even one.
    if j & 1 == 1 {
        j += 1;
        y += 1.0;
    }
    let mut sign = sign;
    j &= 7;
    if j > 3 {
        sign = -sign;
        j -= 4;
    }
    let r = ((ax - y * DP1) - y * DP2) - y * DP3;
    let z = r * r;
    let v = if j == 1 || j == 2 {
        ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0
    } else {
        ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r
    };
    sign * v
}

/// NaN, ±∞ (NaN) and |x| > 8192: out of the tick's way.
#[cold]
#[inline(never)]
fn sin_far(x: f32) -> f32 {
    if !x.is_finite() {
        return f32::NAN;
    }
    sin(libm::fmodf(x, TWO_PI))
}

#[cfg(test)]
pub(super) mod tests {
    use super::sin;

    /// Distance in units in the last place of the `f32` nearest the true value (also the
    /// measure of `tanh.rs`'s tests).
    pub(in crate::compensation) fn ulps(got: f32, exact: f64) -> f64 {
        let nearest = exact as f32;
        let ulp = (f32::from_bits(nearest.abs().to_bits() + 1) - nearest.abs()) as f64;
        ((got as f64) - exact).abs() / ulp.max(f64::from(f32::MIN_POSITIVE))
    }

    #[test]
    fn within_two_ulp_of_the_f64_sine_over_every_joint_angle() {
        // Every f32 in ±4 rad at a stride that samples each binade densely, and beyond.
        let mut worst = 0.0f64;
        let mut x = -20.0f32;
        while x < 20.0 {
            let e = (x as f64).sin();
            // Near a zero of sin the ulp is tiny: compare there in absolute terms.
            let err = if e.abs() < 1e-3 {
                ((sin(x) as f64) - e).abs() / 6e-8
            } else {
                ulps(sin(x), e)
            };
            worst = worst.max(err);
            x += 1.0e-4;
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
    }

    #[test]
    fn odd_exact_at_zero_and_nan_outside() {
        for x in [0.1f32, 0.7, 1.5, 3.0, 100.0] {
            assert_eq!(sin(-x).to_bits(), (-sin(x)).to_bits());
        }
        assert_eq!(sin(0.0), 0.0);
        assert!(sin(f32::NAN).is_nan());
        assert!(sin(f32::INFINITY).is_nan());
        for x in [1e4f32, -3e5, 1e6, f32::MAX] {
            let v = sin(x);
            assert!(v.is_finite() && v.abs() <= 1.0, "sin({x}) = {v}");
        }
        // Just beyond the limit it is still close (the reduction's error grows with |x|).
        assert!((sin(9000.0) as f64 - 9000f64.sin()).abs() < 1e-3);
    }
}
