//! Colour conversions: sRGB (IEC 61966-2-1) and the one place where f32 becomes unorm8.
//!
//! The sRGB curve needs `x^2.4`, which libm computes differently on different platforms. Here it is
//! evaluated at compile time, in f64, by an exact procedure (`y^2.4 = y^2 * fifth_root(y^2)`, the root by a fixed
//! number of Newton steps) using only IEEE operations, and kept in two tables: the 256 decoded values
//! of an 8-bit code, and the 255 linear thresholds where encoding steps from one code to the next.
//! Encoding is then a search among thresholds, which is exactly "round 255 * srgb(x) to nearest".

/// `y^(1/5)` for `y` in (0, 1], by Newton's method from 1.0 with a fixed step count (deterministic:
/// the same IEEE operations everywhere; evaluated at compile time).
const fn fifth_root(y: f64) -> f64 {
    let mut r = 1.0f64;
    let mut i = 0;
    while i < 64 {
        let r2 = r * r;
        let r4 = r2 * r2;
        r = (4.0 * r + y / r4) / 5.0;
        i += 1;
    }
    r
}

/// sRGB-encoded `c` in [0, 1] to linear, the exact IEC 61966-2-1 formula, in f64.
const fn srgb_to_linear_f64(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        let y = (c + 0.055) / 1.055;
        let y2 = y * y;
        y2 * fifth_root(y2)
    }
}

/// Buckets cover the bit patterns of [0, 1.0], 1.0's bucket last: `1.0f32.to_bits() >> 16` + 1.
pub(crate) const BUCKETS: usize = (0x3f80_0000u32 >> 16) as usize + 1;

struct Tables {
    decode: [f32; 256],
    /// `thresholds[k]`: the smallest linear value that encodes to code k + 1 (rounded to f32);
    /// `thresholds[255]` is an infinite sentinel.
    thresholds: [f32; 256],
    unorm: [f32; 256],
    /// For each bucket of f32 values in [0, 1) sharing their top 16 bits, the code of the bucket's
    /// lowest value. No bucket holds two thresholds (checked when the table is built), so a code is
    /// this plus one comparison with the next threshold.
    buckets: [u8; BUCKETS],
    /// The buckets and their thresholds in one word, for the lane encoder's single gather:
    /// `code << 17 | t`, where `t` is the low 16 bits of `thresholds[code]` when that threshold lies
    /// in the bucket (then, the top 16 bits being equal, `x >= threshold` is `low16(x) >= t`), and
    /// 0x10000 (never reached) when it lies beyond.
    bucket_words: [u32; BUCKETS],
}

/// How many of the 255 finite thresholds are at or below `x` (for non-negative `x`).
const fn count_at_or_below(thresholds: &[f32; 256], x: f32) -> usize {
    let (mut lo, mut hi) = (0usize, 255usize);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if thresholds[mid] <= x {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

const fn build_tables() -> Tables {
    let mut decode = [0.0f32; 256];
    let mut unorm = [0.0f32; 256];
    let mut thresholds = [f32::INFINITY; 256];
    let mut k = 0;
    while k < 256 {
        decode[k] = srgb_to_linear_f64(k as f64 / 255.0) as f32;
        unorm[k] = k as f32 / 255.0;
        if k < 255 {
            thresholds[k] = srgb_to_linear_f64((k as f64 + 0.5) / 255.0) as f32;
        }
        k += 1;
    }
    let mut buckets = [0u8; BUCKETS];
    // 1.0 and the bucket it opens encode to 255 (only 1.0 itself is reached: inputs are clamped).
    buckets[BUCKETS - 1] = 255;
    let mut b = 0;
    while b < BUCKETS - 1 {
        let lo = f32::from_bits((b as u32) << 16);
        let hi = f32::from_bits(((b as u32) << 16) | 0xffff);
        let code = count_at_or_below(&thresholds, lo);
        assert!(count_at_or_below(&thresholds, hi) <= code + 1, "an sRGB bucket holds two thresholds");
        buckets[b] = code as u8;
        b += 1;
    }
    let mut bucket_words = [0u32; BUCKETS];
    let mut b = 0;
    while b < BUCKETS {
        let code = buckets[b] as u32;
        let threshold = thresholds[code as usize].to_bits();
        let t = if threshold >> 16 == b as u32 { threshold & 0xffff } else { 0x1_0000 };
        bucket_words[b] = code << 17 | t;
        b += 1;
    }
    Tables { decode, thresholds, unorm, buckets, bucket_words }
}

/// Built at compile time, with IEEE arithmetic.
static TABLES: Tables = build_tables();

/// Decodes an 8-bit sRGB code to linear.
#[inline]
#[must_use]
pub fn srgb8_to_linear(code: u8) -> f32 {
    TABLES.decode[code as usize]
}

/// Encodes linear `x` to the nearest 8-bit sRGB code; values outside [0, 1] clamp, NaN gives 0.
#[inline]
#[must_use]
pub fn linear_to_srgb8(x: f32) -> u8 {
    // The number of thresholds at or below x, found through the bucket of x's top 16 bits.
    if !(x > 0.0) {
        return 0; // also NaN
    }
    if x >= 1.0 {
        return 255;
    }
    let code = TABLES.buckets[(x.to_bits() >> 16) as usize];
    code + u8::from(x >= TABLES.thresholds[code as usize])
}

/// [`linear_to_srgb8`] of a value already in [0, 1] (not NaN, not -0.0): the bucket and one
/// comparison, no range checks (the colour write clamps first).
#[inline]
#[must_use]
pub fn clamped_to_srgb8(x: f32) -> u8 {
    debug_assert!((0.0..=1.0).contains(&x) && x.to_bits() >> 31 == 0, "{x}");
    let code = TABLES.buckets[(x.to_bits() >> 16) as usize];
    code + u8::from(x >= TABLES.thresholds[code as usize])
}

/// [`f32_to_unorm8`] of a value already in [0, 1].
#[inline]
#[must_use]
pub fn clamped_to_unorm8(x: f32) -> u8 {
    debug_assert!((0.0..=1.0).contains(&x), "{x}");
    // SAFETY: x * 255 + 0.5 is in [0.5, 255.5]: finite and in u8's range; truncation is floor.
    unsafe { (x * 255.0 + 0.5).to_int_unchecked::<u8>() }
}

/// The tables behind the conversions, for the lane kernels that gather from them
/// (`cube::gather`) and their tests: the sRGB decode of each code, `code / 255`, and the encode
/// thresholds.
#[must_use]
pub(crate) fn tables() -> (&'static [f32; 256], &'static [f32; 256], &'static [f32; 256]) {
    (&TABLES.decode, &TABLES.unorm, &TABLES.thresholds)
}

/// The buckets with their thresholds, one word each (see `Tables::bucket_words`).
#[must_use]
pub(crate) fn bucket_words() -> &'static [u32; BUCKETS] {
    &TABLES.bucket_words
}

/// An 8-bit unorm code to f32 (`code / 255`).
#[inline]
#[must_use]
pub fn unorm8_to_f32(code: u8) -> f32 {
    TABLES.unorm[code as usize]
}

/// f32 to unorm8: clamp to [0, 1] (NaN to 0), then round to nearest.
#[inline]
#[must_use]
pub fn f32_to_unorm8(x: f32) -> u8 {
    let c = if x > 0.0 { x.min(1.0) } else { 0.0 };
    // c * 255 + 0.5 is in [0.5, 255.5]: truncation is floor here.
    (c * 255.0 + 0.5) as u8
}

/// f32 to unorm16 (16-bit PNG output of float targets): clamp (NaN to 0), round to nearest.
#[inline]
#[must_use]
pub fn f32_to_unorm16(x: f32) -> u16 {
    let c = if x > 0.0 { x.min(1.0) } else { 0.0 };
    (c * 65535.0 + 0.5) as u16
}

/// f32 to the nearest binary16 (ties to even) and back: what an `rgba16float` texel holds.
#[inline]
#[must_use]
pub fn round_to_f16(x: f32) -> f32 {
    half::f16::from_f32(x).to_f32()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_code() {
        for k in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb8_to_linear(k)), k, "code {k}");
        }
    }

    #[test]
    fn srgb_matches_reference_formula() {
        for k in 0..=255u8 {
            let c = k as f64 / 255.0;
            let reference = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
            assert!((srgb8_to_linear(k) as f64 - reference).abs() < 1e-7, "code {k}");
        }
    }

    #[test]
    fn srgb_encode_is_nearest() {
        // Against the direct formula in f64 at many points away from the rounding boundaries.
        for i in 0..=10000 {
            let x = i as f32 / 10000.0;
            let xf = x as f64;
            let s = if xf <= 0.0031308 { xf * 12.92 } else { 1.055 * xf.powf(1.0 / 2.4) - 0.055 };
            let exact = s * 255.0;
            if (exact - exact.floor() - 0.5).abs() < 1e-4 {
                continue;
            }
            assert_eq!(linear_to_srgb8(x), exact.round() as u8, "x = {x}");
        }
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(2.0), 255);
        // Both zeros encode to 0: -0.0's bits are no bucket index, so it must never reach the table.
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(-0.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
    }

    /// The bucket lookup equals the plain count of thresholds, on a dense sweep of [0, 1] and at every
    /// threshold and its neighbours.
    #[test]
    fn srgb_encode_lookup_equals_threshold_count() {
        let t = &TABLES;
        let reference = |x: f32| t.thresholds[..255].partition_point(|&th| th <= x) as u8;
        let mut xs: Vec<f32> = (0..=2_000_000).map(|i| i as f32 / 2_000_000.0).collect();
        for th in &t.thresholds[..255] {
            let b = th.to_bits();
            xs.extend([f32::from_bits(b - 1), *th, f32::from_bits(b + 1)]);
        }
        xs.extend([f32::from_bits(1), f32::MIN_POSITIVE, 0.999_999_94]);
        for x in xs {
            assert_eq!(linear_to_srgb8(x), reference(x), "x = {x:e}");
        }
    }

    /// The colour write's unchecked encodes give the checked ones' codes for every f32 in [0, 1]
    /// (every bit pattern from +0.0 to 1.0).
    #[test]
    fn clamped_encodes_match_the_checked_ones_on_all_of_0_to_1() {
        for bits in 0..=1.0f32.to_bits() {
            let x = f32::from_bits(bits);
            assert_eq!(clamped_to_srgb8(x), linear_to_srgb8(x), "{x:e}");
            assert_eq!(clamped_to_unorm8(x), f32_to_unorm8(x), "{x:e}");
        }
    }

    #[test]
    fn unorm8_rounds_to_nearest_and_clamps() {
        for k in 0..=255u8 {
            assert_eq!(f32_to_unorm8(unorm8_to_f32(k)), k);
        }
        assert_eq!(f32_to_unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(f32_to_unorm8(0.5 / 255.0 + 1e-6), 1);
        assert_eq!(f32_to_unorm8(-3.0), 0);
        assert_eq!(f32_to_unorm8(7.0), 255);
        assert_eq!(f32_to_unorm8(f32::NAN), 0);
        assert_eq!(f32_to_unorm8(f32::INFINITY), 255);
    }
}
