//! The AVX2 and AVX-512 kernels' kept windows: three rows of 8 or 16 texels, decoded, taken from
//! each thread's decoded segments (`gather::Decoded`) and kept while the next lanes' taps lie in
//! them (docs/DESIGN.md §7). A window only chooses which decoded values a lane reads: the values
//! are the decode tables', whichever window holds them.

use std::arch::x86_64::*;

use super::super::{ColorLanes, Decoded, SEG, SLOTS, SPAN};

/// The values of segment `seg` of row `r` of the stacked storage in `decoded`, for windows of `w`
/// texels, decoded into it first where another is there: each channel's values of the segment's
/// texels and the next `w` where the row has them (`slot_len`; `SPAN` apart), so that every window
/// starting in the segment lies in the slot. Tagged with `w` too: an AVX2 window of 8 decodes 8
/// texels fewer a slot.
///
/// Raw pointers throughout: the windows keep pointers into `decoded` while other segments are
/// found, and a slot is rewritten only for a row 64 rows away, which no window holding it spans.
///
/// # Safety
/// AVX2; row `r` lies in the storage at `base`, and segment `seg` of it holds 8 texels or more;
/// `decoded` points to a live [`Decoded`] holding under `id` only values decoded from these
/// texels by these tables, which nothing else uses meanwhile.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn segment(
    base: *const i32,
    size: usize,
    r: usize,
    (seg, w): (usize, usize),
    tables: &[&[f32; 256]; 4],
    decoded: *mut Decoded,
    id: u64,
) -> *const f32 {
    let slot = (r % 64) * 4 + seg % 4;
    debug_assert!(slot < SLOTS && r < 6 * size && seg < 256 && (w == 8 || w == 16));
    let tag = (id, (r as u32) << 9 | (seg as u32) << 1 | u32::from(w == 16));
    let held = std::ptr::addr_of_mut!((*decoded).values).cast::<[[f32; SPAN]; 4]>().add(slot).cast::<f32>();
    let tags = std::ptr::addr_of_mut!((*decoded).tags).cast::<(u64, u32)>().add(slot);
    if *tags != tag {
        // The slot's texels, 8 at a time (the last 8 overlapping the one before where they are
        // not a multiple of 8: the same values twice).
        let len = slot_len(size, seg, w);
        decode_row(base.add(r * size + seg * SEG), len, tables, held);
        *tags = tag;
    }
    held
}

/// `len` (8 or more) texels from `row` decoded into `values`, each channel's `len` values at
/// `c * SPAN`.
///
/// # Safety
/// AVX2; `row..row + len` lies in the storage; `values` has room for 4 * `SPAN` values.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn decode_row(row: *const i32, len: usize, tables: &[&[f32; 256]; 4], values: *mut f32) {
    let byte = _mm256_set1_epi32(0xff);
    for j in (0..len).step_by(8) {
        let j = j.min(len - 8);
        debug_assert!(j + 8 <= len && len <= SPAN);
        let t = _mm256_loadu_si256(row.add(j).cast());
        for (c, table) in tables.iter().enumerate() {
            let code = _mm256_and_si256(_mm256_srl_epi32(t, _mm_cvtsi32_si128(8 * c as i32)), byte);
            _mm256_storeu_ps(values.add(c * SPAN + j), _mm256_i32gather_ps::<4>(table.as_ptr(), code));
        }
    }
}

/// Texels of segment `seg`'s slot for windows of `w`: the segment's and the next `w`, within the
/// row.
#[inline(always)]
fn slot_len(size: usize, seg: usize, w: usize) -> usize {
    (SEG + w).min(size - seg * SEG)
}

/// The column of a window of `w` texels at `c0` moved inside the slot of column `cmin`'s
/// segment, and that segment, when the slot has `w` texels or more (the caller checks that the
/// window holds the lanes' taps).
#[inline(always)]
fn in_segment(size: usize, w: i32, c0: i32, cmin: i32) -> Option<(i32, usize)> {
    let seg = cmin as usize / SEG;
    let (start, len) = ((seg * SEG) as i32, slot_len(size, seg, w as usize) as i32);
    (len >= w).then(|| (c0.clamp(start, start + len - w), seg))
}

/// A window of three rows of `w` (8 or 16) texels of the stacked storage from row `r0`, column
/// `c0`, decoded: each row's values are a slot's (each channel's `SPAN` values in turn), in
/// [`Decoded`] or in the kernel's scratch rows, whose columns `start..end` it holds; the window
/// is its `w` values from `c0`. Left in memory: the filter's permutes load them, where 12
/// vectors held in registers spilled.
pub(super) struct Rows {
    r0: i32,
    c0: i32,
    /// The rows' values, each at its column `start`.
    row: [*const f32; 3],
    start: i32,
    end: i32,
}

/// Scratch rows for windows not in a decoded slot, laid out as slots.
pub(super) type Scratch = std::mem::MaybeUninit<[[[f32; SPAN]; 4]; 3]>;

/// A kernel's window between groups of lanes, and which way the lanes move through the face.
pub(super) struct Keeper {
    pub(super) window: Option<Rows>,
    back: [bool; 2],
    last: [i32; 2],
}

impl Keeper {
    pub(super) const fn new() -> Self {
        Self { window: None, back: [false; 2], last: [i32::MIN; 2] }
    }

    /// A window of `w` texels for lanes that left the last one: their first taps' columns span
    /// `cmin..=cmax` and their rows `rows` (`None` where the window's rows `r0..=r0 + 1` still
    /// hold them). Slid along the window's rows where only the columns left it, else found in
    /// the decoded segments, else decoded into `scratch`; `None` where no window holds them.
    ///
    /// # Safety
    /// AVX2; `size >= w`; the lanes' taps lie in the storage at `base` (6 * `size` rows of `size`
    /// texels); `decoded` as in [`segment`]; the window is dropped before `scratch` is written
    /// again.
    // Not `target_feature`: so that it inlines into each kernel, which has AVX2.
    #[inline(always)]
    pub(super) unsafe fn place(
        &mut self,
        (base, size, w): (*const i32, usize, i32),
        rows: Option<(i32, i32)>,
        (cmin, cmax): (i32, i32),
        tables: &[&[f32; 256]; 4],
        (decoded, id): (*mut Decoded, u64),
        scratch: &mut Scratch,
    ) {
        let held = self.window.as_ref().map(|w| (w.r0, w.r0 + 1));
        let (rmin, rmax) = rows.or(held).unwrap_or((0, 0));
        // Which way the lanes move through the face, from where they were at the last window
        // placed (a face's rows and columns may run against the screen's); kept while they
        // stand.
        let at = [rmin + rmax, cmin + cmax];
        let moved = usize::from(rows.is_none());
        for ((back, now), then) in self.back.iter_mut().zip(at).zip(self.last).skip(moved) {
            *back = if now == then { *back } else { now < then };
        }
        if rows.is_some() {
            self.last[0] = at[0];
        }
        self.last[1] = at[1];
        // Placed with room on the side the lanes move to: first taps in columns c0..=c0 + w - 2.
        let c0 = (if self.back[1] { cmax - (w - 2) } else { cmin }).clamp(0, size as i32 - w);
        let cols_fit = |c0: i32| cmin >= c0 && cmax - c0 <= w - 2;
        if let (None, Some(window)) = (rows, self.window.as_mut()) {
            // The lanes left the window sideways only: slid along its rows, no lookups.
            let slid = c0.clamp(window.start, window.end - w);
            if cols_fit(slid) {
                window.c0 = slid;
                return;
            }
        }
        let rows_total = 6 * size as i32;
        let r0 = (if self.back[0] { rmax - 1 } else { rmin }).clamp(0, rows_total - 3);
        let fits = rmin >= r0 && rmax - r0 <= 1;
        self.window = match in_segment(size, w, c0, cmin) {
            Some((c0, seg)) if fits && cols_fit(c0) => {
                let (start, end) = ((seg * SEG) as i32, (seg * SEG + slot_len(size, seg, w as usize)) as i32);
                debug_assert!(r0 >= 0 && r0 + 3 <= rows_total && start <= c0 && c0 + w <= end);
                let r = r0 as usize;
                let row = [
                    segment(base, size, r, (seg, w as usize), tables, decoded, id),
                    segment(base, size, r + 1, (seg, w as usize), tables, decoded, id),
                    segment(base, size, r + 2, (seg, w as usize), tables, decoded, id),
                ];
                Some(Rows { r0, c0, row, start, end })
            }
            _ if fits && cols_fit(c0) => {
                debug_assert!(r0 >= 0 && r0 + 3 <= rows_total && c0 >= 0 && c0 + w <= size as i32);
                let values = scratch.as_mut_ptr().cast::<f32>();
                let origin = base.add(r0 as usize * size + c0 as usize);
                for i in 0..3 {
                    decode_row(origin.add(i * size), w as usize, tables, values.add(4 * i * SPAN));
                }
                let row = [values.cast_const(), values.add(4 * SPAN).cast_const(), values.add(8 * SPAN).cast_const()];
                Some(Rows { r0, c0, row, start: c0, end: c0 + w })
            }
            _ => None,
        };
    }
}

/// Lane `col`'s values of a row of 8 or 16, for a lane in the window's rows `lower` or not: both
/// rows permuted, the right one blended in.
macro_rules! picks {
    ($perm:expr, $blend:expr, $rows:expr, $col:expr, $next:expr) => {{
        let [row0, row1, row2] = $rows;
        let pick = |top, bottom, at| $blend($perm(top, at), $perm(bottom, at));
        [pick(row0, row1, $col), pick(row0, row1, $next), pick(row1, row2, $col), pick(row1, row2, $next)]
    }};
}

impl Rows {
    /// Whether every lane of `inside` has its first tap at rows `r0..=r0 + 1`, and whether also
    /// at columns `c0..=c0 + 6` (so all four taps in the window of 8): `0 <= r - r0 <= 1` and
    /// `0 <= c - c0 <= 6` as unsigned comparisons.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn holds8(&self, r: __m256i, c: __m256i, inside: __m256i) -> (bool, bool) {
        let dr = _mm256_sub_epi32(r, _mm256_set1_epi32(self.r0));
        let dc = _mm256_sub_epi32(c, _mm256_set1_epi32(self.c0));
        let rows = _mm256_cmpeq_epi32(_mm256_min_epu32(dr, _mm256_set1_epi32(1)), dr);
        let cols = _mm256_cmpeq_epi32(_mm256_min_epu32(dc, _mm256_set1_epi32(6)), dc);
        let rows_held = _mm256_testc_si256(rows, inside) != 0;
        (rows_held, rows_held && _mm256_testc_si256(cols, inside) != 0)
    }

    /// [`holds8`](Self::holds8) for 16 lanes and a window of 16 (columns `c0..=c0 + 14`).
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn holds16(&self, r: __m512i, c: __m512i, inside: u16) -> (bool, bool) {
        let dr = _mm512_sub_epi32(r, _mm512_set1_epi32(self.r0));
        let dc = _mm512_sub_epi32(c, _mm512_set1_epi32(self.c0));
        let rows = _mm512_cmple_epu32_mask(dr, _mm512_set1_epi32(1));
        let cols = _mm512_cmple_epu32_mask(dc, _mm512_set1_epi32(14));
        let rows_held = rows & inside == inside;
        (rows_held, rows_held && cols & inside == inside)
    }

    /// Each channel of a window of 8 filtered at the taps of lanes with first taps at rows `r`,
    /// columns `c` (every inside lane's taps in the window), into lanes `k..k + 8` of `out`.
    ///
    /// # Safety
    /// AVX2; the rows' values are live.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn filter8(&self, r: __m256i, c: __m256i, a: __m256, b: __m256, out: &mut ColorLanes, k: usize) {
        // A lane's first tap is in the window's row 0 or 1 (its second row's taps in 1 or 2).
        // Permutes read a column's low 3 bits.
        let col = _mm256_sub_epi32(c, _mm256_set1_epi32(self.c0));
        let next = _mm256_add_epi32(col, _mm256_set1_epi32(1));
        let lower = _mm256_castsi256_ps(_mm256_cmpeq_epi32(r, _mm256_set1_epi32(self.r0 + 1)));
        let at = (self.c0 - self.start) as usize;
        for (ch, out) in out.iter_mut().enumerate() {
            let rows = self.row.map(|p| _mm256_loadu_ps(p.add(ch * SPAN + at)));
            let v = picks!(
                |row, at| _mm256_permutevar8x32_ps(row, at),
                |top, bottom| _mm256_blendv_ps(top, bottom, lower),
                rows,
                col,
                next
            );
            let value = filter!(_mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps, v, a, b);
            _mm256_storeu_ps(out.as_mut_ptr().add(k), value);
        }
    }

    /// [`filter8`](Self::filter8) for 16 lanes and a window of 16.
    ///
    /// # Safety
    /// AVX-512F; the rows' values are live.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn filter16(&self, r: __m512i, c: __m512i, a: __m512, b: __m512, out: &mut ColorLanes, k: usize) {
        let col = _mm512_sub_epi32(c, _mm512_set1_epi32(self.c0));
        let next = _mm512_add_epi32(col, _mm512_set1_epi32(1));
        let lower = _mm512_cmpeq_epi32_mask(r, _mm512_set1_epi32(self.r0 + 1));
        let at = (self.c0 - self.start) as usize;
        for (ch, out) in out.iter_mut().enumerate() {
            let rows = self.row.map(|p| _mm512_loadu_ps(p.add(ch * SPAN + at)));
            let v = picks!(
                |row, at| _mm512_permutexvar_ps(at, row),
                |top, bottom| _mm512_mask_blend_ps(lower, top, bottom),
                rows,
                col,
                next
            );
            let value = filter!(_mm512_add_ps, _mm512_sub_ps, _mm512_mul_ps, v, a, b);
            _mm512_storeu_ps(out.as_mut_ptr().add(k), value);
        }
    }
}
