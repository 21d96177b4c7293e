//! The colour write of an unblended 8-bit target over a batch's lanes (docs/DESIGN.md §7): each
//! channel clamped as Vulkan clamps a fixed-point attachment's input ([`clamp_unorm`]), then
//! encoded, sRGB colour through the bucket table and one threshold comparison, linear channels as
//! `x * 255 + 0.5` truncated: [`TextureFormat::encode8_clamped`]'s rules.
//!
//! On AVX2 and AVX-512 the bucket and its threshold come in one gathered word (`bucket_words`:
//! the threshold's comparison becomes one of the low 16 bits, exact because a threshold in the
//! value's bucket shares its top 16 bits), and the rest are the same IEEE operations, so every
//! level writes the codes of the plain loop, which is the reference.

use super::shader::{ColorLanes, MAX_BATCH_LANES as MAX_LANES};
use super::target::TextureFormat;
use crate::simd::Level;

/// Encodes the first `n` lanes of `colour` (`n` rounded up to 16 lanes: the rest are never read)
/// as `Rgba8UnormSrgb` (`srgb`) or `Rgba8Unorm` codes.
pub(crate) fn encode_lanes(colour: &ColorLanes, n: usize, srgb: bool, codes: &mut [[u8; 4]; MAX_LANES], level: Level) {
    let n = n.next_multiple_of(16).min(MAX_LANES);
    match level {
        // SAFETY: the CPU has the level's features (`Level::available`); n is a multiple of 16
        // within the arrays.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { x86::encode_avx512(colour, n, srgb, codes) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { x86::encode_avx2(colour, n, srgb, codes) },
        _ => encode_plain(colour, n, srgb, codes),
    }
}

/// The reference: `encode8_clamped(clamp_unorm(v))` lane by lane.
fn encode_plain(colour: &ColorLanes, n: usize, srgb: bool, codes: &mut [[u8; 4]; MAX_LANES]) {
    let format = if srgb { TextureFormat::Rgba8UnormSrgb } else { TextureFormat::Rgba8Unorm };
    for (k, code) in codes.iter_mut().enumerate().take(n) {
        let v = clamp_unorm([colour[0][k], colour[1][k], colour[2][k], colour[3][k]]);
        *code = format.encode8_clamped(v);
    }
}

/// Vulkan: blend inputs (and the blend constant) of fixed-point attachments are clamped to [0, 1],
/// NaN to 0.
#[inline]
pub(crate) fn clamp_unorm(v: [f32; 4]) -> [f32; 4] {
    v.map(|c| if c > 0.0 { c.min(1.0) } else { 0.0 })
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{ColorLanes, MAX_LANES};
    use crate::color::bucket_words;

    /// # Safety
    /// The CPU has AVX-512F; `n` is a multiple of 16 and at most `MAX_LANES`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn encode_avx512(colour: &ColorLanes, n: usize, srgb: bool, codes: &mut [[u8; 4]; MAX_LANES]) {
        let words = bucket_words();
        let (zero, one, scale, half) =
            (_mm512_setzero_ps(), _mm512_set1_ps(1.0), _mm512_set1_ps(255.0), _mm512_set1_ps(0.5));
        let (low16, low17, step) = (_mm512_set1_epi32(0xffff), _mm512_set1_epi32(0x1_ffff), _mm512_set1_epi32(1));
        for k in (0..n).step_by(16) {
            let mut packed = _mm512_setzero_si512();
            for (c, channel) in colour.iter().enumerate() {
                // SAFETY (loads, gathers, store): k + 16 <= n <= MAX_LANES; a bucket index is at
                // most 1.0's (the value is clamped): inside both bucket tables, the byte table
                // having three bytes after it; a code indexes the 256 thresholds.
                let v = _mm512_loadu_ps(channel.as_ptr().add(k));
                // clamp_unorm: v > 0 (false for NaN) ? min(v, 1) : +0.
                let x = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(v, zero), _mm512_min_ps(v, one));
                let code = if srgb && c < 3 {
                    // One gather: the bucket's code and its threshold's low half (clamped, the
                    // value's top and low halves are non-negative integers).
                    let bits = _mm512_castps_si512(x);
                    let word = _mm512_i32gather_epi32::<4>(_mm512_srli_epi32::<16>(bits), words.as_ptr().cast());
                    let (code, t) = (_mm512_srli_epi32::<17>(word), _mm512_and_si512(word, low17));
                    let up = _mm512_cmpge_epi32_mask(_mm512_and_si512(bits, low16), t);
                    _mm512_mask_add_epi32(code, up, code, step)
                } else {
                    _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(x, scale), half))
                };
                packed = _mm512_or_si512(packed, _mm512_sllv_epi32(code, _mm512_set1_epi32(8 * c as i32)));
            }
            _mm512_storeu_si512(codes.as_mut_ptr().add(k).cast(), packed);
        }
    }

    /// # Safety
    /// The CPU has AVX2; `n` is a multiple of 8 and at most `MAX_LANES`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn encode_avx2(colour: &ColorLanes, n: usize, srgb: bool, codes: &mut [[u8; 4]; MAX_LANES]) {
        let words = bucket_words();
        let (zero, one, scale, half) =
            (_mm256_setzero_ps(), _mm256_set1_ps(1.0), _mm256_set1_ps(255.0), _mm256_set1_ps(0.5));
        let (low16, low17, step) = (_mm256_set1_epi32(0xffff), _mm256_set1_epi32(0x1_ffff), _mm256_set1_epi32(1));
        for k in (0..n).step_by(8) {
            let mut packed = _mm256_setzero_si256();
            for (c, channel) in colour.iter().enumerate() {
                // SAFETY: as in encode_avx512.
                let v = _mm256_loadu_ps(channel.as_ptr().add(k));
                let x = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(v, zero), _mm256_min_ps(v, one));
                let code = if srgb && c < 3 {
                    // As in encode_avx512; `low16 >= t` as `low16 > t - 1` (both fit i32).
                    let bits = _mm256_castps_si256(x);
                    let word = _mm256_i32gather_epi32::<4>(words.as_ptr().cast(), _mm256_srli_epi32::<16>(bits));
                    let (code, t) = (_mm256_srli_epi32::<17>(word), _mm256_and_si256(word, low17));
                    let up = _mm256_cmpgt_epi32(_mm256_and_si256(bits, low16), _mm256_sub_epi32(t, step));
                    // The comparison's all-ones lanes are -1: subtracting adds one.
                    _mm256_sub_epi32(code, up)
                } else {
                    _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(x, scale), half))
                };
                packed = _mm256_or_si256(packed, _mm256_sllv_epi32(code, _mm256_set1_epi32(8 * c as i32)));
            }
            _mm256_storeu_si256(codes.as_mut_ptr().add(k).cast(), packed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every level writes the reference's codes: values in and out of [0, 1], NaN, -0.0,
    /// infinities, every threshold and its neighbours, and random bits.
    #[test]
    fn every_level_encodes_as_the_reference() {
        let (_, _, thresholds) = crate::color::tables();
        let mut values: Vec<f32> = vec![0.0, -0.0, 1.0, -1.0, 2.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.5];
        for &t in &thresholds[..255] {
            values.extend([t, f32::from_bits(t.to_bits() - 1), f32::from_bits(t.to_bits() + 1)]);
        }
        for k in 0..=255 {
            values.push(k as f32 / 255.0);
            values.push((k as f32 + 0.5) / 255.0);
        }
        let mut seed = 0x2545_f491u32;
        values.extend((0..20_000).map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            if seed & 1 == 0 {
                f32::from_bits(seed)
            } else {
                (seed >> 8) as f32 / 16_777_216.0
            }
        }));
        for chunk in values.chunks(MAX_LANES) {
            let mut colour = [[0f32; MAX_LANES]; 4];
            for (k, &v) in chunk.iter().enumerate() {
                // Each channel sees every value, at shifted lanes.
                for (c, channel) in colour.iter_mut().enumerate() {
                    channel[(k + 37 * c) % chunk.len()] = v;
                }
            }
            for srgb in [true, false] {
                let mut want = [[0u8; 4]; MAX_LANES];
                encode_plain(&colour, MAX_LANES, srgb, &mut want);
                for level in crate::simd::levels_under_test().into_iter().filter(|&l| l != Level::Reference) {
                    let mut got = [[7u8; 4]; MAX_LANES];
                    encode_lanes(&colour, chunk.len(), srgb, &mut got, level);
                    assert_eq!(got[..chunk.len()], want[..chunk.len()], "{level:?} srgb {srgb}");
                }
            }
        }
    }
}
