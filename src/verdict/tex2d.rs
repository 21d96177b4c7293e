//! The interval of values a conformant 2D texture lookup may return (docs/DESIGN.md §11.5): the
//! cube lookup's closed form without faces, with the sampler's address modes (Vulkan "Wrapping
//! Operation": repeat, mirrored repeat, clamp to edge, applied to each tap's integer coordinate).

use std::sync::OnceLock;

use super::bilinear::{bilinear, cell_weights};
use super::lookup::{capped, filtered, hull, log2, point, widen_for_filter, wrap, Range4, CAPPED_FOOTPRINT, EMPTY};
use super::precision::{ulp_bits, Precision};
use crate::texture::sampler::{FilterMode, Sampler};
use crate::texture::Texture2D;

/// The range of one coordinate `s` (in [0, 1] units) known to within `e`, and the texture unit's
/// float precision on it (relative, `coordBits`); `subTexelPrecisionBits` is added per level.
fn coord_range(s: f64, e: f64, p: &Precision) -> [f64; 2] {
    let coord = ulp_bits(p.coord_bits) * s.abs().max(1.0);
    [s - e - coord, s + e + coord]
}

/// Per level of a 2D texture, the hull of all its texels (`None` where one is not finite), built on
/// first use: what a lookup past [`CAPPED_FOOTPRINT`] takes.
pub(crate) struct LevelHulls(Vec<OnceLock<Option<Range4>>>);

impl LevelHulls {
    /// Empty hulls for `tex`'s levels (none without a texture).
    pub fn new(tex: Option<&Texture2D>) -> Self {
        Self((0..tex.map_or(0, Texture2D::level_count)).map(|_| OnceLock::new()).collect())
    }

    fn level(&self, tex: &Texture2D, level: usize) -> Option<Range4> {
        *self.0[level].get_or_init(|| {
            let (_, _, texels) = tex.level_texels(level);
            let mut out = EMPTY;
            for t in texels {
                if !t.iter().all(|v| v.is_finite()) {
                    return None;
                }
                hull(&mut out, &point(*t));
            }
            Some(out)
        })
    }
}

/// The lookup's range on one level with one filter.
fn level_range(
    tex: &Texture2D,
    hulls: &LevelHulls,
    level: usize,
    st: [[f64; 2]; 2],
    filter: FilterMode,
    sampler: &Sampler,
) -> Range4 {
    let (w, h, _) = tex.level_texels(level);
    let (wi, hi) = (i64::from(w), i64::from(h));
    let fetch = |i: i64, j: i64| {
        let x = wrap(sampler.address_mode_u, i, wi);
        let y = wrap(sampler.address_mode_v, j, hi);
        point(tex.texel(level, x as u32, y as u32))
    };
    let u = [st[0][0] * f64::from(w), st[0][1] * f64::from(w)];
    let v = [st[1][0] * f64::from(h), st[1][1] * f64::from(h)];
    // A range wider than the texture reads every texel once (the wrap repeats them).
    let span = |lo: f64, hi: f64, n: i64| {
        let (a, b) = (lo.floor().clamp(-1e15, 1e15) as i64, hi.floor().clamp(-1e15, 1e15) as i64);
        if b - a >= 2 * n + 2 {
            (a, a + 2 * n + 1)
        } else {
            (a, b)
        }
    };
    let mut out = EMPTY;
    match filter {
        FilterMode::Nearest => {
            let (i0, i1) = span(u[0], u[1], wi);
            let (j0, j1) = span(v[0], v[1], hi);
            if (i1 - i0 + 1) * (j1 - j0 + 1) > CAPPED_FOOTPRINT {
                return capped(hulls.level(tex, level));
            }
            for j in j0..=j1 {
                for i in i0..=i1 {
                    hull(&mut out, &fetch(i, j));
                }
            }
        }
        FilterMode::Linear => {
            let (i0, i1) = span(u[0] - 0.5, u[1] - 0.5, wi);
            let (j0, j1) = span(v[0] - 0.5, v[1] - 0.5, hi);
            if (i1 - i0 + 1) * (j1 - j0 + 1) > CAPPED_FOOTPRINT {
                return capped(hulls.level(tex, level));
            }
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let t = [fetch(i, j), fetch(i + 1, j), fetch(i, j + 1), fetch(i + 1, j + 1)];
                    hull(&mut out, &bilinear(&t, cell_weights(u, i), cell_weights(v, j)));
                }
            }
        }
    }
    out
}

/// A 2D lookup's footprint: the coordinates with their error, and the derivative candidates.
pub(crate) struct Footprint2<'a> {
    /// (u, v) in [0, 1] units, any magnitude (address modes wrap).
    pub uv: [f64; 2],
    /// Their error per component.
    pub e: f64,
    /// Candidate d(u, v)/dx.
    pub dxs: &'a [[f64; 2]],
    /// Candidate d(u, v)/dy.
    pub dys: &'a [[f64; 2]],
}

/// The range of a lookup of `tex` (its level hulls in `hulls`) with `sampler` at `f`.
pub(crate) fn lookup_range(
    tex: &Texture2D,
    hulls: &LevelHulls,
    sampler: &Sampler,
    p: &Precision,
    f: &Footprint2,
) -> Range4 {
    let (w, h) = (f64::from(tex.width()), f64::from(tex.height()));
    let rel = ulp_bits(p.derivative_bits);
    // The scale factor's envelope, max(|m_u|, |m_v|) <= rho <= sqrt(2) (|m_u| + |m_v|) (Vulkan "Scale
    // Factor Operation", CTS's `computeLodBoundsFromDerivates`), over every candidate; derivatives
    // are known to within the coordinates' error on both ends and their float precision.
    let foot = |d: &[f64; 2]| {
        let (mu, mv) = (d[0].abs() * w, d[1].abs() * h);
        let (eu, ev) = ((2.0 * f.e) * w + mu * rel, (2.0 * f.e) * h + mv * rel);
        ((mu - eu).max(0.0).max((mv - ev).max(0.0)), std::f64::consts::SQRT_2 * (mu + eu + mv + ev))
    };
    let fold =
        |ds: &[[f64; 2]]| ds.iter().map(foot).fold((f64::INFINITY, 0.0f64), |(a, b), (l, h)| (a.min(l), b.max(h)));
    let ((x_lo, x_hi), (y_lo, y_hi)) = (fold(f.dxs), fold(f.dys));
    let lod_err = ulp_bits(p.mipmap_bits);
    let (l_lo, l_hi) = (log2(x_lo.max(y_lo)) - lod_err, log2(x_hi.max(y_hi)) + lod_err);
    let st = [coord_range(f.uv[0], f.e, p), coord_range(f.uv[1], f.e, p)];
    // Per level: the texel range of that level's size (sub-texel precision is in that level's texels).
    let st_at = |level: usize| {
        let (lw, lh, _) = tex.level_texels(level);
        let sub_u = ulp_bits(p.sub_texel_bits) / f64::from(lw);
        let sub_v = ulp_bits(p.sub_texel_bits) / f64::from(lh);
        [[st[0][0] - sub_u, st[0][1] + sub_u], [st[1][0] - sub_v, st[1][1] + sub_v]]
    };
    let mut out = filtered(sampler, [l_lo, l_hi], tex.level_count(), |d, filter| {
        level_range(tex, hulls, d, st_at(d), filter, sampler)
    });
    widen_for_filter(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::target::TextureFormat;
    use crate::texture::sampler::{AddressMode, MipmapFilterMode};

    /// A footprint that wraps around a repeating texture many times reads each texel once per
    /// wrap, so past the cap it takes the level's hull: the same range here (every texel is under
    /// it), at the cost of one pass over the level for the whole draw instead of one per lookup.
    /// Under the cap it is the cells' own, which a texel outside the footprint does not reach.
    #[test]
    fn footprints_past_the_cap_take_the_levels_hull() {
        let tex = Texture2D::try_from_fn(200, 200, TextureFormat::Rgba32Float, |x, y| {
            let v = if (x, y) == (150, 150) { 9.0 } else { ((x * 7 + y * 13) % 101) as f32 / 101.0 };
            [v, 0.5, 0.25, 1.0]
        })
        .unwrap();
        let hulls = LevelHulls::new(Some(&tex));
        let sampler = Sampler {
            address_mode_u: AddressMode::Repeat,
            address_mode_v: AddressMode::Repeat,
            ..Sampler::new(FilterMode::Linear, MipmapFilterMode::Nearest)
        };
        // 130 x 130 texels from the corner: past the cap, away from the bright texel.
        let far = level_range(&tex, &hulls, 0, [[0.0, 0.65], [0.0, 0.65]], FilterMode::Linear, &sampler);
        const { assert!(130 * 130 > CAPPED_FOOTPRINT) };
        assert_eq!(far[0].hi, 9.0, "past the cap: the level's hull");
        // 60 x 60: the cells' own range.
        let near = level_range(&tex, &hulls, 0, [[0.0, 0.3], [0.0, 0.3]], FilterMode::Linear, &sampler);
        assert!(near[0].hi < 1.0 && near[0].lo >= 0.0);
        for c in 0..4 {
            assert!(far[c].lo <= near[c].lo && far[c].hi >= near[c].hi);
        }
    }

    /// A coordinate's range: its own error each way, plus the texture unit's relative precision
    /// (`coordBits`) of its magnitude, never less than that of 1 (coordinates are normalized).
    #[test]
    fn a_coordinates_range_adds_its_error_and_the_coordinate_bits() {
        let p = Precision::VULKAN_CORE;
        let c = ulp_bits(p.coord_bits);
        assert!(c > 0.0 && c < 1e-3);
        for (s, e, scale) in [(0.3, 0.01, 1.0), (-0.5, 0.0, 1.0), (5.0, 0.02, 5.0), (-12.0, 0.5, 12.0)] {
            let [lo, hi] = coord_range(s, e, &p);
            assert_eq!((lo, hi), (s - e - c * scale, s + e + c * scale), "{s} +- {e}");
            assert!(lo < s - e && hi > s + e);
        }
    }

    /// Linear filtering reads the cells around `u - 0.5`: a footprint inside texel 4's right half
    /// and texel 5's left half (in u; likewise in v) blends texels 4 and 5 only.
    #[test]
    fn a_linear_footprint_reads_the_cells_half_a_texel_back() {
        let tex =
            Texture2D::try_from_fn(8, 8, TextureFormat::Rgba32Float, |x, y| [x as f32 / 8.0, y as f32 / 8.0, 0.5, 1.0])
                .unwrap();
        let hulls = LevelHulls::new(Some(&tex));
        let sampler = Sampler::new(FilterMode::Linear, MipmapFilterMode::Nearest);
        let st = [4.6 / 8.0, 4.9 / 8.0];
        let got = level_range(&tex, &hulls, 0, [st, st], FilterMode::Linear, &sampler);
        for (c, r) in got.iter().take(2).enumerate() {
            // u - 0.5 in [4.1, 4.4]: between texels 4 and 5, weights 0.1 to 0.4.
            assert!(r.lo >= 4.0 / 8.0 && r.hi <= 5.0 / 8.0, "channel {c}: {r:?}");
            assert!(r.lo <= 4.1 / 8.0 + 1e-6 && r.hi >= 4.4 / 8.0 - 1e-6, "channel {c}: {r:?}");
        }
    }

    /// The level of detail's envelope (Vulkan "Scale Factor Operation": `max(|m_u|, |m_v|) <= rho
    /// <= sqrt(2) (|m_u| + |m_v|)`, each `m` the derivative in texels, widened by the coordinates'
    /// error at both ends): on a chequer of 4 x 4 blocks, levels 0-2 keep the chequer and level 3
    /// averages it to grey. Derivatives of 2^3.5 texels a pixel read levels 3 and 4 only (grey);
    /// of 2^2.2, levels 2 and 3 (not grey: level 2's texels alternate); with a coordinate error
    /// of three texels each way (6 of the derivatives), 2^3.5 reaches down into level 2 again.
    #[test]
    fn the_lookups_level_of_detail_is_the_scale_factors_envelope() {
        let tex = Texture2D::try_from_fn(64, 64, TextureFormat::Rgba32Float, |x, y| {
            let v = if (x / 4 + y / 4) % 2 == 0 { 0.0 } else { 1.0 };
            [v, v, v, 1.0]
        })
        .unwrap()
        .with_mip_levels(0);
        assert_eq!(tex.level_texels(3).2[0][0], 0.5, "level 3 is grey");
        let hulls = LevelHulls::new(Some(&tex));
        let sampler = Sampler::new(FilterMode::Linear, MipmapFilterMode::Linear);
        let p = Precision::VULKAN_CORE;
        // The derivative along x in u, or along y in v, the other a sixteenth of it: each axis's
        // own terms decide the level.
        for along_u in [true, false] {
            let range = |log2_texels: f64, e: f64| {
                let (d, small) = (log2_texels.exp2() / 64.0, log2_texels.exp2() / 1024.0);
                let (dxs, dys) = if along_u { ([[d, 0.0]], [[0.0, small]]) } else { ([[small, 0.0]], [[0.0, d]]) };
                let f = Footprint2 { uv: [0.3, 0.6], e, dxs: &dxs, dys: &dys };
                lookup_range(&tex, &hulls, &sampler, &p, &f)[0]
            };
            let grey = range(3.5, 0.0);
            assert!(grey.lo > 0.45 && grey.hi < 0.55, "levels 3 and 4 ({along_u}): {grey:?}");
            let blended = range(2.2, 0.0);
            assert!(blended.lo < 0.45 || blended.hi > 0.55, "levels 2 and 3 ({along_u}): {blended:?}");
            let wide = range(3.5, 3.0 / 64.0);
            assert!(wide.lo < 0.45 || wide.hi > 0.55, "three texels of error reach level 2 ({along_u}): {wide:?}");
        }
    }

    /// The cap counts the footprint's texels (nearest) or cells (linear) exactly: 128 x 128 is
    /// read cell by cell, one more column or row takes the level's hull (the bright texel, outside
    /// every footprint here).
    #[test]
    fn the_cap_counts_the_footprints_texels_exactly() {
        let n = 256;
        let tex = Texture2D::try_from_fn(n, n, TextureFormat::Rgba32Float, |x, y| {
            [if (x, y) == (250, 250) { 7.0 } else { 0.5 }, 0.5, 0.5, 1.0]
        })
        .unwrap();
        let hulls = LevelHulls::new(Some(&tex));
        assert_eq!(128 * 128, CAPPED_FOOTPRINT);
        for filter in [FilterMode::Nearest, FilterMode::Linear] {
            let sampler = Sampler::new(filter, MipmapFilterMode::Nearest);
            // Coordinates whose footprint starts at texel (cell) `from` and has `len` of them.
            let k = if filter == FilterMode::Linear { 1.0 } else { 0.5 };
            let span = |from: u32, len: u32| [(f64::from(from) + k) / 256.0, (f64::from(from + len - 1) + k) / 256.0];
            for (cols, rows, capped) in [(128, 128, false), (129, 128, true), (128, 129, true), (127, 129, false)] {
                let got = level_range(&tex, &hulls, 0, [span(100, cols), span(90, rows)], filter, &sampler);
                let want = if capped { 7.0 } else { 0.5 };
                assert_eq!(got[0].hi, want, "{filter:?} {cols} x {rows}");
            }
        }
    }

    /// Under repeat a footprint of 2n + 2 texels or more reads 2n + 2 of them (every texel, as
    /// often as it matters), wherever it starts; a short one far along the repeats reads its own
    /// texels only. (Any threshold and length of at least n give the same ranges.)
    #[test]
    fn a_short_footprint_far_along_the_repeats_reads_its_own_texels() {
        let n = 8u32;
        let tex =
            Texture2D::try_from_fn(n, n, TextureFormat::Rgba32Float, |x, y| [(y * n + x) as f32 / 64.0, 0.5, 0.5, 1.0])
                .unwrap();
        let hulls = LevelHulls::new(Some(&tex));
        let sampler = Sampler {
            address_mode_u: AddressMode::Repeat,
            address_mode_v: AddressMode::Repeat,
            ..Sampler::new(FilterMode::Nearest, MipmapFilterMode::Nearest)
        };
        // Texel 100 along u (100 mod 8 = 4), 3 to 5 texels long, on row 2: values (16 + 4..) / 64.
        for len in [1u32, 3, 5] {
            let u = [100.5 / 8.0, (100.5 + f64::from(len - 1)) / 8.0];
            let v = [2.5 / 8.0; 2];
            let got = level_range(&tex, &hulls, 0, [u, v], FilterMode::Nearest, &sampler);
            let texel = |i: u32| f64::from((2 * n + (100 + i) % n) as f32 / 64.0);
            let (lo, hi) = (0..len).map(texel).fold((f64::MAX, f64::MIN), |(l, h), t| (l.min(t), h.max(t)));
            assert_eq!((got[0].lo, got[0].hi), (lo, hi), "{len} texels");
        }
        // 40 texels (past 2n + 2): every texel of the row.
        let got =
            level_range(&tex, &hulls, 0, [[100.5 / 8.0, 139.5 / 8.0], [2.5 / 8.0; 2]], FilterMode::Nearest, &sampler);
        assert_eq!((got[0].lo, got[0].hi), (16.0 / 64.0, 23.0 / 64.0));
        // The same starting left of the texture (negative texel coordinates).
        let got =
            level_range(&tex, &hulls, 0, [[-60.5 / 8.0, -21.5 / 8.0], [2.5 / 8.0; 2]], FilterMode::Nearest, &sampler);
        assert_eq!((got[0].lo, got[0].hi), (16.0 / 64.0, 23.0 / 64.0));
    }
}
