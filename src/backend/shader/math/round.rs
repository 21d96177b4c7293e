//! Rounding and splitting (exact operations) and the small arithmetic builtins: `round`, `floor`,
//! `fract`, `modf`, `ldexp`, `frexp`, `quantize_to_f16`, `sign`, `saturate`, `step`, `smoothstep`, ...

// ---------------------------------------------------------------------------------------------------
// Rounding and splitting: exact operations.
// ---------------------------------------------------------------------------------------------------

/// WGSL `round`: to the nearest integer, ties to even. Exact.
#[must_use]
#[inline]
pub(crate) fn round(x: f32) -> f32 {
    let a = x.abs();
    // At 2^23 and above (and for inf and NaN) every f32 is already an integer.
    if a.is_nan() || a >= 8_388_608.0 {
        return x;
    }
    round_small(x)
}

/// [`round`] for `|x| < 2^23` (no NaN), without branches, for lane loops: adding 2^23 leaves no
/// fraction bits, so the hardware's round-to-nearest-even does the rounding.
#[must_use]
#[inline(always)]
pub(crate) fn round_small(x: f32) -> f32 {
    ((x.abs() + 8_388_608.0) - 8_388_608.0).copysign(x)
}

/// WGSL `floor`. Exact.
#[must_use]
#[inline]
pub(crate) fn floor(x: f32) -> f32 {
    x.floor()
}

/// WGSL `ceil`. Exact.
#[must_use]
#[inline]
pub(crate) fn ceil(x: f32) -> f32 {
    x.ceil()
}

/// WGSL `trunc`. Exact.
#[must_use]
#[inline]
pub(crate) fn trunc(x: f32) -> f32 {
    x.trunc()
}

/// WGSL `fract`: `x - floor(x)`, exactly that (so `fract(-1e-9)` is `1.0` after rounding, and
/// `fract(±inf)` is NaN).
#[must_use]
#[inline]
pub(crate) fn fract(x: f32) -> f32 {
    x - x.floor()
}

/// WGSL `modf`: `(fract, whole)` with `whole = trunc(x)` and `fract = x - whole` carrying `x`'s sign
/// (`modf(-2.0) = (-0.0, -2.0)`). For ±inf, as C's `modf`: `(±0, ±inf)`; NaN gives `(NaN, NaN)`.
#[must_use]
#[inline]
pub(crate) fn modf(x: f32) -> (f32, f32) {
    let whole = x.trunc();
    if x.is_infinite() {
        return (0.0f32.copysign(x), x);
    }
    ((x - whole).copysign(x), whole)
}

/// WGSL `ldexp`: `x · 2^e`, correctly rounded (one rounding, in the subnormal range only), for every
/// `e`: overflow gives ±inf, underflow ±0, and no `i32` arithmetic can overflow. ±0, ±inf and NaN are
/// returned as they are.
#[must_use]
pub(crate) fn ldexp(x: f32, e: i32) -> f32 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let bits = x.to_bits();
    let sign = bits & 0x8000_0000;
    let mut exp = ((bits >> 23) & 0xff) as i32;
    let mut man = bits & 0x007f_ffff;
    if exp == 0 {
        // Subnormal: move the leading 1 up to bit 23 and lower the exponent to match.
        let shift = man.leading_zeros() - 8;
        man = (man << shift) & 0x007f_ffff;
        exp = 1 - shift as i32;
    }
    // |x| = (2^23 + man) · 2^(exp - 150). Beyond ±400 every finite x has over- or underflowed.
    let ne = exp + e.clamp(-400, 400);
    if ne >= 255 {
        return f32::from_bits(sign | 0x7f80_0000);
    }
    if ne >= 1 {
        return f32::from_bits(sign | ((ne as u32) << 23) | man);
    }
    // Subnormal result: the significand in units of 2^-149 is m / 2^(1 - ne); round to nearest even.
    let m = man | 0x0080_0000;
    let shift = (1 - ne) as u32;
    if shift > 24 {
        // m / 2^shift < 2^24 / 2^25 = 1/2: rounds to zero.
        return f32::from_bits(sign);
    }
    let q = m >> shift;
    let rem = m & ((1 << shift) - 1);
    let half = 1 << (shift - 1);
    // A carry out of the subnormal field lands on the smallest normal's bit pattern, which is right.
    let q = if rem > half || (rem == half && q & 1 == 1) { q + 1 } else { q };
    f32::from_bits(sign | q)
}

/// WGSL `frexp`: `(fract, exp)` with `x = fract · 2^exp` and `|fract|` in [0.5, 1). ±0 gives `(±0, 0)`;
/// ±inf and NaN give `(x, 0)`. Exact.
#[must_use]
pub(crate) fn frexp(x: f32) -> (f32, i32) {
    if x == 0.0 || !x.is_finite() {
        return (x, 0);
    }
    let mut bits = x.to_bits();
    let mut bias = 126;
    if bits & 0x7f80_0000 == 0 {
        // Subnormal: scale by 2^25 (exact) so the exponent field is valid.
        bits = (x * 33_554_432.0).to_bits();
        bias += 25;
    }
    let exp = ((bits >> 23) & 0xff) as i32 - bias;
    (f32::from_bits((bits & 0x807f_ffff) | (126 << 23)), exp)
}

/// WGSL `quantizeToF16`: `x` rounded to the nearest binary16 (ties to even) and back. Exact in the sense
/// of IEEE conversion: beyond binary16's range it gives ±inf, below it ±0 or a binary16 subnormal. NaN
/// stays NaN (quiet, top 10 payload bits kept).
#[must_use]
#[inline]
pub(crate) fn quantize_to_f16(x: f32) -> f32 {
    f16_bits_to_f32(f32_to_f16_bits(x))
}

/// `x` as binary16 bits, rounded to nearest even (IEEE conversion).
#[must_use]
pub(super) fn f32_to_f16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x007f_ffff;
    if exp == 0xff {
        return if man == 0 { sign | 0x7c00 } else { sign | 0x7e00 | (man >> 13) as u16 };
    }
    let e = exp - 127;
    if e > 15 {
        return sign | 0x7c00;
    }
    if e >= -14 {
        // Normal binary16: keep 10 of the 23 fraction bits. A carry may reach the exponent, and from
        // there inf: both are the right rounding.
        let h = (((e + 15) as u32) << 10) | (man >> 13);
        let rem = man & 0x1fff;
        let h = if rem > 0x1000 || (rem == 0x1000 && h & 1 == 1) { h + 1 } else { h };
        return sign | h as u16;
    }
    // Subnormal binary16: units of 2^-24. |x| = m · 2^(e - 23), so m is shifted right by -e - 1 (≥ 14).
    let shift = (-e - 1) as u32;
    if shift > 25 {
        return sign;
    }
    let m = man | 0x0080_0000;
    let q = m >> shift;
    let rem = m & ((1 << shift) - 1);
    let half = 1 << (shift - 1);
    let q = if rem > half || (rem == half && q & 1 == 1) { q + 1 } else { q };
    sign | q as u16
}

/// Binary16 bits as f32 (exact).
#[must_use]
pub(super) fn f16_bits_to_f32(h: u16) -> f32 {
    let sign = u32::from(h & 0x8000) << 16;
    let exp = u32::from((h >> 10) & 0x1f);
    let man = u32::from(h & 0x03ff);
    if exp == 0x1f {
        return f32::from_bits(sign | 0x7f80_0000 | (man << 13));
    }
    if exp == 0 {
        // Zero or subnormal: man · 2^-24, exact in f32.
        let v = man as f32 * (1.0 / 16_777_216.0);
        return if sign != 0 { -v } else { v };
    }
    f32::from_bits(sign | ((exp + 112) << 23) | (man << 13))
}

/// WGSL `degrees`: `x · 57.295779513082322865` (180/π as f32), one rounding.
#[must_use]
#[inline]
pub(crate) fn degrees(x: f32) -> f32 {
    x * 57.29578
}

/// WGSL `radians`: `x · 0.017453292519943295474` (π/180 as f32), one rounding.
#[must_use]
#[inline]
pub(crate) fn radians(x: f32) -> f32 {
    x * 0.017453292
}

// ---------------------------------------------------------------------------------------------------
// Simple arithmetic builtins.
// ---------------------------------------------------------------------------------------------------

/// WGSL `sign`: -1, 0 or 1. ±0 gives +0, and NaN gives 0 (the project's choice; WGSL leaves it open).
#[must_use]
#[inline]
pub(crate) fn sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// WGSL `saturate`: `clamp(x, 0, 1)`; NaN gives 0 (the project's choice).
#[must_use]
#[inline]
pub(crate) fn saturate(x: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, 1.0)
    }
}

/// WGSL `step`: 1 where `edge <= x`, else 0 (so a NaN in either gives 0).
#[must_use]
#[inline]
pub(crate) fn step(edge: f32, x: f32) -> f32 {
    if edge <= x {
        1.0
    } else {
        0.0
    }
}

/// WGSL `smoothstep`: `t·t·(3 - 2t)` with `t = saturate((x - low) / (high - low))`, in that order; a NaN
/// `t` (as from `low == high == x`) counts as 0.
#[must_use]
#[inline]
pub(crate) fn smoothstep(low: f32, high: f32, x: f32) -> f32 {
    let t = saturate((x - low) / (high - low));
    (t * t) * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::super::pack::{pack2x16float, unpack2x16float};
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn rounding_and_splitting() {
        let mut rng = Rng(1);
        for i in 0..N {
            let x = SPECIALS.get(i).copied().unwrap_or_else(|| rng.bits());
            assert!(same(round(x), x.round_ties_even()), "round {x:e}");
            assert!(same(fract(x), x - x.floor()), "fract {x:e}");
            let (fr, wh) = modf(x);
            if x.is_finite() {
                assert!(same(wh, x.trunc()) && fr.to_bits() == (x - x.trunc()).copysign(x).to_bits(), "modf {x:e}");
            }
        }
        for (x, r) in [(0.5, 0.0), (1.5, 2.0), (2.5, 2.0), (-2.5, -2.0), (-0.4, -0.0), (8388607.5, 8388608.0)] {
            assert_eq!(round(x).to_bits(), f32::to_bits(r), "round {x}");
        }
        assert_eq!(modf(-2.0).0.to_bits(), (-0.0f32).to_bits());
        assert_eq!(modf(-2.75), (-0.75, -2.0));
        assert_eq!(modf(f32::NEG_INFINITY).0.to_bits(), (-0.0f32).to_bits());
        assert!(modf(f32::NAN).0.is_nan() && modf(f32::NAN).1.is_nan());
    }

    #[test]
    fn ldexp_is_exact() {
        let mut rng = Rng(2);
        for i in 0..N {
            let x = SPECIALS.get(i).copied().unwrap_or_else(|| rng.bits());
            let e = match i % 8 {
                0 => (rng.next() % 600) as i32 - 300,
                1 => rng.next() as i32,
                2 => (rng.next() % 60) as i32 - 175,
                _ => (rng.next() % 320) as i32 - 160,
            };
            let want = if e.abs() > 600 {
                if e > 0 {
                    x * f32::INFINITY
                } else {
                    x * 0.0
                }
            } else {
                // Exact in f64 (no over- or underflow there), then one correct rounding.
                (f64::from(x) * 2f64.powi(e)) as f32
            };
            let want = if x == 0.0 || !x.is_finite() { x } else { want };
            assert!(same(ldexp(x, e), want), "ldexp({x:e}, {e}) = {:e}, want {want:e}", ldexp(x, e));
        }
        assert_eq!(ldexp(1.0, i32::MAX), f32::INFINITY);
        assert_eq!(ldexp(-1.0, i32::MIN).to_bits(), (-0.0f32).to_bits());
        assert_eq!(ldexp(1.5, -149), 2.0 * 1e-45); // 1.5·2^-149 ties to even: 2^-148
        assert_eq!(ldexp(1.0, -150), 0.0); // exactly half the smallest subnormal: ties to 0
        assert_eq!(ldexp(f32::MAX, -277), f32::from_bits(1));
    }

    #[test]
    fn frexp_splits() {
        let mut rng = Rng(3);
        for i in 0..N {
            let x = SPECIALS.get(i).copied().unwrap_or_else(|| rng.bits());
            let (fr, e) = frexp(x);
            if x == 0.0 || !x.is_finite() {
                assert!(same(fr, x) && e == 0, "frexp {x:e}");
                continue;
            }
            assert!((0.5..1.0).contains(&fr.abs()), "frexp {x:e}: {fr:e}");
            assert_eq!(ldexp(fr, e).to_bits(), x.to_bits(), "frexp {x:e}");
        }
        assert_eq!(frexp(1e-45), (0.5, -148));
        assert_eq!(frexp(-8.0), (-0.5, 4));
    }

    #[test]
    fn f16_conversions_match_ieee() {
        use half::f16;
        let step = if cfg!(debug_assertions) { 20_011 } else { 2_003 };
        let check = |x: f32| {
            let want = f16::from_f32(x);
            let got = f32_to_f16_bits(x);
            if x.is_nan() {
                assert!(f16::from_bits(got).is_nan() && quantize_to_f16(x).is_nan(), "{x:e}");
            } else {
                assert_eq!(got, want.to_bits(), "f16 of {x:e}");
                assert_eq!(quantize_to_f16(x).to_bits(), want.to_f32().to_bits(), "quantize {x:e}");
            }
        };
        for b in (0..=u32::MAX).step_by(step) {
            check(f32::from_bits(b));
        }
        // Every binary16 value exactly, and the f32s one ulp either side of every midpoint.
        for h in 0..=u16::MAX {
            let v = f16::from_bits(h).to_f32();
            assert!(same(f16_bits_to_f32(h), v), "{h:#x}");
            if !v.is_finite() {
                continue;
            }
            check(v);
            let mid = (f64::from(v) + f64::from(f16::from_bits(h.wrapping_add(1)).to_f32())) * 0.5;
            let m = mid as f32;
            for d in [-1i32, 0, 1] {
                check(f32::from_bits(m.to_bits().wrapping_add_signed(d)));
            }
        }
        for x in SPECIALS {
            check(x);
        }
        assert_eq!(quantize_to_f16(65520.0), f32::INFINITY);
        assert_eq!(quantize_to_f16(65519.0), 65504.0);
        assert_eq!(pack2x16float([1.0, -2.0]), 0xc000_3c00);
        assert_eq!(unpack2x16float(0xc000_3c00), [1.0, -2.0]);
    }

    #[test]
    fn small_builtins() {
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
        assert_eq!(smoothstep(0.0, 2.0, 3.0), 1.0);
        assert_eq!(smoothstep(1.0, 0.0, 0.25), 0.84375);
        assert_eq!(smoothstep(1.0, 1.0, 1.0), 0.0);
        assert_eq!(smoothstep(0.0, 4.0, 1.0), 0.15625);
        assert_eq!(step(1.0, 1.0), 1.0);
        assert_eq!(step(1.0, 0.5), 0.0);
        assert_eq!(step(f32::NAN, 0.5), 0.0);
        assert_eq!((sign(-3.0), sign(0.0), sign(-0.0), sign(2.0), sign(f32::NAN)), (-1.0, 0.0, 0.0, 1.0, 0.0));
        assert_eq!((saturate(-1.0), saturate(0.25), saturate(7.0), saturate(f32::NAN)), (0.0, 0.25, 1.0, 0.0));
        assert_eq!(degrees(std::f32::consts::PI), 180.0);
        assert_eq!(radians(180.0), std::f32::consts::PI);
        assert_eq!((floor(-0.5), ceil(-0.5).to_bits(), trunc(-1.5)), (-1.0, (-0.0f32).to_bits(), -1.0));
    }
}
