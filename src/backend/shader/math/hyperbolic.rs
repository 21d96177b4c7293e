//! `sinh`, `cosh`, `tanh` and their inverses `asinh`, `acosh`, `atanh`.

use std::f32::consts::LN_2;

use super::exp_log::{exp, ln_1p, log};

// ---------------------------------------------------------------------------------------------------
// Hyperbolic functions.
// ---------------------------------------------------------------------------------------------------

/// `sinh(a)` for |a| < 1: Taylor to a^11 (truncation < 2e-10 relative).
#[inline]
fn sinh_small(a: f32) -> f32 {
    let z = a * a;
    a + a * z * (0.16666667 + z * (0.008333334 + z * (0.0001984127 + z * (2.7557319e-6 + z * 2.5052108e-8))))
}

/// WGSL `sinh`. |x| < 1: Taylor series (no cancellation); |x| < 12: `(e - 1/e)/2` with `e = exp(|x|)`;
/// then `exp(|x|)/2` while that is finite, and `(t/2)·t` with `t = exp(|x|/2)` beyond, so it overflows
/// only where sinh does. Measured 2.50 ULP (asserted 3); WGSL: inherited from `(exp(x) - exp(-x)) / 2`,
/// which is looser.
#[must_use]
pub(crate) fn sinh(x: f32) -> f32 {
    let a = x.abs();
    let r = if a < 1.0 {
        sinh_small(a)
    } else if a < 12.0 {
        let e = exp(a);
        0.5 * (e - 1.0 / e)
    } else if a < 88.72 {
        0.5 * exp(a)
    } else {
        let t = exp(0.5 * a);
        (0.5 * t) * t
    };
    r.copysign(x)
}

/// WGSL `cosh`: `(e + 1/e)/2` with `e = exp(|x|)` below 12, `(t/2)·t` with `t = exp(|x|/2)` beyond.
/// (`exp(|x|)/2` between 12 and 88.72.) Measured 2.50 ULP (asserted 3); WGSL: inherited from
/// `(exp(x) + exp(-x)) / 2`.
#[must_use]
pub(crate) fn cosh(x: f32) -> f32 {
    let a = x.abs();
    if a < 12.0 {
        let e = exp(a);
        0.5 * (e + 1.0 / e)
    } else if a < 88.72 {
        0.5 * exp(a)
    } else {
        let t = exp(0.5 * a);
        (0.5 * t) * t
    }
}

/// WGSL `tanh`. |x| < 1: `s / sqrt(1 + s²)` with `s = sinh(|x|)` by series; |x| < 10:
/// `1 - 2/(exp(2|x|) + 1)`; beyond: ±1 exactly (tanh(10) rounds to 1), so it saturates without inf/inf.
/// Measured 2.63 ULP and 1.0e-7 absolute (asserted 3 ULP); WGSL allows 1e-5 absolute or the inherited
/// bound.
#[must_use]
pub(crate) fn tanh(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let a = x.abs();
    let r = if a < 1.0 {
        let s = sinh_small(a);
        s / (1.0 + s * s).sqrt()
    } else if a < 10.0 {
        1.0 - 2.0 / (exp(a + a) + 1.0)
    } else {
        1.0
    };
    r.copysign(x)
}

/// WGSL `asinh`: `log(|x| + sqrt(x² + 1))`, written as `log1p(|x| + x²/(1 + sqrt(1 + x²)))` below 2 (no
/// loss near 0) and `log(|x|) + ln 2` from 2^13 (x² would overflow; the dropped term is < 2^-27).
/// Measured 1.83 ULP (asserted 2); WGSL: inherited from `log(x + sqrt(x·x + 1))`.
#[must_use]
pub(crate) fn asinh(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let a = x.abs();
    let r = if a < 2.0 {
        let z = a * a;
        ln_1p(a + z / (1.0 + (1.0 + z).sqrt()))
    } else if a < 8192.0 {
        log(a + (a * a + 1.0).sqrt())
    } else {
        log(a) + LN_2
    };
    r.copysign(x)
}

/// WGSL `acosh`: `log(x + sqrt(x² - 1))`, as `log1p(t + sqrt(2t + t²))` with `t = x - 1` below 2 and
/// `log(x) + ln 2` from 2^13. `x < 1` and NaN give NaN. Measured 2.48 ULP (asserted 3); WGSL:
/// inherited from `log(x + sqrt(x·x - 1))`.
#[must_use]
pub(crate) fn acosh(x: f32) -> f32 {
    if x.is_nan() || x < 1.0 {
        return f32::NAN;
    }
    if x < 2.0 {
        let t = x - 1.0;
        ln_1p(t + (2.0 * t + t * t).sqrt())
    } else if x < 8192.0 {
        log(x + (x * x - 1.0).sqrt())
    } else {
        log(x) + LN_2
    }
}

/// WGSL `atanh`: `log((1+x)/(1-x)) / 2`, as `log1p(2|x|/(1-|x|)) / 2`. |x| > 1 and NaN give NaN, ±1 gives
/// ±inf. Measured 1.89 ULP (asserted 2); WGSL: inherited from `log((1+x)/(1-x)) · 0.5`.
#[must_use]
pub(crate) fn atanh(x: f32) -> f32 {
    let a = x.abs();
    if a.is_nan() || a > 1.0 {
        return f32::NAN;
    }
    if a == 1.0 {
        return f32::INFINITY.copysign(x);
    }
    let t = a + a;
    // Below 1/2, fdlibm's `t + t·a/(1-a)` (= 2a/(1-a)) rounds less than the quotient itself.
    let r = if a < 0.5 { 0.5 * ln_1p(t + t * a / (1.0 - a)) } else { 0.5 * ln_1p(t / (1.0 - a)) };
    r.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn hyperbolic_accuracy() {
        let mut xs = range(-90.0, 90.0, 28);
        xs.extend(range(-2.0, 2.0, 29));
        xs.extend(bit_range(0.0, 1.0, true, 30));
        check_ulp("sinh", &xs, sinh, f64::sinh, 3.0);
        check_ulp("cosh", &xs, cosh, f64::cosh, 3.0);
        check_ulp("tanh", &xs, tanh, f64::tanh, 3.0);
        check_ulp("sinh [-1, 1]", &range(-1.0, 1.0, 42), sinh, f64::sinh, 1.0);
        assert!(worst(&xs, tanh, f64::tanh).abs <= 1e-5);
        let big = bit_range(0.0, f32::MAX, true, 31);
        check_ulp("sinh all", &big, sinh, f64::sinh, 3.0);
        check_ulp("cosh all", &big, cosh, f64::cosh, 3.0);
        check_ulp("tanh all", &big, tanh, f64::tanh, 3.0);
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::MIN), -1.0);
        assert_eq!(sinh(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(cosh(f32::NEG_INFINITY), f32::INFINITY);
        assert_eq!(cosh(0.0), 1.0);
        assert_eq!(sinh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert!(sinh(f32::NAN).is_nan() && cosh(f32::NAN).is_nan() && tanh(f32::NAN).is_nan());
    }

    #[test]
    fn inverse_hyperbolic_accuracy() {
        let mut xs = range(-20.0, 20.0, 32);
        xs.extend(bit_range(0.0, f32::MAX, true, 33));
        check_ulp("asinh", &xs, asinh, f64::asinh, 2.0);
        let pos: Vec<f32> = xs.iter().map(|x| 1.0 + x.abs()).chain(range(1.0, 1.01, 34)).collect();
        check_ulp("acosh", &pos, acosh, f64::acosh, 3.0);
        let mut unit = range(-1.0, 1.0, 35);
        unit.extend(bit_range(0.0, 1.0, true, 36));
        check_ulp("atanh", &unit, atanh, f64::atanh, 2.0);
        assert_eq!(asinh(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert_eq!(acosh(1.0), 0.0);
        assert_eq!(acosh(f32::INFINITY), f32::INFINITY);
        assert!(acosh(0.999_999_9).is_nan() && acosh(f32::NAN).is_nan());
        assert_eq!(atanh(-1.0), f32::NEG_INFINITY);
        assert!(atanh(1.0000001).is_nan() && atanh(f32::NAN).is_nan());
        assert_eq!(atanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(asinh(-0.0).to_bits(), (-0.0f32).to_bits());
    }
}
