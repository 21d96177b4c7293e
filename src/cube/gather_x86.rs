//! `gather`'s AVX2 and AVX-512 kernels: gathers, texel windows and the decoded segments
//! (docs/DESIGN.md §7); `gather`'s plain loops are their reference.

use std::arch::x86_64::*;

use super::{ColorLanes, Decoded, Taps};

/// The filter of one channel from its four taps' values, `lerp`'s operations in its order.
macro_rules! filter {
    ($add:ident, $sub:ident, $mul:ident, $t:expr, $a:expr, $b:expr) => {{
        let [t00, t10, t01, t11] = $t;
        let top = $add(t00, $mul($sub(t10, t00), $a));
        let bottom = $add(t01, $mul($sub(t11, t01), $a));
        $add(top, $mul($sub(bottom, top), $b))
    }};
}

#[path = "gather_rows.rs"]
mod rows;
use rows::{Keeper, Scratch};

/// # Safety
/// The CPU has AVX-512F; every `first[k] + {0, 1, size, size + 1}` indexes `texels`, and
/// `row[k] * size + col[k] == first[k]` for every lane `inside`; `n` is a multiple of 16 and at
/// most `MAX_LANES`; `decoded` holds under `id` only values decoded from these texels by these
/// tables.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn eight_avx512(
    texels: &[[u8; 4]],
    size: usize,
    taps: &Taps,
    n: usize,
    tables: &[&[f32; 256]; 4],
    (decoded, id): (&mut Decoded, u64),
    out: &mut ColorLanes,
) {
    let base = texels.as_ptr().cast::<i32>();
    let decoded: *mut Decoded = decoded;
    let (mut scratch, mut keeper) = (Scratch::uninit(), Keeper::new());
    let (one, row, byte) = (_mm512_set1_epi32(1), _mm512_set1_epi32(size as i32), _mm512_set1_epi32(0xff));
    // The storage as one image of six faces stacked: 6 * size rows of `size` texels.
    let rows = 6 * size as i32;
    for k in (0..n).step_by(16) {
        // SAFETY (loads, gathers, stores): k + 16 <= n <= MAX_LANES, indices as the contract says.
        let (a, b) = (_mm512_loadu_ps(taps.a.as_ptr().add(k)), _mm512_loadu_ps(taps.b.as_ptr().add(k)));
        let inside = _mm512_cvtepu8_epi32(_mm_loadu_si128(taps.inside.as_ptr().add(k).cast()));
        let inside = _mm512_test_epi32_mask(inside, inside);
        let (r, c) =
            (_mm512_loadu_si512(taps.row.as_ptr().add(k).cast()), _mm512_loadu_si512(taps.col.as_ptr().add(k).cast()));
        if inside != 0 && size >= 16 {
            // As in eight_avx2, with a window of 3 rows of 16 texels for 8 x 2 pixels.
            let (rows_held, held) = match keeper.window.as_ref() {
                Some(w) => w.holds16(r, c, inside),
                None => (false, false),
            };
            if !held {
                let rows = if rows_held {
                    None
                } else {
                    Some((_mm512_mask_reduce_min_epi32(inside, r), _mm512_mask_reduce_max_epi32(inside, r)))
                };
                let cols = (_mm512_mask_reduce_min_epi32(inside, c), _mm512_mask_reduce_max_epi32(inside, c));
                keeper.place((base, size, 16), rows, cols, tables, (decoded, id), &mut scratch);
            }
            if let Some(w) = keeper.window.as_ref() {
                w.filter16(r, c, a, b, out, k);
                continue;
            }
        }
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
    (decoded, id): (&mut Decoded, u64),
    out: &mut ColorLanes,
) {
    let base = texels.as_ptr().cast::<i32>();
    let decoded: *mut Decoded = decoded;
    let (one, row, byte) = (_mm256_set1_epi32(1), _mm256_set1_epi32(size as i32), _mm256_set1_epi32(0xff));
    let mut scratch = Scratch::uninit();
    // The last window placed, kept while the next lanes' taps lie in it: under magnification
    // neighbouring quads read the same few texels, so a window is found once for several
    // groups of 8 lanes.
    let mut keeper = Keeper::new();
    for k in (0..n).step_by(8) {
        // SAFETY (loads, gathers, stores): k + 8 <= n <= MAX_LANES, indices as the contract says.
        let (a, b) = (_mm256_loadu_ps(taps.a.as_ptr().add(k)), _mm256_loadu_ps(taps.b.as_ptr().add(k)));
        let inside = _mm256_cvtepu8_epi32(_mm_loadl_epi64(taps.inside.as_ptr().add(k).cast()));
        let inside = _mm256_cmpgt_epi32(inside, _mm256_setzero_si256());
        if _mm256_movemask_epi8(inside) != 0 && size >= 8 {
            // Under magnification the 8 lanes (4 x 2 pixels) read a few texels, and the next
            // lanes mostly the same ones: a window of 3 rows of 8 texels (`rows::Rows`), kept
            // while the lanes' first taps lie in its rows r0..=r0 + 1 and columns c0..=c0 + 6;
            // each lane's taps are permutes of its rows. That replaces four gathers of texels
            // and a gather of values per tap and channel (each about 10 cycles on Zen 3). Lanes
            // not inside are left out of the window's bounds; the caller replaces their values.
            let (r, c) = (
                _mm256_loadu_si256(taps.row.as_ptr().add(k).cast()),
                _mm256_loadu_si256(taps.col.as_ptr().add(k).cast()),
            );
            // Most groups' taps lie in the window kept: tested lane-wise, with no reductions.
            let (rows_held, held) = match keeper.window.as_ref() {
                Some(w) => w.holds8(r, c, inside),
                None => (false, false),
            };
            if !held {
                let rows = if rows_held { None } else { Some(span(r, inside)) };
                keeper.place((base, size, 8), rows, span(c, inside), tables, (decoded, id), &mut scratch);
            }
            if let Some(w) = keeper.window.as_ref() {
                w.filter8(r, c, a, b, out, k);
                continue;
            }
        }
        let i00 = _mm256_loadu_si256(taps.first.as_ptr().add(k).cast());
        let i01 = _mm256_add_epi32(i00, row);
        let idx = [i00, _mm256_add_epi32(i00, one), i01, _mm256_add_epi32(i01, one)];
        let t = idx.map(|i| _mm256_i32gather_epi32::<4>(base, i));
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

/// The least and greatest of the lanes of `x` where `mask` is set (at least one).
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn span(x: __m256i, mask: __m256i) -> (i32, i32) {
    let low = _mm256_blendv_epi8(_mm256_set1_epi32(i32::MAX), x, mask);
    let high = _mm256_blendv_epi8(_mm256_set1_epi32(i32::MIN), x, mask);
    // Halves, then pairs, then neighbours: lane 0 ends with the minimum (maximum) of all.
    let (low, high) = (
        _mm256_min_epi32(low, _mm256_permute2x128_si256::<1>(low, low)),
        _mm256_max_epi32(high, _mm256_permute2x128_si256::<1>(high, high)),
    );
    let (low, high) = (
        _mm256_min_epi32(low, _mm256_shuffle_epi32::<0b0100_1110>(low)),
        _mm256_max_epi32(high, _mm256_shuffle_epi32::<0b0100_1110>(high)),
    );
    let (low, high) = (
        _mm256_min_epi32(low, _mm256_shuffle_epi32::<0b1011_0001>(low)),
        _mm256_max_epi32(high, _mm256_shuffle_epi32::<0b1011_0001>(high)),
    );
    (_mm256_cvtsi256_si32(low), _mm256_cvtsi256_si32(high))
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
