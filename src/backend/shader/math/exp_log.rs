//! Exponentials, logarithms, `pow` and `inverse_sqrt`.

use std::f32::consts::{LN_2, LOG2_E};

use super::round::{ldexp, round, round_small};

// ---------------------------------------------------------------------------------------------------
// Exponentials and logarithms.
// ---------------------------------------------------------------------------------------------------

/// `ln 2`'s upper part, with 15 significant bits: `n · LN2_HI` is exact for |n| < 512.
const LN2_HI: f32 = f32::from_bits(0x3f31_7200);
/// `ln 2 - LN2_HI`.
const LN2_LO: f32 = 1.4286068e-6;

/// WGSL `exp2`: `2^x`. `x = n + f` with `n = round(x)` (so `f` in [-0.5, 0.5] is exact), `2^f` by its
/// degree-7 Taylor polynomial in `f` (truncation < 6e-9), then an exact [`ldexp`] (one rounding for
/// subnormal results). Overflows to `+inf` from `x >= 128`; `-inf` gives 0; NaN gives NaN.
/// Measured 1.10 ULP (asserted 1.5); WGSL allows 3 + 2·|x| ULP.
#[must_use]
pub(crate) fn exp2(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x >= 128.0 {
        return f32::INFINITY;
    }
    if x < -152.0 {
        return 0.0;
    }
    let n = round(x);
    ldexp(exp2_kernel(x - n), n as i32)
}

/// `2^f` for `f` in [-0.5, 0.5]: the degree-7 Taylor polynomial, coefficients `ln2^k / k!`.
#[inline(always)]
fn exp2_kernel(f: f32) -> f32 {
    1.0 + f
        * (LN_2
            + f * (0.2402265
                + f * (0.05550411 + f * (0.009618129 + f * (0.0013333558 + f * (0.0001540353 + f * 1.5252734e-5))))))
}

/// WGSL `exp`: `e^x`. `x = n·ln2 + r` with `n = round(x·log2 e)` and `r = (x - n·LN2_HI) - n·LN2_LO`
/// (Cody-Waite; the first step is exact), `e^r` by its degree-7 Taylor polynomial (|r| ≤ 0.35:
/// truncation < 6e-9), then an exact [`ldexp`]. Overflows to `+inf` above 88.72; `-inf` gives 0.
/// Measured 1.20 ULP (asserted 1.5); WGSL allows 3 + 2·|x| ULP.
#[must_use]
pub(crate) fn exp(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x > 89.0 {
        return f32::INFINITY;
    }
    if x < -104.0 {
        return 0.0;
    }
    let n = round(x * LOG2_E);
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (0.16666667 + r * (0.041666668 + r * (0.008333334 + r * (0.0013888889 + r * 0.0001984127))))));
    ldexp(p, n as i32)
}

/// `x = 2^k · (1 + f)` with `1 + f` in [√½, √2), or the answer for the special inputs
/// (NaN → NaN, x < 0 → NaN, ±0 → -inf, +inf → +inf).
fn log_reduce(x: f32) -> Result<(i32, f32), f32> {
    if x.is_nan() || x < 0.0 {
        return Err(f32::NAN);
    }
    if x == 0.0 {
        return Err(f32::NEG_INFINITY);
    }
    if x == f32::INFINITY {
        return Err(x);
    }
    let mut bits = x.to_bits();
    let mut k = 0;
    if bits < 0x0080_0000 {
        // Subnormal: scale by 2^25 (exact).
        bits = (x * 33_554_432.0).to_bits();
        k = -25;
    }
    let (e, f) = reduce_normal(bits);
    Ok((k + e, f))
}

/// `log_reduce` of a positive normal number's bits: `(k, f)` with `x = 2^k · (1 + f)`.
#[inline(always)]
fn reduce_normal(bits: u32) -> (i32, f32) {
    // Bias the significand so values from √½ (0x3f3504f3) up land in one binade (musl's logf).
    let ix = bits.wrapping_add(0x3f80_0000 - 0x3f35_04f3);
    let m = f32::from_bits((ix & 0x007f_ffff) + 0x3f35_04f3);
    // Exact: m is within a factor of 2 of 1.
    ((ix >> 23) as i32 - 0x7f, m - 1.0)
}

/// Parts of `ln(1 + f)` for `1 + f` in [√½, √2): `(hfsq, s·(hfsq + R))` with `ln(1+f) = f - hfsq +
/// s·(hfsq + R)`, `s = f/(2+f)` and `R` the minimax (musl `logf`) series in `s²`.
#[inline(always)]
fn log_kernel(f: f32) -> (f32, f32) {
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (0.40000972 + w * 0.24279079);
    let t2 = z * (0.6666666 + w * 0.28498787);
    let r = t2 + t1;
    let hfsq = 0.5 * f * f;
    (hfsq, s * (hfsq + r))
}

/// WGSL `log`: natural logarithm, musl's `logf` (fdlibm): `x = 2^k·(1+f)`, `ln(1+f)` from
/// `s = f/(2+f)`, and `k·ln 2` added in two parts. `x < 0` and NaN give NaN, ±0 gives -inf.
/// Measured 3.9e-8 absolute on [0.5, 2] (asserted 5e-8) and 0.73 ULP elsewhere (asserted 1); WGSL allows
/// 2⁻²¹ absolute on [0.5, 2] and 3 ULP elsewhere.
#[must_use]
pub(crate) fn log(x: f32) -> f32 {
    let (k, f) = match log_reduce(x) {
        Ok(v) => v,
        Err(special) => return special,
    };
    let (hfsq, shr) = log_kernel(f);
    let dk = k as f32;
    shr + dk * 9.058001e-6 - hfsq + f + dk * f32::from_bits(0x3f31_7180)
}

/// WGSL `log2`: `k + ln(1+f)·(1/ln 2)` with `ln(1+f)` from [`log`]'s kernel. `x < 0` and NaN give NaN,
/// ±0 gives -inf; exact at powers of 2. Measured 8.2e-8 absolute on [0.5, 2] (asserted 1e-7) and 0.89 ULP
/// elsewhere (asserted 1); WGSL allows 2⁻²¹ absolute on [0.5, 2] and 3 ULP elsewhere.
#[must_use]
pub(crate) fn log2(x: f32) -> f32 {
    let (k, f) = match log_reduce(x) {
        Ok(v) => v,
        Err(special) => return special,
    };
    log2_reduced(k, f)
}

/// `log2` of `2^k · (1 + f)`: `k + ln(1+f)·(1/ln 2)`, `ln(1+f)` from [`log`]'s kernel.
#[inline(always)]
fn log2_reduced(k: i32, f: f32) -> f32 {
    let (hfsq, shr) = log_kernel(f);
    let ln1pf = f - (hfsq - shr);
    ln1pf * LOG2_E + k as f32
}

/// `ln(1 + f)` for `f > -1`, accurate for tiny `f` too: `log(u) + c/u` with `u = 1 + f` and `c` the
/// exact rounding error of that sum (Fast2Sum), the first-order correction (as fdlibm's `log1p`).
pub(super) fn ln_1p(f: f32) -> f32 {
    let u = 1.0 + f;
    if u == 1.0 {
        return f;
    }
    if u == f32::INFINITY {
        return log(f);
    }
    let c = if f <= 1.0 { (1.0 - u) + f } else { (f - u) + 1.0 };
    log(u) + c / u
}

/// WGSL `pow`: exactly `exp2(y * log2(x))`, so its accuracy is WGSL's inherited bound, and its special
/// values are the composition's: `x < 0` gives NaN, `pow(0, y)` is 0 for `y > 0`, +inf for `y < 0` and
/// NaN for `y == 0`; `pow(1, ±inf)` and `pow(x, 0)` for `x` = 0 or inf are NaN; `pow(x, 0)` is 1 otherwise.
#[must_use]
#[inline]
pub(crate) fn pow(x: f32, y: f32) -> f32 {
    exp2(y * log2(x))
}

/// [`pow`] of lanes, bit for bit: `out[l] = pow(x[l], y[l])` on `f32` bits. The common lane (`x` a
/// positive normal number, `t = y·log2(x)` rounding to a whole `n` in -125..=127) runs in lane loops
/// that vectorise: [`log2`]'s and [`exp2`]'s operations with their branches decided, and `ldexp(p, n)`
/// as `p·2ⁿ`, exact there (`p` in [0.7, 1.42], so the result is normal). The other lanes (zero,
/// negative, subnormal, infinite or NaN `x`, results that overflow or may be subnormal) take
/// [`pow`] itself. Compile it inside `crate::simd::dispatch!` for the CPU's vector width.
#[inline(always)]
pub(crate) fn pow_lanes(x: &[u32], y: &[u32], out: &mut [u32]) {
    const CHUNK: usize = 64;
    let n = out.len().min(x.len()).min(y.len());
    for at in (0..n).step_by(CHUNK) {
        let m = (n - at).min(CHUNK);
        let (x, y, out) = (&x[at..at + m], &y[at..at + m], &mut out[at..at + m]);
        let mut fast = [false; CHUNK];
        for (((o, fast), &xb), &yb) in out.iter_mut().zip(&mut fast).zip(x).zip(y) {
            // log2, `log_reduce`'s normal path: positive, normal, finite.
            let normal = (0x0080_0000..0x7f80_0000).contains(&xb);
            let (k, f) = reduce_normal(xb);
            let l = log2_reduced(k, f);
            // exp2 of t: `round` (|t| < 2^23 wherever n is in range), the polynomial, then 2^n.
            let t = f32::from_bits(yb) * l;
            let r = round_small(t);
            let p = exp2_kernel(t - r);
            // A NaN t fails both comparisons. (From -126 on, `p·2ⁿ` would round a subnormal result
            // as `ldexp` does, to nearest even; -125 keeps every fast result normal and exact.)
            // Non-short-circuit `&`s, so that the loop has no branch.
            #[allow(clippy::manual_range_contains)]
            let in_range = (r >= -125.0) & (r <= 127.0);
            *fast = normal & in_range;
            let e = if *fast { r } else { 0.0 };
            // SAFETY: a whole number in -125..=127 (or 0).
            let e = unsafe { e.to_int_unchecked::<i32>() };
            *o = (p * f32::from_bits(((e + 127) as u32) << 23)).to_bits();
        }
        for (((o, &fast), &xb), &yb) in out.iter_mut().zip(&fast).zip(x).zip(y) {
            if !fast {
                *o = pow(f32::from_bits(xb), f32::from_bits(yb)).to_bits();
            }
        }
    }
}

/// WGSL `inverseSqrt`: `1 / sqrt(x)`, two correctly rounded operations: measured 1.48 ULP (asserted
/// 1.5; WGSL allows 2).
/// `x < 0` and NaN give NaN, `+0` gives `+inf`, `-0` gives `-inf`, `+inf` gives `+0`.
#[must_use]
#[inline]
pub(crate) fn inverse_sqrt(x: f32) -> f32 {
    1.0 / x.sqrt()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn inverse_sqrt_accuracy() {
        let xs = bit_range(1e-45, f32::MAX, false, 4);
        check_ulp("inverse_sqrt", &xs, inverse_sqrt, |x| 1.0 / x.sqrt(), 1.5);
        assert_eq!(inverse_sqrt(0.0), f32::INFINITY);
        assert_eq!(inverse_sqrt(-0.0), f32::NEG_INFINITY);
        assert_eq!(inverse_sqrt(f32::INFINITY), 0.0);
        assert!(inverse_sqrt(-1.0).is_nan() && inverse_sqrt(f32::NAN).is_nan());
    }

    /// WGSL's exp/exp2 bound at x, in ULP.
    fn exp_bound(x: f32) -> f64 {
        3.0 + 2.0 * f64::from(x.abs())
    }

    #[test]
    fn exp_accuracy() {
        let mut xs = range(-104.0, 89.0, 5);
        xs.extend(range(-2.0, 2.0, 6));
        xs.extend(bit_range(0.0, 1.0, true, 7));
        for &x in &xs {
            assert!(ulps(exp(x), f64::from(x).exp()) <= exp_bound(x), "exp {x:e}");
        }
        check_ulp("exp", &xs, exp, f64::exp, 1.5);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(89.0), f32::INFINITY);
        assert_eq!(exp(f32::INFINITY), f32::INFINITY);
        assert_eq!(exp(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp(-200.0), 0.0);
        assert_eq!(exp(f32::MAX), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
        assert_eq!(exp(-1e-45), 1.0);
    }

    #[test]
    fn exp2_accuracy() {
        let mut xs = range(-152.0, 128.0, 8);
        xs.extend(range(-1.0, 1.0, 9));
        xs.extend(bit_range(0.0, 1.0, true, 10));
        for &x in &xs {
            assert!(ulps(exp2(x), f64::from(x).exp2()) <= exp_bound(x), "exp2 {x:e}");
        }
        check_ulp("exp2", &xs, exp2, f64::exp2, 1.5);
        for k in -149..128 {
            assert_eq!(exp2(k as f32), 2f64.powi(k) as f32, "exp2({k})");
        }
        assert_eq!(exp2(128.0), f32::INFINITY);
        assert_eq!(exp2(-150.0), 0.0);
        assert_eq!(exp2(-149.5), 1e-45);
        assert_eq!(exp2(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp2(f32::MIN), 0.0);
        assert!(exp2(f32::NAN).is_nan());
    }

    /// The log tests: absolute error on [0.5, 2], ULP elsewhere, both against WGSL's bound and ours.
    fn check_log(name: &str, f: fn(f32) -> f32, r: fn(f64) -> f64, our_abs: f64, seed: u64) {
        let near = range(0.5, 2.0, seed);
        assert!(worst(&near, f, r).abs <= 2f64.powi(-21));
        check_abs(name, &near, f, r, our_abs);
        let far: Vec<f32> =
            bit_range(1e-45, f32::MAX, false, seed + 1).into_iter().filter(|x| !(0.5..=2.0).contains(x)).collect();
        assert!(worst(&far, f, r).ulp <= 3.0);
        check_ulp(name, &far, f, r, 1.0);
        assert_eq!(f(1.0).to_bits(), 0);
        assert_eq!(f(0.0), f32::NEG_INFINITY);
        assert_eq!(f(-0.0), f32::NEG_INFINITY);
        assert_eq!(f(f32::INFINITY), f32::INFINITY);
        assert!(f(-1.0).is_nan() && f(f32::NAN).is_nan() && f(f32::NEG_INFINITY).is_nan() && f(-1e-45).is_nan());
    }

    #[test]
    fn log_accuracy() {
        check_log("log", log, f64::ln, 5e-8, 11);
    }

    #[test]
    fn log2_accuracy() {
        check_log("log2", log2, f64::log2, 1e-7, 13);
        for k in -149..128 {
            assert_eq!(log2(2f64.powi(k) as f32), k as f32);
        }
    }

    /// `pow_lanes` is `pow` on every lane, at every SIMD level: random positive x of every binade
    /// and y in -40..40 (so results overflow, underflow and land on the fast path's bounds), the
    /// bounds themselves (t near -125.5, 127.5), and the special x (zero, negative, subnormal,
    /// infinite, NaN), in runs of every length around the 64-lane chunk.
    #[test]
    fn pow_lanes_is_pow_per_lane() {
        let mut rng = Rng(16);
        let mut xs: Vec<u32> = Vec::new();
        let mut ys: Vec<u32> = Vec::new();
        for i in 0..20_000u32 {
            let x = match i % 10 {
                0 => SPECIALS[(rng.next() % SPECIALS.len() as u64) as usize].to_bits(),
                1 => (rng.next() % 0x0080_0000) as u32,
                _ => 0x0080_0000 + (rng.next() % u64::from(0x7f80_0000u32 - 0x0080_0000)) as u32,
            };
            let y = match i % 7 {
                // t = y log2 x at the fast path's bounds, give or take an ULP or so.
                0 => {
                    let l = log2(f32::from_bits(x));
                    let bound = [-125.5f32, 127.5, -126.5, 128.0][(i / 7 % 4) as usize];
                    let y = bound / l;
                    f32::from_bits(y.to_bits().wrapping_add((rng.next() % 5) as u32).wrapping_sub(2)).to_bits()
                }
                1 => {
                    [0.0f32, -0.0, 1.0, 5.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN][(i / 7 % 7) as usize].to_bits()
                }
                _ => ((rng.unit() * 80.0 - 40.0) as f32).to_bits(),
            };
            xs.push(x);
            ys.push(y);
        }
        let want: Vec<u32> =
            xs.iter().zip(&ys).map(|(&x, &y)| pow(f32::from_bits(x), f32::from_bits(y)).to_bits()).collect();
        for level in crate::simd::levels_under_test() {
            for len in [1usize, 7, 63, 64, 65, 130] {
                for at in (0..xs.len() - len).step_by(len) {
                    let (x, y) = (&xs[at..at + len], &ys[at..at + len]);
                    let mut out = vec![0u32; len];
                    crate::simd::dispatch!(@ level, pow_lanes(x, y, &mut out));
                    for l in 0..len {
                        assert_eq!(
                            out[l],
                            want[at + l],
                            "{level:?} pow({:e}, {:e})",
                            f32::from_bits(x[l]),
                            f32::from_bits(y[l])
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn pow_is_the_composition() {
        let mut rng = Rng(15);
        let (mut worst_ulp, mut at) = (0.0f64, (0.0, 0.0));
        for _ in 0..N {
            let x = f32::from_bits(0x0080_0000 + (rng.next() % u64::from(0x4180_0000u32 - 0x0080_0000)) as u32);
            let y = (rng.unit() * 60.0 - 30.0) as f32;
            let got = pow(x, y);
            assert_eq!(got.to_bits(), exp2(y * log2(x)).to_bits());
            let l = f64::from(x).log2();
            let t = f64::from(y) * l;
            if !(-126.0..128.0).contains(&t) {
                continue;
            }
            // WGSL's inherited bound: log2's error carried through the product into exp2's.
            let dl = if (0.5..=2.0).contains(&x) { 2f64.powi(-21) } else { 3.0 * ulp_of(l) };
            let dt = f64::from(y.abs()) * dl + 0.5 * ulp_of(t);
            let bound = 3.0 + 2.0 * t.abs() + std::f64::consts::LN_2 * dt * 2f64.powi(24);
            let u = ulps(got, f64::from(x).powf(f64::from(y)));
            assert!(u <= bound, "pow({x:e}, {y:e}): {u} ULP > {bound}");
            if u > worst_ulp {
                (worst_ulp, at) = (u, (x, y));
            }
        }
        println!("pow: {worst_ulp:.3} ULP at {at:?}");
        assert!(pow(-2.0, 2.0).is_nan());
        assert_eq!(pow(0.0, 2.0), 0.0);
        assert_eq!(pow(0.0, -2.0), f32::INFINITY);
        assert!(pow(0.0, 0.0).is_nan());
        assert_eq!(pow(2.0, 10.0), 1024.0);
        assert_eq!(pow(4.0, 0.5), 2.0);
        assert_eq!(pow(3.0, 0.0), 1.0);
    }
}
