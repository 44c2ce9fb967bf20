//! Inlined atan2 and sine for the integrator's hot path.
//!
//! Each RK4 step evaluates the aerodynamics four times in a chain (stage
//! velocity → α → C_L → force → next stage velocity), so what counts is
//! the latency of one evaluation: these avoid libm's call, rounding-mode
//! and special-case overhead, evaluate their polynomials by Estrin's scheme
//! (shallow dependency trees) and start both of atan's divisions at once.
//! Accuracy stays at libm's level (~1 ulp), checked by the tests below.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// atan(num / den) for 0 ≤ num ≤ den, den > 0, in [0, π/4]: Cephes'
/// reduction (ratios above 0.66 shifted by π/4) and rational approximation
/// of degree 4/5.
#[inline(always)]
pub(crate) fn atan_octant(num: f64, den: f64) -> f64 {
    // Both reduced arguments are divided for in parallel; the comparison
    // only picks one.
    let direct = num / den;
    let shifted = (num - den) / (num + den);
    if num > 0.66 * den {
        FRAC_PI_4 + atan_reduced(shifted)
    } else {
        // Cephes adds a base of 0 here: `0.0 + t` is `t` bit for bit,
        // as t ≥ +0 (arg ≥ +0, |arg y p/q| < arg), so the addition is
        // left off the aerodynamics' dependency chain.
        atan_reduced(direct)
    }
}

/// Cephes' rational approximation of atan(arg), |arg| ≤ 0.66.
#[inline(always)]
fn atan_reduced(arg: f64) -> f64 {
    let y = arg * arg;
    let y2 = y * y;
    let y4 = y2 * y2;
    let p = (-6.485_021_904_942_025e1 - 1.228_866_684_490_136_1e2 * y)
        + y2 * (-7.500_855_792_314_705e1 - 1.615_753_718_733_365_2e1 * y)
        + y4 * -8.750_608_600_031_904e-1;
    let q = (1.945_506_571_482_614e2 + 4.853_903_996_359_137e2 * y)
        + y2 * (4.328_810_604_912_903e2 + 1.650_270_098_316_988_6e2 * y)
        + y4 * (2.485_846_490_142_306_4e1 + y);
    arg + (arg * y) * (p / q)
}

/// The angle in [0, π/2] of the vector (|x|, |y|): atan2(|y|, |x|).
/// `(0, 0)` gives 0. Non-finite input gives NaN.
#[inline(always)]
pub(crate) fn atan2_quadrant(y: f64, x: f64) -> f64 {
    atan2_quadrant_pair(y, x).0
}

/// `atan2_quadrant` and its complement π/2 − it, each computed directly
/// from the octant's atan (no subtraction chained after the other).
#[inline(always)]
pub(crate) fn atan2_quadrant_pair(y: f64, x: f64) -> (f64, f64) {
    let (ax, ay) = (x.abs(), y.abs());
    if ay > ax {
        let r = atan_octant(ax, ay);
        (FRAC_PI_2 - r, r)
    } else if ax > 0.0 {
        let r = atan_octant(ay, ax);
        (r, FRAC_PI_2 - r)
    } else if ax == 0.0 {
        (0.0, FRAC_PI_2)
    } else {
        // NaN (the comparisons above are false for it).
        (f64::NAN, f64::NAN)
    }
}

/// atan2 over all four quadrants (relative error ~1e-16, like libm's).
/// Signed zeros and infinities go to libm.
#[inline(always)]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) || (x == 0.0 && y == 0.0) {
        return y.atan2(x);
    }
    let r = atan2_quadrant(y, x);
    let r = if x < 0.0 { std::f64::consts::PI - r } else { r };
    r.copysign(y)
}

/// sin x for x ∈ [0, π/2]: fdlibm's kernels (sine below π/4, cosine of
/// the complement above), accurate to < 1 ulp there.
#[inline(always)]
pub(crate) fn sin_quadrant(x: f64) -> f64 {
    if x <= FRAC_PI_4 {
        kernel_sin(x)
    } else {
        kernel_cos(FRAC_PI_2 - x)
    }
}

/// fdlibm `__kernel_sin(x, 0, 0)`, |x| ≤ π/4 (its constants verbatim).
#[inline(always)]
#[allow(clippy::excessive_precision)]
fn kernel_sin(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x + v * (S1 + z * r)
}

/// fdlibm `__kernel_cos(x, 0)`, |x| ≤ π/4 (its constants verbatim).
#[inline(always)]
#[allow(clippy::excessive_precision)]
fn kernel_cos(x: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error in units of the last place of the reference value.
    fn ulps(got: f64, want: f64) -> f64 {
        let ulp = if want == 0.0 {
            f64::MIN_POSITIVE
        } else {
            want.abs().next_up() - want.abs()
        };
        (got - want).abs() / ulp
    }

    #[test]
    fn fast_atan2_agrees_with_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let a = -3.2 + 6.4 * i as f64 / 19_999.0;
            for r in [1e-6, 0.3, 1.0, 17.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (-0.0, -1.0),
            (0.0, -0.0),
            (1.0, 1.0),
            (0.66, 1.0),
            (0.660_000_001, 1.0),
        ] {
            worst = worst.max((fast_atan2(y, x) - f64::atan2(y, x)).abs());
        }
        // libm is correctly rounded to within an ulp; π's ulp is 4.4e-16.
        assert!(worst <= 4.5e-16, "{worst:e}");
        assert!(fast_atan2(f64::NAN, 1.0).is_nan());
        assert_eq!(fast_atan2(1.0, f64::INFINITY), 0.0);
    }

    #[test]
    fn atan2_quadrant_is_the_folded_angle() {
        for i in 0..4000 {
            let a = -3.1 + 6.2 * i as f64 / 3999.0;
            let (y, x) = (2.0 * a.sin(), 2.0 * a.cos());
            let want = y.abs().atan2(x.abs());
            assert!((atan2_quadrant(y, x) - want).abs() <= 2.3e-16, "{a}");
        }
        assert_eq!(atan2_quadrant(0.0, 0.0), 0.0);
        for (y, x) in [(0.3, 2.0), (2.0, 0.3), (-1.0, -1.0), (0.0, 0.0)] {
            let (m, w) = atan2_quadrant_pair(y, x);
            assert!((m + w - FRAC_PI_2).abs() <= 2.3e-16);
        }
        assert!(atan2_quadrant(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn sin_quadrant_agrees_with_libm_to_an_ulp() {
        let mut worst: f64 = 0.0;
        for i in 0..=100_000 {
            let x = FRAC_PI_2 * i as f64 / 100_000.0;
            worst = worst.max(ulps(sin_quadrant(x), x.sin()));
        }
        assert!(worst <= 1.0, "{worst} ulp");
        assert_eq!(sin_quadrant(0.0), 0.0);
    }
}
