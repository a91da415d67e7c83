//! The safety envelope, applied to every joint after every controller, in every build.
//!
//! In this order, per joint:
//!
//! 1. **Safe torque**: a joint whose input is invalid or stale (decided by [`crate::input`])
//!    is commanded the *safe torque*, defined as **zero actuator torque** (the joint is left
//!    to the wearer, the drive backdriven). A non-finite requested torque is treated as 0.
//! 2. **Angle fade**: within `fade_band` of an anthropometric limit, the torque *pushing
//!    toward* that limit is scaled by the remaining distance over the band (1 at the band's
//!    edge, 0 at and beyond the limit). Torque pushing away from the limit is never faded.
//! 3. **Extension cap** (H-EXT-1): within `extension_band` of full extension, the torque toward
//!    extension is capped: at `holding_limit` over the first half of the band (and beyond full
//!    extension), then rising linearly to `torque_limit` at the band's edge. The
//!    phase sequences' rectangular extension *assist* is already faded to zero over the same
//!    band by [`extension_fade`] before the sum; the cap bounds everything else (tracking,
//!    compensation) to a holding torque at a straight joint.
//! 4. **Torque limit**: `|τ| ≤ torque_limit`.
//! 5. **Rate limit**: `|τ − τ_prev| ≤ rate_limit · DT` per tick, including the way down to the
//!    safe torque, so even a fault never steps the actuator (24 N m reach zero in 24 ms at the
//!    default 1000 N m/s). Because the previous torque is within the limit, so is the result.
//!    The one exception is the extension cap: an extension torque the rate limit would hold
//!    beyond the cap at this angle drops to the cap at once (a joint straightening faster than
//!    the cap falls at the rate step, H-EXT-1; dropping only lowers an extension torque).
//!
//! Every clipping sets its [`exo_frames::safety_bits`] bit and [`Fault`] flag.

use crate::DT;
use crate::config::SafetyConfig;
use exo_frames::{Fault, FaultFlags, JOINTS, safety_bits};

/// `x` clamped into `[lo, hi]`; NaN maps to `fallback`. Never panics, whatever the bounds.
pub fn clamp_or(x: f32, lo: f32, hi: f32, fallback: f32) -> f32 {
    if x.is_nan() {
        fallback
    } else {
        clamp(x, lo, hi)
    }
}

/// `x` clamped into `[lo, hi]`, a NaN `x` returned as it is: for a value that cannot be NaN,
/// or whose fallback would be NaN itself. A NaN bound clamps nothing on its side. Never
/// panics, whatever the bounds (unlike `f32::clamp`).
pub fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    clamp_flagged(x, lo, hi).0
}

/// [`clamp`] and whether it clipped, from the same comparisons: for a non-NaN `x` the flag is
/// exactly `clamp(x, lo, hi) != x`.
#[inline(always)]
fn clamp_flagged(x: f32, lo: f32, hi: f32) -> (f32, bool) {
    if x < lo {
        (lo, true)
    } else if x > hi {
        (hi, true)
    } else {
        (x, false)
    }
}

/// What the envelope did this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvelopeOutput {
    /// Commanded torque per joint, N m.
    pub torque: [f32; JOINTS],
    /// Per-joint [`safety_bits`] of the clipping actions.
    pub bits: [u8; JOINTS],
    /// The limiting faults raised.
    pub faults: FaultFlags,
}

/// The envelope's per-joint constants, computed from the [`SafetyConfig`] once (in
/// [`crate::derived::Derived::new`]) instead of every tick, with the very `f32` operations the
/// tick performed, so the results are the same bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvelopeLimits {
    /// `rate_limit · DT`: the largest change of torque per tick, N m.
    pub rate_step: [f32; JOINTS],
    /// The extension cap's holding torque, `min(holding_limit, torque_limit)`, N m.
    pub hold: [f32; JOINTS],
    /// Half the extension band (where the cap starts to rise), rad.
    pub cap_half: [f32; JOINTS],
    /// Full extension plus half the band (where the cap rises from), rad.
    pub cap_from: [f32; JOINTS],
}

impl EnvelopeLimits {
    /// The constants of `config`.
    pub fn new(config: &SafetyConfig) -> Self {
        let mut l = Self::default();
        for j in 0..JOINTS {
            let limit = config.torque_limit[j];
            l.rate_step[j] = config.rate_limit[j] * DT;
            l.hold[j] = config.holding_limit[j].min(limit);
            let half = 0.5 * config.extension_band[j];
            l.cap_half[j] = half;
            l.cap_from[j] = config.full_extension[j] + half;
        }
        l
    }
}

/// The envelope's memory: the last commanded torque (for the rate limit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Envelope {
    last: [f32; JOINTS],
}

/// The fade factor of a torque `torque` at `angle` between `min` and `max`, if it is below 1
/// (`None`: no fade). Where the factor is 1 by the usual case's compare, no second compare
/// with 1 follows.
fn fade(torque: f32, angle: f32, min: f32, max: f32, band: f32) -> Option<f32> {
    let room = if torque > 0.0 {
        max - angle
    } else if torque < 0.0 {
        angle - min
    } else {
        return None;
    };
    if band > 0.0 {
        if room >= band {
            // `at_most_one`'s usual case: the factor is 1.
            None
        } else {
            // and its other case, the full computation.
            let f = clamp_or(room / band, 0.0, 1.0, 0.0);
            (f < 1.0).then_some(f)
        }
    } else if room > 0.0 {
        None
    } else {
        Some(0.0)
    }
}

/// `clamp_or(num / den, 0, 1, 0)` for `den > 0`, with the usual case, `num ≥ den`, decided by
/// one compare instead of a division and its clamp: a correctly rounded division is monotonic
/// in its numerator, so `num / den ≥ den / den = 1` there and the clamp gives 1, exactly as the
/// full computation (which every other `num`, NaN included, takes).
#[inline(always)]
fn at_most_one(num: f32, den: f32) -> f32 {
    if num >= den {
        1.0
    } else {
        clamp_or(num / den, 0.0, 1.0, 0.0)
    }
}

/// The fraction, 0 … 1, of an extension (negative) torque allowed at `angle` by a band of
/// width `band` before full extension `full`: 0 at and beyond full extension, 1 at the band's
/// edge and beyond. A flexion torque is never faded.
fn extension_fraction(torque: f32, angle: f32, full: f32, band: f32) -> f32 {
    if torque >= 0.0 {
        1.0
    } else if band > 0.0 {
        at_most_one(angle - full, band)
    } else if angle > full {
        1.0
    } else {
        0.0
    }
}

/// A rectangular *assist* toward extension faded to zero over the band before full extension
/// (H-EXT-1): the assist of standing up's phase 3 and the stairs' phase 3 never pushes a
/// straight knee or an extended hip further.
pub fn extension_fade(config: &SafetyConfig, joint: usize, assist: f32, angle: f32) -> f32 {
    let (Some(full), Some(band)) = (
        config.full_extension.get(joint),
        config.extension_band.get(joint),
    ) else {
        return 0.0;
    };
    assist * extension_fraction(assist, angle, *full, *band)
}

/// A rectangular assist faded by its joint's motion (H-MOTION-1): full while the joint moves
/// with the assist, at rest, or against it slower than `opposing_fade_start`; zero when it moves
/// against the assist faster than `opposing_fade_end`; linear between. A phase sequence's
/// assist thus never keeps pushing against what the wearer is doing (an aborted step, a sit-back
/// before the sequence sees it), whatever its phase logic.
pub fn motion_gate(config: &SafetyConfig, assist: f32, velocity: f32) -> f32 {
    if !velocity.is_finite() {
        return 0.0;
    }
    if assist == 0.0 {
        return assist;
    }
    let against = if assist > 0.0 { -velocity } else { velocity };
    let span = config.opposing_fade_end - config.opposing_fade_start;
    let f = if span > 0.0 {
        at_most_one(config.opposing_fade_end - against, span)
    } else if against < config.opposing_fade_end {
        1.0
    } else {
        0.0
    };
    assist * f
}

impl Envelope {
    /// The last commanded torque per joint, N m.
    pub fn last(&self) -> [f32; JOINTS] {
        self.last
    }

    /// Applies the envelope to `requested`; `safe[j]` forces joint `j` to the safe torque.
    pub fn apply(
        &mut self,
        config: &SafetyConfig,
        requested: &[f32; JOINTS],
        angle: &[f32; JOINTS],
        safe: &[bool; JOINTS],
    ) -> EnvelopeOutput {
        self.apply_with(config, &EnvelopeLimits::new(config), requested, angle, safe)
    }

    /// [`Self::apply`] with the constants of `config` computed beforehand (`limits` must be
    /// `EnvelopeLimits::new(config)`: the controller keeps them in its
    /// [`crate::derived::Derived`]).
    pub fn apply_with(
        &mut self,
        config: &SafetyConfig,
        limits: &EnvelopeLimits,
        requested: &[f32; JOINTS],
        angle: &[f32; JOINTS],
        safe: &[bool; JOINTS],
    ) -> EnvelopeOutput {
        let mut out = EnvelopeOutput::default();
        // Joint by joint with the index a constant, so each joint's configuration, constants
        // and state are at fixed offsets (looped over `j`, each needs its address computed).
        const { assert!(JOINTS == 4, "one apply_joint per joint") };
        let c = (config, limits);
        self.apply_joint::<0>(c, requested[0], angle[0], safe[0], &mut out);
        self.apply_joint::<1>(c, requested[1], angle[1], safe[1], &mut out);
        self.apply_joint::<2>(c, requested[2], angle[2], safe[2], &mut out);
        self.apply_joint::<3>(c, requested[3], angle[3], safe[3], &mut out);
        out
    }

    /// [`Self::apply_with`] for joint `J`: its request, angle and safe flag.
    #[inline(always)]
    fn apply_joint<const J: usize>(
        &mut self,
        (config, limits): (&SafetyConfig, &EnvelopeLimits),
        requested: f32,
        angle: f32,
        safe: bool,
        out: &mut EnvelopeOutput,
    ) {
        let j = J;
        let mut bits = 0;
        let mut t = if safe || !requested.is_finite() {
            0.0
        } else {
            requested
        };
        if !safe
            && let Some(f) = fade(
                t,
                angle,
                config.angle_min[j],
                config.angle_max[j],
                config.fade_band,
            )
        {
            t *= f;
            bits |= safety_bits::ANGLE_FADE;
            out.faults.set(Fault::AngleLimit);
        }
        let limit = config.torque_limit[j];
        // The extension cap at this angle, where the joint is inside its band.
        let mut cap = None;
        // Beyond the band's edge (`angle − cap_from ≥ cap_half` with a positive half band)
        // the fraction below is at least 1 and there is no cap: the usual case, decided
        // by one subtraction and compare instead of a division and its clamp. Every angle
        // it does not decide (inside the band, NaN, a zero band) takes the full
        // computation, so the cap is the same bit for bit.
        let beyond = limits.cap_half[j] > 0.0 && angle - limits.cap_from[j] >= limits.cap_half[j];
        if !safe && !beyond {
            let hold = limits.hold[j];
            // The cap is the holding limit over the first half of the band, then rises
            // to the torque limit at the band's edge.
            let f = extension_fraction(-1.0, angle, limits.cap_from[j], limits.cap_half[j]);
            if f < 1.0 {
                let c = hold + (limit - hold) * f;
                cap = Some(c);
                if t < -c {
                    t = -c;
                    bits |= safety_bits::EXTENSION_CAP;
                    out.faults.set(Fault::AngleLimit);
                }
            }
        }
        // `t` is never NaN here: a non-finite request was replaced by 0, the fade is a
        // fraction in [0, 1] and the cap is applied only where `t < −c` holds (so not to a NaN
        // cap); nor is `limited` below, whose bounds clamp nothing when NaN. So neither clamp
        // needs a NaN case (test `the_envelope_never_commands_nan`).
        let (limited, torque_limited) = clamp_flagged(t, -limit, limit);
        if torque_limited {
            bits |= safety_bits::TORQUE_LIMITED;
            out.faults.set(Fault::TorqueLimited);
        }
        let step = limits.rate_step[j];
        let last = self.last[j];
        let (mut rated, rate_limited) = clamp_flagged(limited, last - step, last + step);
        if rate_limited {
            bits |= safety_bits::RATE_LIMITED;
            out.faults.set(Fault::RateLimited);
        }
        // H-EXT-1: the rate limit never holds an extension torque beyond the cap. A joint
        // straightening fast (a knee at 3.8 rad/s crosses the cap's rising half in 20 ms,
        // where the cap falls by 1.8 N m a tick against a rate step of 1) would otherwise
        // reach full extension still pushed by the torque of a tick before; dropping that
        // torque to the cap at once only lowers an extension torque (monitor M2).
        if let Some(c) = cap
            && rated < -c
        {
            rated = -c;
            bits |= safety_bits::EXTENSION_CAP;
            out.faults.set(Fault::AngleLimit);
        }
        self.last[j] = rated;
        out.torque[j] = rated;
        out.bits[j] = bits;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> SafetyConfig {
        SafetyConfig {
            rate_limit: [1e9; JOINTS],
            ..SafetyConfig::default()
        }
    }

    #[test]
    fn only_the_component_toward_a_limit_fades() {
        let mut e = Envelope::default();
        let c = config();
        // Left hip 0.05 rad below its 2.0 rad limit with a 0.1 rad band: half the flexion.
        let out = e.apply(
            &c,
            &[10.0, 0.0, 0.0, 0.0],
            &[1.95, 0.5, 0.0, 0.5],
            &[false; 4],
        );
        assert!((out.torque[0] - 5.0).abs() < 1e-4);
        assert_ne!(out.bits[0] & safety_bits::ANGLE_FADE, 0);
        let out = e.apply(
            &c,
            &[-10.0, 0.0, 0.0, 0.0],
            &[1.95, 0.5, 0.0, 0.5],
            &[false; 4],
        );
        assert_eq!(out.torque[0], -10.0);
        // Beyond the limit: nothing toward it.
        let out = e.apply(
            &c,
            &[10.0, 0.0, 0.0, 0.0],
            &[2.1, 0.5, 0.0, 0.5],
            &[false; 4],
        );
        assert_eq!(out.torque[0], 0.0);
    }

    #[test]
    fn torque_and_rate_limits_hold() {
        let mut e = Envelope::default();
        let c = SafetyConfig::default();
        let out = e.apply(&c, &[100.0, -100.0, f32::NAN, 0.5], &[0.5; 4], &[false; 4]);
        assert_eq!(out.torque, [1.0, -1.0, 0.0, 0.5]);
        assert!(out.faults.contains(Fault::RateLimited));
        for _ in 0..100 {
            e.apply(&c, &[100.0; 4], &[0.5; 4], &[false; 4]);
        }
        let out = e.apply(&c, &[100.0; 4], &[0.5; 4], &[false; 4]);
        assert_eq!(out.torque, [40.0; 4]);
        assert!(out.faults.contains(Fault::TorqueLimited));
        // The safe torque is reached through the rate limit.
        let out = e.apply(&c, &[100.0; 4], &[0.5; 4], &[true; 4]);
        assert_eq!(out.torque, [39.0; 4]);
    }

    #[test]
    fn extension_torque_at_a_straight_knee_is_capped_at_the_holding_limit() {
        let mut e = Envelope::default();
        let c = config();
        // Left knee straight (0 rad) and up to half the band (0.075 rad): −24 N m capped to −5;
        // at 3/4 of the band: 5 + 35 / 2 = 22.5; flexion untouched.
        for knee in [0.0, 0.07] {
            let angle = [0.5, knee, 0.5, 0.0];
            let out = e.apply(&c, &[0.0, -24.0, 0.0, 10.0], &angle, &[false; 4]);
            assert_eq!(out.torque[1], -5.0);
            assert_ne!(out.bits[1] & safety_bits::EXTENSION_CAP, 0);
            assert_eq!(out.torque[3], 10.0);
        }
        let angle = [0.5, 0.1125, 0.5, 0.0];
        let out = e.apply(&c, &[0.0, -24.0, 0.0, 0.0], &angle, &[false; 4]);
        assert!((out.torque[1] + 22.5).abs() < 1e-3, "{}", out.torque[1]);
        // The assist fade: zero at full extension, half at mid-band, none beyond the band.
        assert_eq!(extension_fade(&c, 1, -24.0, 0.0), 0.0);
        assert!((extension_fade(&c, 1, -24.0, 0.075) + 12.0).abs() < 1e-4);
        assert_eq!(extension_fade(&c, 1, -24.0, 0.5), -24.0);
        assert_eq!(extension_fade(&c, 1, 24.0, 0.0), 24.0);
    }

    /// H-EXT-1 with the rate limit on: a knee straightening at 3.8 rad/s under a −30 N m
    /// request (the QEMU proof's stairs) reaches the cap's holding half with the torque of the
    /// ticks before; the rate limit must not hold it there. Every output stays within the cap
    /// at its angle, and at 0.05 rad (the monitor's M2 zone) it is the holding limit.
    #[test]
    fn the_rate_limit_never_holds_an_extension_torque_beyond_the_cap() {
        let mut e = Envelope::default();
        let c = SafetyConfig::default();
        let (hold, limit) = (c.holding_limit[1], c.torque_limit[1]);
        let band = c.extension_band[1];
        let cap_at = |a: f32| {
            let f = ((a - (c.full_extension[1] + band / 2.0)) / (band / 2.0)).clamp(0.0, 1.0);
            hold + (limit - hold) * f
        };
        // Build up the extension torque away from the band.
        for _ in 0..100 {
            e.apply(
                &c,
                &[0.0, -30.0, 0.0, 0.0],
                &[0.5, 0.5, 0.5, 0.5],
                &[false; 4],
            );
        }
        let mut knee = 0.3f32;
        let mut reached_hold = false;
        while knee > 0.05 {
            knee -= 3.8e-3;
            let out = e.apply(
                &c,
                &[0.0, -30.0, 0.0, 0.0],
                &[0.5, knee, 0.5, 0.5],
                &[false; 4],
            );
            assert!(
                out.torque[1] >= -cap_at(knee) - 1e-4,
                "{} N m at {knee} rad, cap {}",
                out.torque[1],
                cap_at(knee)
            );
            reached_hold |= out.torque[1] == -hold;
        }
        assert!(reached_hold);
    }

    /// `at_most_one`'s compare decides exactly what the division and clamp decide.
    #[test]
    fn a_fraction_decided_by_its_compare_is_the_full_computation() {
        // The 2 000 numerators nearest each denominator on both sides, and the odd ones.
        for den in [0.05f32, 0.1, 0.3, 0.35, 1.0, 1e-6, 7.3] {
            let mut num = den;
            for _ in 0..1000 {
                num = f32::from_bits(num.to_bits() - 1);
            }
            for _ in 0..2000 {
                let full = clamp_or(num / den, 0.0, 1.0, 0.0);
                assert_eq!(
                    at_most_one(num, den).to_bits(),
                    full.to_bits(),
                    "{num} / {den}"
                );
                num = f32::from_bits(num.to_bits() + 1);
            }
            for num in [
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                0.0,
                -0.0,
                -den,
                1e30,
            ] {
                let full = clamp_or(num / den, 0.0, 1.0, 0.0);
                assert_eq!(
                    at_most_one(num, den).to_bits(),
                    full.to_bits(),
                    "{num} / {den}"
                );
            }
        }
    }

    /// The shortcut past the band's edge decides exactly what the full computation decides:
    /// for the angles a few thousand ulps either side of the edge, the capped torque is the
    /// cap of `extension_fraction` (or none where that fraction is 1), bit for bit.
    #[test]
    fn the_cap_at_the_band_edge_is_the_full_computation() {
        let mut c = SafetyConfig {
            rate_limit: [1e6; JOINTS],
            ..SafetyConfig::default()
        };
        let limits = EnvelopeLimits::new(&c);
        let (hold, limit) = (limits.hold[1], c.torque_limit[1]);
        let edge = limits.cap_from[1] + limits.cap_half[1];
        let mut a = edge;
        for _ in 0..3000 {
            a = a.next_down();
        }
        let (mut capped, mut free) = (0, 0);
        for _ in 0..6000 {
            let f = extension_fraction(-1.0, a, limits.cap_from[1], limits.cap_half[1]);
            let expect = if f < 1.0 {
                capped += 1;
                -(hold + (limit - hold) * f)
            } else {
                free += 1;
                -limit
            };
            let out = Envelope::default().apply(
                &c,
                &[0.0, -1e3, 0.0, 0.0],
                &[0.5, a, 0.5, 0.5],
                &[false; 4],
            );
            assert_eq!(out.torque[1].to_bits(), expect.to_bits(), "at {a} rad");
            a = a.next_up();
        }
        assert!(capped > 0 && free > 0, "{capped} capped, {free} free");
        // A zero band caps at full extension itself (the shortcut needs a positive band).
        c.extension_band = [0.0; JOINTS];
        let out = Envelope::default().apply(
            &c,
            &[0.0, -1e3, 0.0, 0.0],
            &[0.5, 0.0, 0.5, 0.5],
            &[false; 4],
        );
        assert_eq!(out.torque[1], -hold);
    }

    #[test]
    fn an_assist_fades_when_the_joint_moves_against_it() {
        let c = SafetyConfig::default();
        assert_eq!(motion_gate(&c, 8.0, 2.0), 8.0, "with the motion");
        assert_eq!(motion_gate(&c, 8.0, -0.1), 8.0, "slowly against");
        assert!((motion_gate(&c, 8.0, -0.3) - 4.0).abs() < 1e-5, "half way");
        assert_eq!(motion_gate(&c, 8.0, -0.5), 0.0, "against");
        assert_eq!(
            motion_gate(&c, -24.0, 0.5),
            0.0,
            "extension against flexion"
        );
        assert_eq!(motion_gate(&c, -24.0, f32::NAN), 0.0);
    }

    /// Requests, angles and the last torque NaN, infinite and extreme, with every joint safe
    /// or not, also under a configuration with non-finite limits (not a valid one): no NaN
    /// ever leaves the envelope, nor enters its state.
    #[test]
    fn the_envelope_never_commands_nan() {
        let hostile = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            -f32::MAX,
            0.0,
            -0.0,
            0.3,
            -2.0,
            100.0,
        ];
        let mut odd = SafetyConfig::default();
        odd.torque_limit[1] = f32::NAN;
        odd.rate_limit[2] = f32::NAN;
        odd.holding_limit[3] = f32::NAN;
        odd.angle_max[0] = f32::NAN;
        for config in [SafetyConfig::default(), odd] {
            let limits = EnvelopeLimits::new(&config);
            let mut e = Envelope::default();
            for (i, &r) in hostile.iter().enumerate() {
                for (k, &a) in hostile.iter().enumerate() {
                    let requested = [r, -r, r, hostile[(i + k) % hostile.len()]];
                    let angle = [a, hostile[(k + 3) % hostile.len()], -a, 0.1];
                    let safe = [k % 3 == 0, false, i % 2 == 0, false];
                    let out = e.apply_with(&config, &limits, &requested, &angle, &safe);
                    assert!(
                        out.torque
                            .iter()
                            .chain(e.last().iter())
                            .all(|t| !t.is_nan()),
                        "{requested:?} at {angle:?}: {:?}",
                        out.torque
                    );
                }
            }
        }
    }

    #[test]
    fn clamp_never_panics_and_maps_nan() {
        assert_eq!(clamp_or(f32::NAN, -1.0, 1.0, 0.5), 0.5);
        assert_eq!(clamp_or(3.0, f32::NAN, f32::NAN, 0.0), 3.0);
        assert_eq!(clamp_or(3.0, 2.0, 1.0, 0.0), 1.0);
        assert!(clamp(f32::NAN, -1.0, 1.0).is_nan());
        assert_eq!(clamp(3.0, f32::NAN, f32::NAN), 3.0);
        assert_eq!((clamp(-3.0, -1.0, 1.0), clamp(3.0, 2.0, 1.0)), (-1.0, 1.0));
        // The flag is `clamp(x) != x` for every non-NaN x, bounds NaN, inverted or ±0 too.
        let values = [
            -2.0,
            -1.0,
            -0.0,
            0.0,
            0.5,
            1.0,
            2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let bounds = [
            -1.0,
            -0.0,
            0.0,
            1.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for x in values {
            for lo in bounds {
                for hi in bounds {
                    let (c, clipped) = clamp_flagged(x, lo, hi);
                    assert_eq!(c.to_bits(), clamp(x, lo, hi).to_bits());
                    assert_eq!(clipped, c != x, "{x} in [{lo}, {hi}]");
                }
            }
        }
    }
}
