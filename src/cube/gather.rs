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
/// `inside`), that tap's row and column in the storage seen as one image of six faces stacked
/// (`face * N + j`, `i`), its weights, and whether all four taps lie on its face.
pub(super) struct Taps {
    pub(super) first: [i32; MAX_LANES],
    pub(super) row: [i32; MAX_LANES],
    pub(super) col: [i32; MAX_LANES],
    pub(super) a: [f32; MAX_LANES],
    pub(super) b: [f32; MAX_LANES],
    pub(super) inside: [bool; MAX_LANES],
}

impl Taps {
    pub(super) const fn new() -> Self {
        Self {
            first: [0; MAX_LANES],
            row: [0; MAX_LANES],
            col: [0; MAX_LANES],
            a: [0.0; MAX_LANES],
            b: [0.0; MAX_LANES],
            inside: [false; MAX_LANES],
        }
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
    /// The CPU has AVX-512F; every `first[k] + {0, 1, size, size + 1}` indexes `texels`, and
    /// `row[k] * size + col[k] == first[k]` for every lane `inside`; `n` is a multiple of 16 and at
    /// most `MAX_LANES`.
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
        // The storage as one image of six faces stacked: 6 * size rows of `size` texels.
        let rows = 6 * size as i32;
        for k in (0..n).step_by(16) {
            // SAFETY (loads, gathers, stores): k + 16 <= n <= MAX_LANES, indices as the contract says.
            let (a, b) = (_mm512_loadu_ps(taps.a.as_ptr().add(k)), _mm512_loadu_ps(taps.b.as_ptr().add(k)));
            let inside = _mm512_cvtepu8_epi32(_mm_loadu_si128(taps.inside.as_ptr().add(k).cast()));
            let inside = _mm512_test_epi32_mask(inside, inside);
            let (r, c) = (
                _mm512_loadu_si512(taps.row.as_ptr().add(k).cast()),
                _mm512_loadu_si512(taps.col.as_ptr().add(k).cast()),
            );
            if inside != 0 && size >= 4 {
                // Under magnification the 16 lanes' taps (8 x 2 pixels) lie in a few texels: read
                // that window once, decode it once, and give each lane its taps by permutes, in
                // place of four gathers of texels and a gather of values per tap and channel. The
                // window is 4 x 4 or 8 x 4 texels at (r0, c0), moved inside the storage, holding
                // every inside lane's taps (r..=r + 1, c..=c + 1); the other lanes' values are
                // replaced by the caller, whatever they read.
                let (rmin, rmax) = (_mm512_mask_reduce_min_epi32(inside, r), _mm512_mask_reduce_max_epi32(inside, r));
                let (cmin, cmax) = (_mm512_mask_reduce_min_epi32(inside, c), _mm512_mask_reduce_max_epi32(inside, c));
                let r0 = rmin.min(rows - 4);
                if rmax - r0 <= 2 {
                    let window = Window { r, c, r0, a, b };
                    if cmax - cmin.min(size as i32 - 4) <= 2 {
                        window.read(base, size, 4, cmin.min(size as i32 - 4), tables, out, k);
                        continue;
                    }
                    if size >= 8 && cmax - cmin.min(size as i32 - 8) <= 6 {
                        window.read(base, size, 8, cmin.min(size as i32 - 8), tables, out, k);
                        continue;
                    }
                }
            }
            let i00 = _mm512_loadu_si512(taps.first.as_ptr().add(k).cast());
            let i01 = _mm512_add_epi32(i00, row);
            let idx = [i00, _mm512_add_epi32(i00, one), i01, _mm512_add_epi32(i01, one)];
            let t = idx.map(|i| _mm512_i32gather_epi32::<4>(i, base));
            for (c, table) in tables.iter().enumerate() {
                let codes = t.map(|t| channel(t, c, byte));
                let first = _mm512_permutexvar_epi32(_mm512_setzero_si512(), codes[0]);
                let differ = codes.iter().fold(0u16, |m, &code| m | _mm512_cmpneq_epi32_mask(code, first));
                let value = if differ == 0 {
                    // Every tap of every lane holds one code (an opaque alpha, a flat colour): the
                    // filter of four equal values x is x exactly (x + (x - x) * w = x, the weights
                    // being finite), so the value is the table's, with no gathers.
                    flat(codes[0], table)
                } else {
                    let v = codes.map(|code| _mm512_i32gather_ps::<4>(code, table.as_ptr()));
                    filter!(_mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, v, a, b)
                };
                _mm512_storeu_ps(out[c].as_mut_ptr().add(k), value);
            }
        }
    }

    /// Channel `c`'s codes of packed texels.
    #[inline(always)]
    unsafe fn channel(t: __m512i, c: usize, byte: __m512i) -> __m512i {
        _mm512_and_si512(_mm512_srlv_epi32(t, _mm512_set1_epi32(8 * c as i32)), byte)
    }

    /// The table's value of lane 0's code, in every lane.
    #[inline(always)]
    unsafe fn flat(codes: __m512i, table: &[f32; 256]) -> __m512 {
        _mm512_set1_ps(table[_mm_cvtsi128_si32(_mm512_castsi512_si128(codes)) as usize & 0xff])
    }

    /// 16 lanes whose taps all lie in the rows `r0..r0 + 4` of the stacked storage.
    struct Window {
        r: __m512i,
        c: __m512i,
        r0: i32,
        a: __m512,
        b: __m512,
    }

    impl Window {
        /// Each lane's window positions of its four taps, for a window `w` texels wide at column
        /// `c0` (positions `row * w + column`).
        #[inline(always)]
        unsafe fn positions(&self, w: i32, c0: i32) -> [__m512i; 4] {
            debug_assert!(w == 4 || w == 8);
            let rows = _mm512_sub_epi32(self.r, _mm512_set1_epi32(self.r0));
            let p00 = _mm512_add_epi32(
                _mm512_sllv_epi32(rows, _mm512_set1_epi32(w.trailing_zeros() as i32)),
                _mm512_sub_epi32(self.c, _mm512_set1_epi32(c0)),
            );
            let p01 = _mm512_add_epi32(p00, _mm512_set1_epi32(w));
            let one = _mm512_set1_epi32(1);
            [p00, _mm512_add_epi32(p00, one), p01, _mm512_add_epi32(p01, one)]
        }

        /// The `w` x 4 window at column `c0` (`w` 4: one vector of 16 texels; 8: two, rows 0-1 and
        /// 2-3), each channel filtered into lanes `k..k + 16` of `out`.
        ///
        /// # Safety
        /// AVX-512F; rows `r0..r0 + 4` and columns `c0..c0 + w` lie in the storage at `base`.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn read(
            &self,
            base: *const i32,
            size: usize,
            w: usize,
            c0: i32,
            tables: &[&[f32; 256]; 4],
            out: &mut ColorLanes,
            k: usize,
        ) {
            debug_assert!(self.r0 >= 0 && self.r0 as usize + 4 <= 6 * size && c0 >= 0 && c0 as usize + w <= size);
            let origin = base.add(self.r0 as usize * size + c0 as usize);
            let p = self.positions(w as i32, c0);
            if w == 4 {
                let row = |i: usize| _mm_loadu_si128(origin.add(i * size).cast());
                let win = _mm512_inserti32x4::<1>(_mm512_castsi128_si512(row(0)), row(1));
                let win = _mm512_inserti32x4::<3>(_mm512_inserti32x4::<2>(win, row(2)), row(3));
                self.filter(&[win], p, tables, out, k);
            } else {
                let row = |i: usize| _mm256_loadu_si256(origin.add(i * size).cast());
                let low = _mm512_inserti64x4::<1>(_mm512_castsi256_si512(row(0)), row(1));
                let high = _mm512_inserti64x4::<1>(_mm512_castsi256_si512(row(2)), row(3));
                self.filter(&[low, high], p, tables, out, k);
            }
        }

        /// Each channel of the window's texels (one vector, or two for 8 x 4: positions 16-31 in
        /// the second) filtered at the lanes' tap positions `p`, into lanes `k..k + 16` of `out`.
        #[inline(always)]
        unsafe fn filter(
            &self,
            win: &[__m512i],
            p: [__m512i; 4],
            tables: &[&[f32; 256]; 4],
            out: &mut ColorLanes,
            k: usize,
        ) {
            let byte = _mm512_set1_epi32(0xff);
            for (c, table) in tables.iter().enumerate() {
                // The last vector twice for a 4 x 4 window: the same test, no second gather.
                let codes = [channel(win[0], c, byte), channel(win[win.len() - 1], c, byte)];
                let first = _mm512_permutexvar_epi32(_mm512_setzero_si512(), codes[0]);
                let differ = _mm512_cmpneq_epi32_mask(codes[0], first) | _mm512_cmpneq_epi32_mask(codes[1], first);
                let value = if differ == 0 {
                    // One code in the whole window: every tap's (see eight_avx512).
                    flat(codes[0], table)
                } else {
                    let low = _mm512_i32gather_ps::<4>(codes[0], table.as_ptr());
                    let v = if win.len() == 1 {
                        p.map(|p| _mm512_permutexvar_ps(p, low))
                    } else {
                        let high = _mm512_i32gather_ps::<4>(codes[1], table.as_ptr());
                        p.map(|p| _mm512_permutex2var_ps(low, p, high))
                    };
                    filter!(_mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, v, self.a, self.b)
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
