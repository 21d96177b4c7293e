//! `textureSample` and `textureSampleBias` of a cube view over a whole run of lanes at once
//! (docs/DESIGN.md §13.7): the faces, face coordinates and levels of detail of every lane in lane
//! loops the compiler vectorises (compiled for each SIMD level, `crate::simd::dispatch`), then each
//! lane's levels filtered as `sample_quad` filters them. Every lane does `sample_quad`'s IEEE
//! operations in its order (selects in place of branches), so the values are its values to the bit;
//! a test holds them equal over random cubes, samplers and quads.

use std::cell::RefCell;

use super::sample::{lerp, oracle_sampler, FaceCoord, Taps};
use super::BoundView;
use crate::backend::shader::{SamplerState, ViewDimension};
use crate::cube::{cube_lod_scale, select_face_lane, CubeFace};
use crate::math::{filter_weight, floor_lane};
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::simd::Level;
use crate::texture::{log2_lane, FilterMode, MipmapFilterMode, Sampler};

/// The most lanes one call takes (the interpreter's run).
const MAX: usize = 128;

/// Each lane's face, face coordinates and level of detail, then its levels (as
/// `Sampler::select` picks them) and the bilinear footprint on each.
struct Lanes {
    /// The coordinates, their fine derivatives along x and y, and the bias.
    x: [[f32; MAX]; 3],
    d: [[[f32; MAX]; 3]; 2],
    extra: [f32; MAX],
    face: [u32; MAX],
    s: [f32; MAX],
    t: [f32; MAX],
    lambda: [f32; MAX],
    minified: [bool; MAX],
    level: [[u32; MAX]; 2],
    frac: [f32; MAX],
    /// Per level: the weights, the first tap's index in the face plane, and whether all four taps
    /// lie on the face.
    a: [[f32; MAX]; 2],
    b: [[f32; MAX]; 2],
    first: [[u32; MAX]; 2],
    interior: [[bool; MAX]; 2],
    /// Whether the lane is linear, reads one level (or blends with weight 0) and has all four taps
    /// of its first level on its face: `x86::quad`'s fast path.
    plain: [bool; MAX],
}

impl Lanes {
    const fn new() -> Self {
        Self {
            x: [[0.0; MAX]; 3],
            d: [[[0.0; MAX]; 3]; 2],
            extra: [0.0; MAX],
            face: [0; MAX],
            s: [0.0; MAX],
            t: [0.0; MAX],
            lambda: [0.0; MAX],
            minified: [false; MAX],
            level: [[0; MAX]; 2],
            frac: [0.0; MAX],
            a: [[0.0; MAX]; 2],
            b: [[0.0; MAX]; 2],
            first: [[0; MAX]; 2],
            interior: [[false; MAX]; 2],
            plain: [false; MAX],
        }
    }
}

/// Levels a view can have (a 2^15 face has 16).
const MAX_LEVELS: usize = 16;

/// Samples lanes `0..n` of `coords` (f32 bits per component) into `out[c][..n]`; lanes of quads with
/// no `active` lane get zeros. `bias` is `textureSampleBias`'s per lane. Returns false, writing
/// nothing, where the view is not a cube or `n` is not whole quads: the caller samples quad by quad.
pub(super) fn sample(
    view: &BoundView<'_>,
    sampler: &SamplerState,
    coords: [&[u32]; 3],
    bias: Option<&[u32]>,
    active: u128,
    n: usize,
    out: &mut [&mut [u32]; 4],
) -> bool {
    let levels = view.view.mip_count as usize;
    if view.view.dimension != ViewDimension::Cube
        || !n.is_multiple_of(4)
        || n > MAX
        || levels > MAX_LEVELS
        || coords.iter().any(|c| c.len() < n)
        || bias.is_some_and(|b| b.len() < n)
        || out.iter().any(|o| o.len() < n)
    {
        return false;
    }
    let mut sizes = [0u32; MAX_LEVELS];
    for (k, size) in sizes.iter_mut().enumerate().take(levels) {
        *size = view.extent(k as u32)[0];
    }
    let oracle = oracle_sampler(sampler, view.unfilterable(false));
    // Each thread's scratch, kept: a call clears none of its 12 KiB (every lane below `n` is
    // written before it is read).
    thread_local! {
        static LANES: RefCell<Lanes> = const { RefCell::new(Lanes::new()) };
    }
    LANES.with_borrow_mut(|lanes| filter(view, sampler, &oracle, &sizes, levels, coords, bias, active, n, out, lanes));
    true
}

/// The lanes' levels filtered into `out` (see [`sample`]), after the lane loops.
#[allow(clippy::too_many_arguments)]
fn filter<'v>(
    view: &'v BoundView<'_>,
    sampler: &SamplerState,
    oracle: &Sampler,
    sizes: &[u32; MAX_LEVELS],
    levels: usize,
    coords: [&[u32]; 3],
    bias: Option<&[u32]>,
    active: u128,
    n: usize,
    out: &mut [&mut [u32]; 4],
    lanes: &mut Lanes,
) {
    crate::simd::dispatch!({
        setup(coords, bias, n, sizes[0] as f32, lanes);
        footprints(oracle, levels, sizes, n, lanes);
    });
    let taps = Taps::new(view, sampler);
    let mut planes: Planes<'v> = [[None; 6]; MAX_LEVELS];
    #[cfg(target_arch = "x86_64")]
    let avx2 = matches!(crate::simd::level(), Level::Avx2 | Level::Avx512);
    let mut q = 0;
    while q < n {
        if active >> q & 0xf == 0 {
            out.iter_mut().for_each(|o| o[q..q + 4].fill(0));
            q += 4;
            continue;
        }
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            let mut slow = |l: usize, planes: &mut Planes<'v>| lane(l, lanes, oracle, &taps, view, sizes, planes);
            // SAFETY: the CPU has AVX2 (its level is at least that); q + 4 <= n lanes.
            unsafe { x86::quad(lanes, oracle, q, sizes, view, &mut planes, &mut slow, out) };
            q += 4;
            continue;
        }
        for l in q..q + 4 {
            let v = lane(l, lanes, oracle, &taps, view, sizes, &mut planes);
            for (o, v) in out.iter_mut().zip(v) {
                o[l] = v.to_bits();
            }
        }
        q += 4;
    }
}

/// Each level's face planes, looked up as lanes first need them.
type Planes<'v> = [[Option<&'v [[u32; 4]]>; 6]; MAX_LEVELS];

/// Lane `l`'s levels filtered and blended, as `sample_quad` does: interior linear footprints
/// straight from the face plane, the rest through `Taps`.
fn lane<'v>(
    l: usize,
    lanes: &Lanes,
    oracle: &Sampler,
    taps: &Taps<'_, '_>,
    view: &'v BoundView<'_>,
    sizes: &[u32; MAX_LEVELS],
    planes: &mut Planes<'v>,
) -> [f32; 4] {
    let face = CubeFace::ALL[lanes.face[l] as usize % 6];
    let fst: FaceCoord = (face, lanes.s[l], lanes.t[l]);
    let filter = oracle.filter(lanes.minified[l]);
    let mut at = |k: usize| {
        let level = lanes.level[k][l];
        if filter != FilterMode::Linear || !lanes.interior[k][l] {
            return taps.cube_level(level, 0, fst, filter);
        }
        // `cube_footprint`'s taps where all four lie on the face, with its weights.
        let f = face.index();
        let plane = *planes[level as usize % MAX_LEVELS][f].get_or_insert_with(|| view.plane(level, f as u32));
        let (i, w) = (lanes.first[k][l] as usize, sizes[level as usize % MAX_LEVELS] as usize);
        let texel = |i: usize| plane.get(i).copied().unwrap_or([0; 4]).map(f32::from_bits);
        let (a, b) = (lanes.a[k][l], lanes.b[k][l]);
        lerp(lerp(texel(i), texel(i + 1), a), lerp(texel(i + w), texel(i + w + 1), a), b)
    };
    let a = at(0);
    let frac = lanes.frac[l];
    if lanes.level[1][l] == lanes.level[0][l] || frac == 0.0 {
        a
    } else {
        lerp(a, at(1), frac)
    }
}

/// Every lane's levels and filter (`Sampler::select_lane`) and, on each level, the bilinear
/// footprint of `cube_footprint`: `u = s n - 0.5`, taps at `floor(u)` and the next, weight
/// `u - floor(u)`, the first tap clamped to `-1..n` (a NaN's to 0, as `as i64` makes it).
#[inline(always)]
fn footprints(oracle: &Sampler, levels: usize, sizes: &[u32; MAX_LEVELS], n: usize, lanes: &mut Lanes) {
    let q = (levels.max(1) - 1) as f32;
    let n = n.min(MAX);
    let oracle = *oracle;
    // One loop per mip filter, so that neither tests it per lane.
    let Lanes { lambda, minified, frac, level, .. } = &mut *lanes;
    // One loop per mip filter, so that neither tests it per lane.
    match oracle.mipmap_filter {
        MipmapFilterMode::Nearest => {
            let o = Sampler { mipmap_filter: MipmapFilterMode::Nearest, ..oracle };
            select(&o, q, lambda, minified, frac, level, n);
        }
        MipmapFilterMode::Linear => {
            let o = Sampler { mipmap_filter: MipmapFilterMode::Linear, ..oracle };
            select(&o, q, lambda, minified, frac, level, n);
        }
    }
    let Lanes { s, t, level, a, b, first, interior, .. } = &mut *lanes;
    taps(sizes, s, t, level, a, b, first, interior, n);
    let Lanes { minified, interior, level, frac, plain: out, .. } = lanes;
    plain(oracle, minified, &interior[0], level, frac, out, n);
}

/// `footprints`' last lane loop: which lanes are plain (see [`Lanes::plain`]), as `lane` would
/// take them: `oracle.filter(minified) == Linear`, interior, and no second level to blend.
#[inline(always)]
fn plain(
    oracle: Sampler,
    minified: &[bool; MAX],
    interior: &[bool; MAX],
    level: &[[u32; MAX]; 2],
    frac: &[f32; MAX],
    out: &mut [bool; MAX],
    n: usize,
) {
    let (min, mag) = (oracle.min_filter == FilterMode::Linear, oracle.mag_filter == FilterMode::Linear);
    for l in 0..n.min(MAX) {
        let linear = if minified[l] { min } else { mag };
        out[l] = linear & interior[l] & ((level[1][l] == level[0][l]) | (frac[l] == 0.0));
    }
}

/// `footprints`' first lane loop: each lane's levels (not a closure: a closure would be compiled
/// apart from its caller's SIMD level).
#[inline(always)]
fn select(
    oracle: &Sampler,
    q: f32,
    lambda: &[f32; MAX],
    minified: &mut [bool; MAX],
    frac: &mut [f32; MAX],
    level: &mut [[u32; MAX]; 2],
    n: usize,
) {
    for l in 0..n.min(MAX) {
        let (m, lo, hi, f) = oracle.select_lane(lambda[l], q);
        minified[l] = m;
        frac[l] = f;
        // Whole levels in 0..=q (`select_lane`'s promise, q < 16): exact in i32, so the
        // conversion needs none of `as`'s saturation.
        debug_assert!((0.0..=q).contains(&lo) && (0.0..=q).contains(&hi) && q < 16.0);
        // SAFETY: finite and in i32's range, as just said.
        unsafe {
            level[0][l] = lo.to_int_unchecked::<i32>() as u32;
            level[1][l] = hi.to_int_unchecked::<i32>() as u32;
        }
    }
}

/// `footprints`' lane loop over each lane's two levels, the arrays apart (see [`lod`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn taps(
    sizes: &[u32; MAX_LEVELS],
    s: &[f32; MAX],
    t: &[f32; MAX],
    level: &[[u32; MAX]; 2],
    a: &mut [[f32; MAX]; 2],
    b: &mut [[f32; MAX]; 2],
    first: &mut [[u32; MAX]; 2],
    interior: &mut [[bool; MAX]; 2],
    n: usize,
) {
    for k in 0..2 {
        for l in 0..n.min(MAX) {
            let size = sizes[level[k][l] as usize % MAX_LEVELS];
            let (nf, last) = (size as f32, size as f32 - 1.0);
            let u = s[l] * nf - 0.5;
            let v = t[l] * nf - 0.5;
            let fu = floor_lane(u);
            let fv = floor_lane(v);
            a[k][l] = filter_weight(u, fu);
            b[k][l] = filter_weight(v, fv);
            let index = |f: f32| if f.is_nan() { 0.0 } else { f.max(-1.0).min(last) };
            let (i0, j0) = (index(fu), index(fv));
            interior[k][l] = (size > 0) & (i0 >= 0.0) & (j0 >= 0.0) & (i0 + 1.0 <= last) & (j0 + 1.0 <= last);
            // Whole numbers in -1..n, each exact in f32 and i32 (n <= 2^15); the index in integers.
            // SAFETY: `index` gives no NaN and nothing outside -1..n, so each is in i32's range.
            let (i, j) =
                unsafe { (i0.max(0.0).to_int_unchecked::<i32>() as u32, j0.max(0.0).to_int_unchecked::<i32>() as u32) };
            first[k][l] = j.wrapping_mul(size).wrapping_add(i);
        }
    }
}

/// Every lane's `select_face`, `face_coords` and `cube_lod_x4` from fine derivatives, plus its bias,
/// as `sample_quad` computes them, over whole arrays (loops with no branches, so that they vectorise).
#[inline(always)]
fn setup(coords: [&[u32]; 3], bias: Option<&[u32]>, n: usize, size: f32, out: &mut Lanes) {
    let n = n.min(MAX);
    for (x, c) in out.x.iter_mut().zip(coords) {
        for (x, &c) in x[..n].iter_mut().zip(c) {
            *x = f32::from_bits(c);
        }
    }
    match bias {
        Some(b) => out.extra[..n].iter_mut().zip(b).for_each(|(e, &b)| *e = f32::from_bits(b)),
        None => out.extra[..n].fill(0.0),
    }
    let Lanes { x: v, d, extra, .. } = out;
    for q in (0..n).step_by(4) {
        for (k, c) in v.iter().enumerate() {
            let quad = [c[q], c[q + 1], c[q + 2], c[q + 3]];
            d[0][k][q..q + 4].copy_from_slice(&dpdx_fine(quad));
            d[1][k][q..q + 4].copy_from_slice(&dpdy_fine(quad));
        }
    }
    let Lanes { face, s, t, lambda, .. } = out;
    lod(v, d, extra, face, s, t, lambda, n, size);
}

/// `setup`'s lane loop: the arrays as separate arguments, so that the compiler knows they do not
/// overlap and vectorises it (references inside a tuple or struct carry no such promise).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lod(
    v: &[[f32; MAX]; 3],
    d: &[[[f32; MAX]; 3]; 2],
    extra: &[f32; MAX],
    face: &mut [u32; MAX],
    s: &mut [f32; MAX],
    t: &mut [f32; MAX],
    lambda: &mut [f32; MAX],
    n: usize,
    size: f32,
) {
    for l in 0..n.min(MAX) {
        let (x, y, z) = (v[0][l], v[1][l], v[2][l]);
        let (f, ma, sc, tc) = select_face_lane(x, y, z);
        // The face's major axis and sign, for its derivative axes below.
        let (zmaj, ymaj, neg) = (f >= 4, f == 2 || f == 3, f & 1 != 0);
        let xmaj = !zmaj && !ymaj;
        face[l] = f as u32;
        s[l] = (sc / ma) * 0.5 + 0.5;
        t[l] = (tc / ma) * 0.5 + 0.5;
        // The face's axes (`CubeFace::axes`): the major component with its sign, then s's and t's.
        let ms = if neg { -1.0 } else { 1.0 };
        // s runs against x on -Z, against z on +X; t with z on +Y only.
        let ss = if (zmaj && neg) || (xmaj && !neg) { -1.0 } else { 1.0 };
        let ts = if ymaj && !neg { 1.0 } else { -1.0 };
        // The three components loaded first, then selected: selecting among references instead
        // compiles to a blend of addresses and a scalar load per lane.
        let axes = |dv: &[[f32; MAX]; 3]| {
            let (d0, d1, d2) = (dv[0][l], dv[1][l], dv[2][l]);
            let major = if zmaj {
                d2
            } else if ymaj {
                d1
            } else {
                d0
            };
            let along_s = if xmaj { d2 } else { d0 };
            let along_t = if ymaj { d2 } else { d1 };
            [ms * major, ss * along_s, ts * along_t]
        };
        let ([a, b, c], [e, f, g]) = (axes(&d[0]), axes(&d[1]));
        let r = cube_lod_scale(ma, sc, tc, [a, b, c, e, f, g], size);
        lambda[l] = 0.5 * log2_lane(r) + extra[l];
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{BoundView, CubeFace, FilterMode, Lanes, Planes, Sampler, MAX_LEVELS};

    /// [`super::lane`] for the quad at lanes `q..q + 4`, its interior linear footprints with AVX2:
    /// a lane's two taps on a row are one 256-bit load (a texel is four f32 channels, the next
    /// texel follows it), both rows lerped along the row in one go, then across; the same
    /// multiplies and adds per channel as `lerp` (no FMA). Other lanes go through `slow`. The four
    /// lanes' RGBA are transposed into the channel planes `out` holds.
    ///
    /// # Safety
    /// AVX2; `q + 4` lanes within `lanes` and each of `out`'s planes.
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn quad<'v>(
        lanes: &Lanes,
        oracle: &Sampler,
        q: usize,
        sizes: &[u32; MAX_LEVELS],
        view: &'v BoundView<'_>,
        planes: &mut Planes<'v>,
        slow: &mut dyn FnMut(usize, &mut Planes<'v>) -> [f32; 4],
        out: &mut [&mut [u32]; 4],
    ) {
        let mut v = [_mm_setzero_ps(); 4];
        // The common quad: four linear lanes on one level of one face, all four taps of each on
        // it, none blending two levels. One plane lookup, then the footprints.
        let (face, level) = (lanes.face[q], lanes.level[0][q]);
        let plain = lanes.plain[q..q + 4] == [true; 4];
        // SAFETY (loads): AVX2; lanes q..q + 4 are within the arrays (the caller's bounds).
        let same = unsafe {
            let faces = _mm_loadu_si128(lanes.face[q..q + 4].as_ptr().cast());
            let levels = _mm_loadu_si128(lanes.level[0][q..q + 4].as_ptr().cast());
            let faces = _mm_cmpeq_epi32(faces, _mm_shuffle_epi32::<0>(faces));
            let levels = _mm_cmpeq_epi32(levels, _mm_shuffle_epi32::<0>(levels));
            _mm_movemask_epi8(_mm_and_si128(faces, levels)) == 0xffff
        };
        if plain && same {
            let (level, f) = (level as usize % MAX_LEVELS, CubeFace::ALL[face as usize % 6].index());
            let slot = &mut planes[level][f];
            let plane = match *slot {
                Some(plane) => plane,
                None => *slot.insert(view.plane(level as u32, f as u32)),
            };
            let w = sizes[level] as usize;
            // Each lane's taps inside the plane (interior says so; checked, as the loads rely on it).
            if (q..q + 4).all(|l| lanes.first[0][l] as usize + w + 1 < plane.len()) {
                for (i, v) in v.iter_mut().enumerate() {
                    let l = q + i;
                    // SAFETY: AVX2 (this function's); the taps checked just above.
                    *v = unsafe { footprint(plane, lanes.first[0][l] as usize, w, lanes.a[0][l], lanes.b[0][l]) };
                }
                // SAFETY: AVX2; the caller's bounds.
                unsafe { store_quad(v, q, out) };
                return;
            }
        }
        for (i, v) in v.iter_mut().enumerate() {
            let l = q + i;
            let linear = oracle.filter(lanes.minified[l]) == FilterMode::Linear;
            let mut at = |k: usize| {
                if !linear || !lanes.interior[k][l] {
                    return None;
                }
                let level = lanes.level[k][l] as usize % MAX_LEVELS;
                let f = CubeFace::ALL[lanes.face[l] as usize % 6].index();
                let plane = *planes[level][f].get_or_insert_with(|| view.plane(level as u32, f as u32));
                let (i, w) = (lanes.first[k][l] as usize, sizes[level] as usize);
                // Both rows' two taps inside the plane (interior says so; checked, as the loads
                // rely on it).
                (i + w + 1 < plane.len()).then(|| {
                    // SAFETY: AVX2 (this function's); the taps checked just above.
                    unsafe { footprint(plane, i, w, lanes.a[k][l], lanes.b[k][l]) }
                })
            };
            let blends = lanes.level[1][l] != lanes.level[0][l] && lanes.frac[l] != 0.0;
            let fast = at(0).and_then(|lo| {
                if !blends {
                    return Some(lo);
                }
                let frac = _mm_set1_ps(lanes.frac[l]);
                at(1).map(|hi| _mm_add_ps(lo, _mm_mul_ps(_mm_sub_ps(hi, lo), frac)))
            });
            *v = match fast {
                Some(v) => v,
                None => {
                    let s = slow(l, planes);
                    // SAFETY: four f32s.
                    unsafe { _mm_loadu_ps(s.as_ptr()) }
                }
            };
        }
        // SAFETY: AVX2; the caller's bounds.
        unsafe { store_quad(v, q, out) };
    }

    /// The four lanes' RGBA `v` transposed into rows r, g, b, a of `out` at lanes `q..q + 4`.
    ///
    /// # Safety
    /// AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store_quad(v: [__m128; 4], q: usize, out: &mut [&mut [u32]; 4]) {
        let (t0, t1) = (_mm_unpacklo_ps(v[0], v[1]), _mm_unpacklo_ps(v[2], v[3]));
        let (t2, t3) = (_mm_unpackhi_ps(v[0], v[1]), _mm_unpackhi_ps(v[2], v[3]));
        let rows = [_mm_movelh_ps(t0, t1), _mm_movehl_ps(t1, t0), _mm_movelh_ps(t2, t3), _mm_movehl_ps(t3, t2)];
        for (o, r) in out.iter_mut().zip(rows) {
            assert!(q + 4 <= o.len());
            // SAFETY: in bounds, just checked.
            unsafe { _mm_storeu_ps(o.as_mut_ptr().add(q).cast(), r) };
        }
    }

    /// One lane's bilinear footprint: taps `i`, `i + 1` and the row below (`i + w`, `i + w + 1`),
    /// weights `a` along the row and `b` across, as `cube_footprint`'s lerps take them.
    ///
    /// # Safety
    /// AVX2; `i + w + 1 < plane.len()`.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn footprint(plane: &[[u32; 4]], i: usize, w: usize, a: f32, b: f32) -> __m128 {
        let base = plane.as_ptr().cast::<f32>();
        // SAFETY: the caller's; a texel is four f32s.
        let (r0, r1) = unsafe { (_mm256_loadu_ps(base.add(4 * i)), _mm256_loadu_ps(base.add(4 * (i + w)))) };
        // [t00, t01] and [t10, t11]: both rows' lerp along the row in one go.
        let x = _mm256_permute2f128_ps::<0x20>(r0, r1);
        let y = _mm256_permute2f128_ps::<0x31>(r0, r1);
        let h = _mm256_add_ps(x, _mm256_mul_ps(_mm256_sub_ps(y, x), _mm256_set1_ps(a)));
        let (h0, h1) = (_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h));
        _mm_add_ps(h0, _mm_mul_ps(_mm_sub_ps(h1, h0), _mm_set1_ps(b)))
    }
}
