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
fn filter(
    view: &BoundView<'_>,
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
    let mut planes: [[Option<&[[u32; 4]]>; 6]; MAX_LEVELS] = [[None; 6]; MAX_LEVELS];
    let simd = crate::simd::level();
    let mut q = 0;
    while q < n {
        if active >> q & 0xf == 0 {
            out.iter_mut().for_each(|o| o[q..q + 4].fill(0));
            q += 4;
            continue;
        }
        // Two active quads whose eight lanes read one plane per level: their taps gathered.
        #[cfg(target_arch = "x86_64")]
        if q + 8 <= n && active >> (q + 4) & 0xf != 0 && matches!(simd, Level::Avx2 | Level::Avx512) {
            if let Some(group) = gather::Group::of(lanes, oracle, q, sizes, view, &mut planes) {
                // SAFETY: the CPU has AVX2 (its level is at least that); `Group::of` checked every
                // index the gathers read.
                unsafe { group.filter(lanes, q, out) };
                q += 8;
                continue;
            }
        }
        for l in q..q + 4 {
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
            let v = if lanes.level[1][l] == lanes.level[0][l] || frac == 0.0 { a } else { lerp(a, at(1), frac) };
            for (o, v) in out.iter_mut().zip(v) {
                o[l] = v.to_bits();
            }
        }
        q += 4;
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
    let Lanes { s, t, level, a, b, first, interior, .. } = lanes;
    taps(sizes, s, t, level, a, b, first, interior, n);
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
        // Whole levels in 0..=q: exact in i32.
        level[0][l] = lo as i32 as u32;
        level[1][l] = hi as i32 as u32;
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
mod gather {
    use std::arch::x86_64::*;

    use super::{BoundView, CubeFace, FilterMode, Lanes, Sampler, MAX_LEVELS};

    /// Eight lanes (two quads) that filter linearly from one face plane on their first level, and
    /// either all blend a second level, read from one plane too, or none does; every tap inside
    /// its plane.
    pub(super) struct Group<'v> {
        planes: [(&'v [[u32; 4]], i32); 2],
        second: bool,
    }

    impl<'v> Group<'v> {
        /// The group at lanes `q..q + 8`, where they qualify.
        pub(super) fn of(
            lanes: &Lanes,
            oracle: &Sampler,
            q: usize,
            sizes: &[u32; MAX_LEVELS],
            view: &'v BoundView<'_>,
            planes: &mut [[Option<&'v [[u32; 4]]>; 6]; MAX_LEVELS],
        ) -> Option<Self> {
            let r = q..q + 8;
            let face = lanes.face[q];
            let linear = |l: usize| {
                let f = oracle.filter(lanes.minified[l]);
                f == FilterMode::Linear
            };
            let blends = |l: usize| lanes.level[1][l] != lanes.level[0][l] && lanes.frac[l] != 0.0;
            let second = blends(q);
            let ks = if second { 0..2 } else { 0..1 };
            if !r.clone().all(|l| lanes.face[l] == face && linear(l) && blends(l) == second) {
                return None;
            }
            let mut out = [(&[][..], 0); 2];
            for k in ks {
                let level = lanes.level[k][q];
                if !r.clone().all(|l| lanes.level[k][l] == level && lanes.interior[k][l]) {
                    return None;
                }
                let size = sizes[level as usize % MAX_LEVELS] as usize;
                let f = CubeFace::ALL[face as usize % 6].index();
                let plane = *planes[level as usize % MAX_LEVELS][f].get_or_insert_with(|| view.plane(level, f as u32));
                // Every tap inside the plane, and every channel's offset (4 per texel) in i32.
                let last = r.clone().map(|l| lanes.first[k][l] as usize).max()? + size + 1;
                if last >= plane.len() || 4 * plane.len() > i32::MAX as usize {
                    return None;
                }
                out[k] = (plane, size as i32);
            }
            Some(Group { planes: out, second })
        }

        /// `filter`'s per-lane loop for the group's eight lanes: the same taps, weights and nested
        /// lerps (separate multiplies and adds: no FMA). A lane's two taps on a row are one 256-bit
        /// load (a texel is four f32 channels, the next texel follows it), so a lane's level is two
        /// loads, where per-channel gathers take sixteen slow ones on Zen; the eight lanes' RGBA are
        /// then transposed into the channel planes `out` holds.
        ///
        /// # Safety
        /// AVX2; the group from [`Group::of`] on these `lanes` at `q`.
        #[target_feature(enable = "avx2")]
        pub(super) unsafe fn filter(&self, lanes: &Lanes, q: usize, out: &mut [&mut [u32]; 4]) {
            let mut v = [_mm_setzero_ps(); 8];
            for (l, v) in v.iter_mut().enumerate() {
                let l = q + l;
                // SAFETY: `of` checked both rows' two taps of every lane against the plane.
                let at = |k: usize| unsafe { self.lane(k, lanes.first[k][l] as usize, lanes.a[k][l], lanes.b[k][l]) };
                *v = at(0);
                if self.second {
                    let frac = _mm_set1_ps(lanes.frac[l]);
                    *v = _mm_add_ps(*v, _mm_mul_ps(_mm_sub_ps(at(1), *v), frac));
                }
            }
            // Lanes 0-3 and 4-7, each 4 x 4 transposed: rows r, g, b, a.
            let quarter = |v: &[__m128]| {
                let (t0, t1) = (_mm_unpacklo_ps(v[0], v[1]), _mm_unpacklo_ps(v[2], v[3]));
                let (t2, t3) = (_mm_unpackhi_ps(v[0], v[1]), _mm_unpackhi_ps(v[2], v[3]));
                [_mm_movelh_ps(t0, t1), _mm_movehl_ps(t1, t0), _mm_movelh_ps(t2, t3), _mm_movehl_ps(t3, t2)]
            };
            let (lo, hi) = (quarter(&v[..4]), quarter(&v[4..]));
            for ((o, lo), hi) in out.iter_mut().zip(lo).zip(hi) {
                // SAFETY: q + 8 <= n lanes, each of `out`'s planes at least n long (`sample`).
                unsafe { _mm256_storeu_ps(o.as_mut_ptr().add(q).cast(), _mm256_set_m128(hi, lo)) };
            }
        }

        /// One lane's bilinear footprint on level `k`: taps `i`, `i + 1` and a row below, weights
        /// `a` along the row and `b` across, as `cube_footprint`'s lerps take them.
        ///
        /// # Safety
        /// AVX2; texels `i..=i + 1` and `i + w..=i + w + 1` inside the level's plane.
        #[target_feature(enable = "avx2")]
        #[inline]
        unsafe fn lane(&self, k: usize, i: usize, a: f32, b: f32) -> __m128 {
            let (plane, w) = self.planes[k];
            let base = plane.as_ptr().cast::<f32>();
            // SAFETY: the caller's; a texel is four f32s.
            let (r0, r1) =
                unsafe { (_mm256_loadu_ps(base.add(4 * i)), _mm256_loadu_ps(base.add(4 * (i + w as usize)))) };
            // [t00, t01] and [t10, t11]: both rows' lerp along the row in one go.
            let x = _mm256_permute2f128_ps::<0x20>(r0, r1);
            let y = _mm256_permute2f128_ps::<0x31>(r0, r1);
            let h = _mm256_add_ps(x, _mm256_mul_ps(_mm256_sub_ps(y, x), _mm256_set1_ps(a)));
            let (h0, h1) = (_mm256_castps256_ps128(h), _mm256_extractf128_ps::<1>(h));
            _mm_add_ps(h0, _mm_mul_ps(_mm_sub_ps(h1, h0), _mm_set1_ps(b)))
        }
    }
}
