//! `asin`, `acos`, `atan`, `atan2` (Cephes kernels, IEEE 754 special cases).

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `π - PI`: what the f32 `PI` lacks, folded into the small operand (`PI - (a - PI_LO)`) so that
/// `π - a` rounds once from nearly exact.
const PI_LO: f32 = -8.742278e-8;
/// `π/2 - FRAC_PI_2`.
const FRAC_PI_2_LO: f32 = -4.371139e-8;
/// `3π/4` rounded to f32.
const FRAC_3PI_4: f32 = 2.3561945;

/// `tan(3π/8)` and `tan(π/8)`, the interval edges of Cephes `atanf`.
const TAN_3PI_8: f32 = 2.4142137;
const TAN_PI_8: f32 = 0.41421357;

/// `atan(a)` for `a >= 0` (or NaN): Cephes `atanf`, reduced to [0, tan(π/8)] by
/// `atan a = π/2 + atan(-1/a)` or `π/4 + atan((a-1)/(a+1))`.
fn atan_pos(a: f32) -> f32 {
    let (base, t) = if a > TAN_3PI_8 {
        (FRAC_PI_2, -1.0 / a)
    } else if a > TAN_PI_8 {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, a)
    };
    let z = t * t;
    let y = (((8.0537446e-2 * z - 0.13877685) * z + 0.19977711) * z - 0.3333295) * z * t + t;
    base + y
}

/// WGSL `atan`. NaN gives NaN, ±inf gives ±π/2, signs of zeros kept. Measured 2.73 ULP (asserted
/// 3); WGSL allows 4096 ULP.
#[must_use]
pub(crate) fn atan(x: f32) -> f32 {
    atan_pos(x.abs()).copysign(x)
}

/// WGSL `atan2(y, x)`, with IEEE 754's special cases: ±0 for `y = ±0, x > 0 or +0`; ±π for `y = ±0,
/// x < 0 or -0`; ±π/2 for `x = ±0` or `y = ±inf` (x finite); ±π/4 and ±3π/4 for both infinite; ±0 or ±π
/// for `x = ±inf`, `y` finite; NaN if either is NaN. Elsewhere `atan(|y|/|x|)`, reflected by quadrant
/// (`π - a` with π in two parts, `PI - (a - PI_LO)`). Measured 2.98 ULP (asserted 3.5); WGSL allows 4096 ULP.
#[must_use]
pub(crate) fn atan2(y: f32, x: f32) -> f32 {
    if x.is_nan() || y.is_nan() {
        return f32::NAN;
    }
    let right = x > 0.0 || (x == 0.0 && x.is_sign_positive());
    if y == 0.0 {
        return if right { y } else { PI.copysign(y) };
    }
    if x.is_infinite() {
        let a = if y.is_infinite() {
            if right {
                FRAC_PI_4
            } else {
                FRAC_3PI_4
            }
        } else if right {
            0.0
        } else {
            PI
        };
        return a.copysign(y);
    }
    if x == 0.0 || y.is_infinite() {
        return FRAC_PI_2.copysign(y);
    }
    // Overflow of the quotient gives π/2, underflow 0: both right to well within the bound.
    let a = atan_pos(y.abs() / x.abs());
    let a = if right { a } else { PI - (a - PI_LO) };
    a.copysign(y)
}

/// `asin(s)` for `0 <= s <= 1/2` and `z = s²` (Cephes `asinf`'s polynomial).
#[inline]
fn asin_kernel(s: f32, z: f32) -> f32 {
    ((((4.21632e-2 * z + 2.4181312e-2) * z + 4.5470025e-2) * z + 7.4953005e-2) * z + 0.16666752) * z * s + s
}

/// WGSL `asin` (Cephes `asinf`): for |x| > 1/2, `π/2 - 2·asin(sqrt((1 - |x|)/2))`. |x| > 1 and NaN give
/// NaN. Measured 1.65e-7 absolute (asserted 2e-7) and 1.91 ULP (asserted 2); WGSL allows 6.81e-5
/// absolute (or the inherited bound of `atan2(x, sqrt(1 - x·x))`, if worse).
#[must_use]
pub(crate) fn asin(x: f32) -> f32 {
    let a = x.abs();
    if a.is_nan() || a > 1.0 {
        return f32::NAN;
    }
    let r = if a > 0.5 {
        let z = 0.5 * (1.0 - a);
        let p = asin_kernel(z.sqrt(), z);
        (FRAC_PI_2 - (p + p)) + FRAC_PI_2_LO
    } else {
        asin_kernel(a, a * a)
    };
    r.copysign(x)
}

/// WGSL `acos` (Cephes `acosf`): `2·asin(sqrt((1-x)/2))` above 1/2, `π - 2·asin(sqrt((1+x)/2))` below
/// -1/2, `π/2 - asin(x)` between. |x| > 1 and NaN give NaN. Measured 2.48e-7 absolute (asserted 2.5e-7);
/// WGSL allows 6.77e-5 absolute (or the inherited bound of `atan2(sqrt(1 - x·x), x)`).
#[must_use]
pub(crate) fn acos(x: f32) -> f32 {
    if x.is_nan() || x.abs() > 1.0 {
        return f32::NAN;
    }
    if x > 0.5 {
        let z = 0.5 * (1.0 - x);
        let p = asin_kernel(z.sqrt(), z);
        p + p
    } else if x < -0.5 {
        let z = 0.5 * (1.0 + x);
        let p = asin_kernel(z.sqrt(), z);
        PI - ((p + p) - PI_LO)
    } else {
        FRAC_PI_2 - (asin_kernel(x, x * x) - FRAC_PI_2_LO)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn asin_acos_accuracy() {
        let mut xs = range(-1.0, 1.0, 23);
        xs.extend(bit_range(0.0, 1.0, true, 24));
        assert!(worst(&xs, asin, f64::asin).abs <= 6.81e-5);
        assert!(worst(&xs, acos, f64::acos).abs <= 6.77e-5);
        check_abs("asin", &xs, asin, f64::asin, 2e-7);
        check_ulp("asin", &xs, asin, f64::asin, 2.0);
        check_abs("acos", &xs, acos, f64::acos, 2.5e-7);
        check_ulp("acos [-1, -0.5]", &range(-1.0, -0.5, 43), acos, f64::acos, 1.1);
        for x in [1.0000001f32, -1.0000001, f32::INFINITY, f32::NAN, f32::MAX] {
            assert!(asin(x).is_nan() && acos(x).is_nan(), "{x:e}");
        }
        assert_eq!(asin(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(acos(1.0), 0.0);
        assert_eq!(asin(1.0), std::f32::consts::FRAC_PI_2);
        assert_eq!(acos(-1.0), std::f32::consts::PI);
    }

    #[test]
    fn atan_accuracy() {
        let mut xs = range(-10.0, 10.0, 25);
        xs.extend(bit_range(0.0, f32::MAX, true, 26));
        assert!(worst(&xs, atan, f64::atan).ulp <= 4096.0);
        check_ulp("atan", &xs, atan, f64::atan, 3.0);
        assert_eq!(atan(f32::INFINITY), std::f32::consts::FRAC_PI_2);
        assert_eq!(atan(f32::NEG_INFINITY), -std::f32::consts::FRAC_PI_2);
        assert_eq!(atan(-0.0).to_bits(), (-0.0f32).to_bits());
        assert!(atan(f32::NAN).is_nan());
    }

    #[test]
    fn atan2_accuracy() {
        let mut rng = Rng(27);
        let mut w = (0.0f64, (0.0, 0.0));
        // The left half-plane separately: there `π - a` adds its own rounding.
        let mut left = 0.0f64;
        for i in 0..N {
            let (y, x) = match i % 3 {
                0 => (rng.bits(), rng.bits()),
                1 => ((rng.unit() * 20.0 - 10.0) as f32, (rng.unit() * 20.0 - 10.0) as f32),
                _ => {
                    // Near the axes and the diagonals.
                    let x = (rng.unit() * 2.0 - 1.0) as f32;
                    let k = [0.0, 1.0, -1.0, 1e-6, -1e30][(rng.next() % 5) as usize];
                    (x * k + (rng.unit() * 1e-3) as f32, x)
                }
            };
            let got = atan2(y, x);
            let u = ulps(got, f64::from(y).atan2(f64::from(x)));
            assert!(u <= 3.5, "atan2({y:e}, {x:e}) = {got:e}: {u} ULP (WGSL allows 4096)");
            if u > w.0 {
                w = (u, (y, x));
            }
            if x < 0.0 {
                left = left.max(u);
            }
        }
        println!("atan2: {:.3} ULP at {:?}, {left:.3} ULP for x < 0", w.0, w.1);
        assert!(left <= 1.6);
        let (pi, h, q) = (std::f32::consts::PI, std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_4);
        let inf = f32::INFINITY;
        let cases: [(f32, f32, f32); 20] = [
            (0.0, 1.0, 0.0),
            (-0.0, 1.0, -0.0),
            (0.0, 0.0, 0.0),
            (-0.0, 0.0, -0.0),
            (0.0, -0.0, pi),
            (-0.0, -0.0, -pi),
            (0.0, -1.0, pi),
            (-0.0, -1.0, -pi),
            (1.0, 0.0, h),
            (-1.0, -0.0, -h),
            (inf, inf, q),
            (-inf, inf, -q),
            (inf, -inf, 3.0 * q),
            (-inf, -inf, -3.0 * q),
            (1.0, inf, 0.0),
            (-1.0, inf, -0.0),
            (1.0, -inf, pi),
            (-1.0, -inf, -pi),
            (inf, 1.0, h),
            (-inf, -1.0, -h),
        ];
        for (y, x, want) in cases {
            assert_eq!(atan2(y, x).to_bits(), want.to_bits(), "atan2({y}, {x})");
        }
        assert!(atan2(f32::NAN, 1.0).is_nan() && atan2(1.0, f32::NAN).is_nan());
        assert_eq!(atan2(f32::MAX, 1e-45), h);
        assert_eq!(atan2(1e-45, f32::MAX), 0.0);
        assert_eq!(atan2(1e-45, -f32::MAX), pi);
    }
}
