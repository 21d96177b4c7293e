//! The interval of values a conformant 2D texture lookup may return (docs/DESIGN.md §11.5): the
//! cube lookup's closed form without faces, with the sampler's address modes (Vulkan "Wrapping
//! Operation": repeat, mirrored repeat, clamp to edge, applied to each tap's integer coordinate).

use super::cube::{hull, hull_between_levels, log2, point, widen_for_filter, Range4, EMPTY};
use super::precision::{ulp_bits, Precision};
use crate::texture::sampler::{FilterMode, MipmapFilterMode, Sampler};
use crate::texture::Texture2D;

/// The range of one coordinate `s` (in [0, 1] units) known to within `e`, and the texture unit's
/// float precision on it (relative, `coordBits`); `subTexelPrecisionBits` is added per level.
fn coord_range(s: f64, e: f64, p: &Precision) -> [f64; 2] {
    let coord = ulp_bits(p.coord_bits) * s.abs().max(1.0);
    [s - e - coord, s + e + coord]
}

/// The lookup's range on one level with one filter.
fn level_range(tex: &Texture2D, level: usize, st: [[f64; 2]; 2], filter: FilterMode, sampler: &Sampler) -> Range4 {
    let (w, h, _) = tex.level_texels(level);
    let (wi, hi) = (i64::from(w), i64::from(h));
    let fetch = |i: i64, j: i64| {
        let x = sampler.address_mode_u.wrap(i, wi);
        let y = sampler.address_mode_v.wrap(j, hi);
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
            for j in j0..=j1 {
                for i in i0..=i1 {
                    hull(&mut out, &fetch(i, j));
                }
            }
        }
        FilterMode::Linear => {
            let (i0, i1) = span(u[0] - 0.5, u[1] - 0.5, wi);
            let (j0, j1) = span(v[0] - 0.5, v[1] - 0.5, hi);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let wt = |x: [f64; 2], k: i64| {
                        [(x[0] - 0.5 - k as f64).clamp(0.0, 1.0), (x[1] - 0.5 - k as f64).clamp(0.0, 1.0)]
                    };
                    let (a, b) = (wt(u, i), wt(v, j));
                    let t = [fetch(i, j), fetch(i + 1, j), fetch(i, j + 1), fetch(i + 1, j + 1)];
                    for c in 0..4 {
                        for &aa in &a {
                            for &bb in &b {
                                let wts = [(1.0 - aa) * (1.0 - bb), aa * (1.0 - bb), (1.0 - aa) * bb, aa * bb];
                                let lo: f64 = (0..4).map(|k| wts[k] * t[k][c][0]).sum();
                                let hi: f64 = (0..4).map(|k| wts[k] * t[k][c][1]).sum();
                                out[c][0] = out[c][0].min(lo);
                                out[c][1] = out[c][1].max(hi);
                            }
                        }
                    }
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

/// The range of a lookup of `tex` with `sampler` at `f`.
pub(crate) fn lookup_range(tex: &Texture2D, sampler: &Sampler, p: &Precision, f: &Footprint2) -> Range4 {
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
    let clamp = |l: f64| l.clamp(f64::from(sampler.lod_min_clamp), f64::from(sampler.lod_max_clamp));
    let (l_lo, l_hi) = (clamp(l_lo), clamp(l_hi));
    let st = [coord_range(f.uv[0], f.e, p), coord_range(f.uv[1], f.e, p)];
    let q = tex.level_count() - 1;
    let mut filters = Vec::new();
    if l_lo <= 0.0 {
        filters.push(sampler.mag_filter);
    }
    if l_hi > 0.0 {
        filters.push(sampler.min_filter);
    }
    let (l_lo, l_hi) = (l_lo.clamp(0.0, q as f64), l_hi.clamp(0.0, q as f64));
    // Per level: the texel range of that level's size (sub-texel precision is in that level's texels).
    let st_at = |level: usize| {
        let (lw, lh, _) = tex.level_texels(level);
        let sub_u = ulp_bits(p.sub_texel_bits) / f64::from(lw);
        let sub_v = ulp_bits(p.sub_texel_bits) / f64::from(lh);
        [[st[0][0] - sub_u, st[0][1] + sub_u], [st[1][0] - sub_v, st[1][1] + sub_v]]
    };
    let mut out = EMPTY;
    for &filter in &filters {
        match sampler.mipmap_filter {
            MipmapFilterMode::Nearest => {
                let d_lo = ((l_lo + 0.5).ceil() - 1.0).clamp(0.0, q as f64) as usize;
                let d_hi = (l_hi + 0.5).floor().clamp(0.0, q as f64) as usize;
                for d in d_lo..=d_hi.max(d_lo) {
                    hull(&mut out, &level_range(tex, d, st_at(d), filter, sampler));
                }
            }
            MipmapFilterMode::Linear => {
                let (d_lo, d_hi) = (l_lo.floor() as usize, (l_hi.floor() as usize).min(q));
                for d in d_lo..=d_hi.max(d_lo) {
                    let a = level_range(tex, d, st_at(d), filter, sampler);
                    if d + 1 > q {
                        hull(&mut out, &a);
                        continue;
                    }
                    let b = level_range(tex, d + 1, st_at(d + 1), filter, sampler);
                    hull_between_levels(&mut out, &a, &b, [l_lo - d as f64, l_hi - d as f64]);
                }
            }
        }
    }
    widen_for_filter(&mut out);
    out
}
