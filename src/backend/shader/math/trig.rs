//! `sin`, `cos`, `tan`: Cody-Waite and Payne-Hanek range reduction, Cephes kernels.

use std::f32::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4};

use super::round::round;

// ---------------------------------------------------------------------------------------------------
// Trigonometry.
// ---------------------------------------------------------------------------------------------------

/// π/2 in three parts for Cody-Waite reduction: `PIO2_1` has 8 significant bits and `PIO2_2` 12, so
/// `n·PIO2_1` and `n·PIO2_2` are exact for n < 4096; the sum is π/2 to 1.7e-15.
const PIO2_1: f32 = f32::from_bits(0x3fc9_0000);
const PIO2_2: f32 = f32::from_bits(0x39fd_a000);
const PIO2_3: f32 = f32::from_bits(0x33a2_2169);

/// Below this, Cody-Waite reduction (n < 2608, so the first two products are exact).
const CODY_WAITE_LIMIT: f32 = 4096.0;

/// The bits of 2/π after the binary point, most significant first (enough for every f32).
const TWO_OVER_PI: [u32; 14] = [
    0xA2F9_836E,
    0x4E44_1529,
    0xFC27_57D1,
    0xF534_DDC0,
    0xDB62_9599,
    0x3C43_9041,
    0xFE51_63AB,
    0xDEBB_C561,
    0xB724_6E3A,
    0x424D_D2E0,
    0x0649_2EEA,
    0x09D1_921C,
    0xFE1D_EB1C,
    0xB129_A73E,
];

/// 64 bits of 2/π starting at bit `start` (bit i weighs 2^-i; bits at i ≤ 0 are zero).
fn two_over_pi_bits(start: i32) -> u64 {
    if start < 1 {
        let shift = 1 - start;
        return if shift >= 64 { 0 } else { two_over_pi_bits(1) >> shift };
    }
    let k = (start - 1) as usize;
    let (w, off) = (k / 32, k % 32);
    let word = |i: usize| u128::from(TWO_OVER_PI.get(i).copied().unwrap_or(0));
    let v = (word(w) << 64) | (word(w + 1) << 32) | word(w + 2);
    ((v << off) >> 32) as u64
}

/// Payne-Hanek reduction of a finite `a >= CODY_WAITE_LIMIT` in integer arithmetic: `a = n·π/2 + r`,
/// returning `(n mod 4, r)` with |r| ≤ π/4 and `r` within a few f32 ulps of exact.
fn reduce_large(a: f32) -> (u32, f32) {
    let bits = a.to_bits();
    let m = u128::from((bits & 0x007f_ffff) | 0x0080_0000);
    // a = m · 2^e.
    let e = ((bits >> 23) & 0xff) as i32 - 150;
    // y = a·(2/π) mod 4 as a fixed-point number with 62 fraction bits: bits of 2/π above index e - 1 only
    // add multiples of 4, and those past index e + 126 add less than 2^-40 of y's last bit.
    let hi = u128::from(two_over_pi_bits(e - 1));
    let lo = u128::from(two_over_pi_bits(e + 63));
    let y = ((m * hi) as u64).wrapping_add(((m * lo) >> 64) as u64);
    let n = y.wrapping_add(1 << 61) >> 62;
    let rem = y.wrapping_sub(n << 62) as i64;
    // rem / 2^62 quarter turns, in [-1/2, 1/2).
    let r = (rem as f32) * (1.0 / 4_611_686_018_427_387_904.0) * FRAC_PI_2;
    (n as u32, r)
}

/// `sin(r)` for |r| ≤ π/4 (Cephes `sinf`).
#[inline]
fn sin_kernel(r: f32) -> f32 {
    let z = r * r;
    ((-1.9515296e-4 * z + 8.332161e-3) * z - 0.16666655) * z * r + r
}

/// `cos(r)` for |r| ≤ π/4 (Cephes `cosf`).
#[inline]
fn cos_kernel(r: f32) -> f32 {
    let z = r * r;
    ((2.4433157e-5 * z - 1.3887316e-3) * z + 4.1666646e-2) * z * z - 0.5 * z + 1.0
}

/// `(sin x, cos x)` from one reduction: `|x| = n·π/2 + r`, then the kernels by quadrant.
fn sin_cos(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    let a = x.abs();
    let (q, r) = if a <= FRAC_PI_4 {
        (0, a)
    } else if a < CODY_WAITE_LIMIT {
        let n = round(a * FRAC_2_PI);
        // The first subtraction is exact (Sterbenz), the products are exact below the limit.
        let r = ((a - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
        (n as u32 & 3, r)
    } else {
        reduce_large(a)
    };
    let (s, c) = (sin_kernel(r), cos_kernel(r));
    let (s, c) = match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (if x < 0.0 || (x == 0.0 && x.is_sign_negative()) { -s } else { s }, c)
}

/// WGSL `sin`. Range reduction to [-π/4, π/4]: 3-part Cody-Waite below |x| = 4096, exact Payne-Hanek
/// (integer multiply by 2/π) above, so large arguments are as accurate as small ones; Cephes kernels.
/// ±inf and NaN give NaN. Measured 6.9e-8 absolute on [-π, π] (asserted 1e-7) and 1.04e-7 for all
/// finite x (asserted 1.5e-7); WGSL allows 2⁻¹¹ absolute on [-π, π].
#[must_use]
#[inline]
pub(crate) fn sin(x: f32) -> f32 {
    sin_cos(x).0
}

/// WGSL `cos`: as [`sin`]. Measured 7.7e-8 absolute on [-π, π] (asserted 1e-7) and 1.02e-7 for all
/// finite x (asserted 1.5e-7); WGSL allows 2⁻¹¹ absolute on [-π, π].
#[must_use]
#[inline]
pub(crate) fn cos(x: f32) -> f32 {
    sin_cos(x).1
}

/// WGSL `tan`: `sin(x) / cos(x)`, the same values [`sin`] and [`cos`] give, so its accuracy is WGSL's
/// inherited bound (asserted in the test, from [`sin`]'s and [`cos`]'s asserted bounds); measured 3.9 ULP
/// where |cos x| > 0.1.
#[must_use]
#[inline]
pub(crate) fn tan(x: f32) -> f32 {
    let (s, c) = sin_cos(x);
    s / c
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    /// The sin/cos bound asserted for every finite x (WGSL's is 2^-11 on [-π, π]).
    const SIN_COS_ABS: f64 = 1.5e-7;

    #[test]
    fn sin_cos_accuracy() {
        let pi = std::f32::consts::PI;
        let small = range(-pi, pi, 17);
        assert!(worst(&small, sin, f64::sin).abs <= 2f64.powi(-11));
        assert!(worst(&small, cos, f64::cos).abs <= 2f64.powi(-11));
        check_abs("sin [-π, π]", &small, sin, f64::sin, 1e-7);
        check_abs("cos [-π, π]", &small, cos, f64::cos, 1e-7);
        let mid = range(-5000.0, 5000.0, 18);
        check_abs("sin [-5000, 5000]", &mid, sin, f64::sin, SIN_COS_ABS);
        check_abs("cos [-5000, 5000]", &mid, cos, f64::cos, SIN_COS_ABS);
        let all = bit_range(0.0, f32::MAX, true, 19);
        check_abs("sin all", &all, sin, f64::sin, SIN_COS_ABS);
        check_abs("cos all", &all, cos, f64::cos, SIN_COS_ABS);
        // Around the switch between the reductions, and near multiples of π/2 where r is smallest.
        let mut edge: Vec<f32> = (0..20_000u32).map(|i| f32::from_bits(4096f32.to_bits() - 10_000 + i)).collect();
        for k in 1..20_000 {
            let m = (f64::from(k) * std::f64::consts::FRAC_PI_2) as f32;
            edge.extend([m, f32::from_bits(m.to_bits() + 1), f32::from_bits(m.to_bits() - 1)]);
        }
        check_abs("sin edges", &edge, sin, f64::sin, SIN_COS_ABS);
        check_abs("cos edges", &edge, cos, f64::cos, SIN_COS_ABS);
        let tiny = bit_range(0.0, 1e-3, true, 20);
        check_ulp("sin tiny", &tiny, sin, f64::sin, 1.0);
        for x in [0.0f32, -0.0, 1e-45, -1e-45] {
            assert_eq!(sin(x).to_bits(), x.to_bits());
            assert_eq!(cos(x), 1.0);
        }
        for x in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            assert!(sin(x).is_nan() && cos(x).is_nan() && tan(x).is_nan());
        }
    }

    #[test]
    fn tan_is_sin_over_cos() {
        let mut xs = range(-std::f32::consts::PI, std::f32::consts::PI, 21);
        xs.extend(bit_range(0.0, f32::MAX, true, 22));
        let (mut worst_ulp, mut at) = (0.0f64, 0.0);
        for &x in &xs {
            let got = tan(x);
            assert_eq!(got.to_bits(), (sin(x) / cos(x)).to_bits(), "{x:e}");
            let (s, c) = (f64::from(x).sin(), f64::from(x).cos());
            let want = s / c;
            // Inherited from sin and cos within SIN_COS_ABS each, plus the division's rounding.
            let e = SIN_COS_ABS;
            if c.abs() <= 2.0 * e {
                continue;
            }
            let bound = (e + want.abs() * e) / (c.abs() - e) + ulp_of(want);
            assert!(abs_err(got, want) <= bound, "tan {x:e}: {got:e} vs {want:e}");
            if c.abs() > 0.1 && ulps(got, want) > worst_ulp {
                (worst_ulp, at) = (ulps(got, want), x);
            }
        }
        println!("tan (|cos| > 0.1): {worst_ulp:.3} ULP at {at:e}");
        assert_eq!(tan(-0.0).to_bits(), (-0.0f32).to_bits());
    }
}
