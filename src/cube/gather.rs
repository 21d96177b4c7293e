//! Step 2 of the lane kernel (`cube::lanes`): each lane's four taps read and filtered, for lanes
//! whose taps all lie on their face (docs/DESIGN.md §7).
//!
//! On AVX2 and AVX-512 the taps are gathered, 8 or 16 lanes an instruction: the texels from the
//! one array that holds all six faces, then, for 8-bit storage, each channel's linear value from
//! the exact decode table. A gather only loads, so it reads the same values a plain loop does; the
//! filter is `lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)` with `lerp(x, y, w) = x + (y - x) * w`
//! per channel, `sample_linear`'s operations in its order, as separate multiplies and adds (the
//! compiler never fuses intrinsics into FMA). The plain loop is the reference of both and runs on
//! every other level.

use super::{CubeMap, Faces};
use crate::pipeline::shader::{ColorLanes, MAX_BATCH_LANES as MAX_LANES};
use crate::pipeline::target::TextureFormat;
use crate::simd::Level;

/// Lane loops run over whole vectors of the widest width (16 lanes); lanes past the last in use
/// compute on whatever they hold and are never read.
pub(super) const LANE_CHUNK: usize = 16;
const _: () = assert!(MAX_LANES.is_multiple_of(LANE_CHUNK));

/// Step 1's result: per lane, the storage index of its first tap (`t00`; 0 for a lane not
/// `inside`), its weights, and whether all four taps lie on its face.
pub(super) struct Taps {
    pub(super) first: [i32; MAX_LANES],
    pub(super) a: [f32; MAX_LANES],
    pub(super) b: [f32; MAX_LANES],
    pub(super) inside: [bool; MAX_LANES],
}

impl Taps {
    pub(super) fn new() -> Self {
        Self { first: [0; MAX_LANES], a: [0.0; MAX_LANES], b: [0.0; MAX_LANES], inside: [false; MAX_LANES] }
    }
}

/// Each channel's decode table of an 8-bit format: sRGB colour and linear alpha, or all linear.
fn decode_tables(format: TextureFormat) -> [&'static [f32; 256]; 4] {
    let (srgb, unorm, _) = crate::texture::color::tables();
    if format == TextureFormat::Rgba8UnormSrgb {
        [srgb, srgb, srgb, unorm]
    } else {
        [unorm; 4]
    }
}

/// Filters the first `n` lanes of `taps` (a multiple of [`LANE_CHUNK`]) into `out` at `level`;
/// lanes not `inside` get a value of texel 0 that the caller replaces.
pub(super) fn filter_taps(cube: &CubeMap, taps: &Taps, n: usize, out: &mut ColorLanes, level: Level) {
    debug_assert!(n.is_multiple_of(LANE_CHUNK) && n <= MAX_LANES);
    let size = cube.size as usize;
    // Every index read is t00 + {0, 1, N, N + 1} with t00 inside a face with room for all four,
    // or 0 + those, which six faces of N * N >= N + 2 texels also hold.
    debug_assert!(taps.first[..n].iter().all(|&i| i >= 0 && (i as usize) + size + 1 < 6 * size * size));
    match &cube.faces {
        Faces::Eight(texels) => {
            let tables = decode_tables(cube.format);
            match level {
                // SAFETY: the CPU has the level's features (`Level::available`); indices as above.
                #[cfg(target_arch = "x86_64")]
                Level::Avx512 => unsafe { x86::eight_avx512(texels, size, taps, n, &tables, out) },
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Level::Avx2 => unsafe { x86::eight_avx2(texels, size, taps, n, &tables, out) },
                _ => eight_plain(texels, size, taps, n, &tables, out),
            }
        }
        Faces::Float(texels) => match level {
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => unsafe { x86::float_avx512(texels, size, taps, n, out) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => unsafe { x86::float_avx2(texels, size, taps, n, out) },
            _ => float_plain(texels, size, taps, n, out),
        },
    }
}

/// `x + (y - x) * w`.
#[inline(always)]
fn lerp(x: f32, y: f32, w: f32) -> f32 {
    x + (y - x) * w
}

/// The reference: 8-bit taps decoded through `tables`, lane by lane.
#[allow(clippy::needless_range_loop)] // a lane indexes five arrays
fn eight_plain(
    texels: &[[u8; 4]],
    size: usize,
    taps: &Taps,
    n: usize,
    tables: &[&[f32; 256]; 4],
    out: &mut ColorLanes,
) {
    for k in 0..n {
        let i = taps.first[k] as usize;
        let t = [texels[i], texels[i + 1], texels[i + size], texels[i + size + 1]];
        for (c, table) in tables.iter().enumerate() {
            let [t00, t10, t01, t11] = t.map(|texel| table[texel[c] as usize]);
            let (a, b) = (taps.a[k], taps.b[k]);
            out[c][k] = lerp(lerp(t00, t10, a), lerp(t01, t11, a), b);
        }
    }
}

/// The reference for float storage.
#[allow(clippy::needless_range_loop)] // a lane indexes five arrays
fn float_plain(texels: &[[f32; 4]], size: usize, taps: &Taps, n: usize, out: &mut ColorLanes) {
    for k in 0..n {
        let i = taps.first[k] as usize;
        let t = [texels[i], texels[i + 1], texels[i + size], texels[i + size + 1]];
        for (c, channel) in out.iter_mut().enumerate() {
            let (a, b) = (taps.a[k], taps.b[k]);
            channel[k] = lerp(lerp(t[0][c], t[1][c], a), lerp(t[2][c], t[3][c], a), b);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{ColorLanes, Taps};

    /// The filter of one channel from its four taps' values, `lerp`'s operations in its order.
    macro_rules! filter {
        ($add:ident, $sub:ident, $mul:ident, $t:expr, $a:expr, $b:expr) => {{
            let [t00, t10, t01, t11] = $t;
            let top = $add(t00, $mul($sub(t10, t00), $a));
            let bottom = $add(t01, $mul($sub(t11, t01), $a));
            $add(top, $mul($sub(bottom, top), $b))
        }};
    }

    /// # Safety
    /// The CPU has AVX-512F; every `first[k] + {0, 1, size, size + 1}` indexes `texels`; `n` is a
    /// multiple of 16 and at most `MAX_LANES`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn eight_avx512(
        texels: &[[u8; 4]],
        size: usize,
        taps: &Taps,
        n: usize,
        tables: &[&[f32; 256]; 4],
        out: &mut ColorLanes,
    ) {
        let base = texels.as_ptr().cast::<i32>();
        let (one, row, byte) = (_mm512_set1_epi32(1), _mm512_set1_epi32(size as i32), _mm512_set1_epi32(0xff));
        for k in (0..n).step_by(16) {
            // SAFETY (loads, gathers, stores): k + 16 <= n <= MAX_LANES, indices as the contract says.
            let i00 = _mm512_loadu_si512(taps.first.as_ptr().add(k).cast());
            let i01 = _mm512_add_epi32(i00, row);
            let idx = [i00, _mm512_add_epi32(i00, one), i01, _mm512_add_epi32(i01, one)];
            let t = idx.map(|i| _mm512_i32gather_epi32::<4>(i, base));
            let (a, b) = (_mm512_loadu_ps(taps.a.as_ptr().add(k)), _mm512_loadu_ps(taps.b.as_ptr().add(k)));
            for (c, table) in tables.iter().enumerate() {
                let shift = _mm512_set1_epi32(8 * c as i32);
                let codes = t.map(|t| _mm512_and_si512(_mm512_srlv_epi32(t, shift), byte));
                let first = _mm512_permutexvar_epi32(_mm512_setzero_si512(), codes[0]);
                let differ = codes.iter().fold(0u16, |m, &code| m | _mm512_cmpneq_epi32_mask(code, first));
                let value = if differ == 0 {
                    // Every tap of every lane holds one code (an opaque alpha, a flat colour): the
                    // filter of four equal values x is x exactly (x + (x - x) * w = x, the weights
                    // being finite), so the value is the table's, with no gathers.
                    let code = _mm_cvtsi128_si32(_mm512_castsi512_si128(codes[0])) as usize & 0xff;
                    _mm512_set1_ps(table[code])
                } else {
                    let v = codes.map(|code| _mm512_i32gather_ps::<4>(code, table.as_ptr()));
                    filter!(_mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, v, a, b)
                };
                _mm512_storeu_ps(out[c].as_mut_ptr().add(k), value);
            }
        }
    }

    /// # Safety
    /// As [`eight_avx512`], with AVX2 and `n` a multiple of 8.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn eight_avx2(
        texels: &[[u8; 4]],
        size: usize,
        taps: &Taps,
        n: usize,
        tables: &[&[f32; 256]; 4],
        out: &mut ColorLanes,
    ) {
        let base = texels.as_ptr().cast::<i32>();
        let (one, row, byte) = (_mm256_set1_epi32(1), _mm256_set1_epi32(size as i32), _mm256_set1_epi32(0xff));
        for k in (0..n).step_by(8) {
            // SAFETY: as in eight_avx512.
            let i00 = _mm256_loadu_si256(taps.first.as_ptr().add(k).cast());
            let i01 = _mm256_add_epi32(i00, row);
            let idx = [i00, _mm256_add_epi32(i00, one), i01, _mm256_add_epi32(i01, one)];
            let t = idx.map(|i| _mm256_i32gather_epi32::<4>(base, i));
            let (a, b) = (_mm256_loadu_ps(taps.a.as_ptr().add(k)), _mm256_loadu_ps(taps.b.as_ptr().add(k)));
            for (c, table) in tables.iter().enumerate() {
                let shift = _mm256_set1_epi32(8 * c as i32);
                let v = t.map(|t| {
                    let code = _mm256_and_si256(_mm256_srlv_epi32(t, shift), byte);
                    _mm256_i32gather_ps::<4>(table.as_ptr(), code)
                });
                let value = filter!(_mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps, v, a, b);
                _mm256_storeu_ps(out[c].as_mut_ptr().add(k), value);
            }
        }
    }

    /// # Safety
    /// As [`eight_avx512`]; float texels, whose channel offsets `4 * index + c` fit i32 for every
    /// face size up to `MAX_FACE_SIZE` (6 * 8192^2 * 4 < 2^31).
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn float_avx512(texels: &[[f32; 4]], size: usize, taps: &Taps, n: usize, out: &mut ColorLanes) {
        let base = texels.as_ptr().cast::<f32>();
        let (four, row) = (_mm512_set1_epi32(4), _mm512_set1_epi32(4 * size as i32));
        for k in (0..n).step_by(16) {
            // SAFETY: as in eight_avx512.
            let o00 = _mm512_slli_epi32::<2>(_mm512_loadu_si512(taps.first.as_ptr().add(k).cast()));
            let o01 = _mm512_add_epi32(o00, row);
            let offsets = [o00, _mm512_add_epi32(o00, four), o01, _mm512_add_epi32(o01, four)];
            let (a, b) = (_mm512_loadu_ps(taps.a.as_ptr().add(k)), _mm512_loadu_ps(taps.b.as_ptr().add(k)));
            for (c, channel) in out.iter_mut().enumerate() {
                let v = offsets.map(|o| _mm512_i32gather_ps::<4>(o, base.add(c)));
                let value = filter!(_mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, v, a, b);
                _mm512_storeu_ps(channel.as_mut_ptr().add(k), value);
            }
        }
    }

    /// # Safety
    /// As [`float_avx512`], with AVX2 and `n` a multiple of 8.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn float_avx2(texels: &[[f32; 4]], size: usize, taps: &Taps, n: usize, out: &mut ColorLanes) {
        let base = texels.as_ptr().cast::<f32>();
        let (four, row) = (_mm256_set1_epi32(4), _mm256_set1_epi32(4 * size as i32));
        for k in (0..n).step_by(8) {
            // SAFETY: as in eight_avx512.
            let o00 = _mm256_slli_epi32::<2>(_mm256_loadu_si256(taps.first.as_ptr().add(k).cast()));
            let o01 = _mm256_add_epi32(o00, row);
            let offsets = [o00, _mm256_add_epi32(o00, four), o01, _mm256_add_epi32(o01, four)];
            let (a, b) = (_mm256_loadu_ps(taps.a.as_ptr().add(k)), _mm256_loadu_ps(taps.b.as_ptr().add(k)));
            for (c, channel) in out.iter_mut().enumerate() {
                let v = offsets.map(|o| _mm256_i32gather_ps::<4>(base.add(c), o));
                let value = filter!(_mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps, v, a, b);
                _mm256_storeu_ps(channel.as_mut_ptr().add(k), value);
            }
        }
    }
}
