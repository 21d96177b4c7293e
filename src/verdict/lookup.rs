//! The judge's texture-lookup rules, in one place for 2D and cube lookups (docs/DESIGN.md §11.2,
//! §11.5), after the CTS's `tcuTexVerifierUtil` and `tcuTexLookupVerifier`: the range type texels
//! and lookups are held in, the wrap of an integer texel coordinate (Vulkan "Wrapping Operation"),
//! the cube's face table and its edge remap (Vulkan "Cube Map Face Selection", "Cube Map Edge
//! Handling"), the bilinear extremes over a weight box, the level-and-filter driver (Vulkan "Image
//! Level(s) Selection", "Texel Filtering"), and the derivative candidates of a quad.
//!
//! Each rule is written here from the spec, not borrowed from the renderer it judges
//! (`AddressMode::wrap`, `cube::resolve_texel`, `CubeFace::axes`): a bug there must not pass both.
//! Tests cross-check the two.

use super::interval::I;
use crate::cube::CubeFace;
use crate::texture::sampler::{AddressMode, FilterMode, MipmapFilterMode, Sampler};

/// Per channel, the interval of linear values (or of a target's own values: codes, binary16 or
/// binary32 values): the judge's one interval type, [`I`], four times.
pub type Range4 = [I; 4];

/// The empty range: the identity of [`hull`].
pub(crate) const EMPTY: Range4 = [I::EMPTY; 4];

/// `a` widened to hold `b`.
pub(crate) fn hull(a: &mut Range4, b: &Range4) {
    for c in 0..4 {
        a[c] = a[c].hull(b[c]);
    }
}

/// A lookup whose footprint on a level covers more cells than this takes the hull of every texel of
/// that level instead (all six faces of a cube): sound, as each of its taps reads a texel of the
/// level and a filter's result lies within its taps' hull, and it bounds the work of one lookup on
/// one level to this many cells whatever the precision profile or the derivatives (§10.2, §11.2).
/// No golden's footprint reaches 128 x 128 cells under the default profile, vulkan-2022 or 2,2,2.
pub(crate) const CAPPED_FOOTPRINT: i64 = 128 * 128;

/// What a lookup past [`CAPPED_FOOTPRINT`] gives: the level's hull, or every value where a texel of
/// the level is not finite.
pub(crate) fn capped(level_hull: Option<Range4>) -> Range4 {
    level_hull.unwrap_or([I::ALL; 4])
}

/// An exact texel value as a range.
pub(crate) fn point(v: [f32; 4]) -> Range4 {
    v.map(|c| I::point(f64::from(c)))
}

/// The texel index in `0..n` that integer coordinate `i` reads under `mode` (Vulkan "Wrapping
/// Operation", with the spec's own formulas: `mirror(a) = a` for `a >= 0`, else `-(1 + a)`).
pub(crate) fn wrap(mode: AddressMode, i: i64, n: i64) -> i64 {
    match mode {
        AddressMode::Repeat => i.rem_euclid(n),
        AddressMode::MirrorRepeat => {
            let a = i.rem_euclid(2 * n) - n;
            let mirror = if a >= 0 { a } else { -(1 + a) };
            (n - 1) - mirror
        }
        AddressMode::ClampToEdge => i.clamp(0, n - 1),
    }
}

/// One face's row of Vulkan's "Cube Map Face Selection" table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FaceRow {
    /// The major axis (0 x, 1 y, 2 z).
    pub ma: usize,
    /// Whether the face is the major axis's negative side.
    pub negative: bool,
    /// sc's axis and sign: sc = s_sign * r[s_axis].
    pub s_axis: usize,
    pub s_sign: f64,
    /// tc's axis and sign.
    pub t_axis: usize,
    pub t_sign: f64,
}

/// The face table: `s = (sc / |ma| + 1) / 2`, `t = (tc / |ma| + 1) / 2`.
pub(crate) fn face_row(face: CubeFace) -> FaceRow {
    let (ma, negative, s_axis, s_sign, t_axis, t_sign) = match face {
        CubeFace::PositiveX => (0, false, 2, -1.0, 1, -1.0),
        CubeFace::NegativeX => (0, true, 2, 1.0, 1, -1.0),
        CubeFace::PositiveY => (1, false, 0, 1.0, 2, 1.0),
        CubeFace::NegativeY => (1, true, 0, 1.0, 2, -1.0),
        CubeFace::PositiveZ => (2, false, 0, 1.0, 1, -1.0),
        CubeFace::NegativeZ => (2, true, 0, -1.0, 1, -1.0),
    };
    FaceRow { ma, negative, s_axis, s_sign, t_axis, t_sign }
}

/// The face on the `negative` or positive side of `axis`.
pub(crate) fn face_of(axis: usize, negative: bool) -> CubeFace {
    CubeFace::from_index(2 * axis + usize::from(negative))
}

/// Texel `(i, j)` of an `n` x `n` `face`, where each coordinate is at most one step outside `0..n`:
/// the texel it stands for. Inside, itself; across one edge, the adjacent face's edge texel (Vulkan
/// "Cube Map Edge Handling"); across both (a cube corner, which has no texel), `None`.
///
/// The cube's texels are taken as the lattice `0..n` on each axis: a face is the lattice's side at
/// 0 or `n - 1` on its major axis, its (s, t) the other two axes, read the way the face table
/// orients them. A tap one step outside its face is the lattice point at -1 or `n` on one of
/// those axes, which lies on that axis's face; its coordinates there are read the same way.
pub(crate) fn remap_edge(face: CubeFace, i: i64, j: i64, n: i64) -> Option<(CubeFace, i64, i64)> {
    let inside = |c: i64| (0..n).contains(&c);
    match (inside(i), inside(j)) {
        (true, true) => return Some((face, i, j)),
        (false, false) => return None,
        _ => {}
    }
    // Along an axis read with a negative sign, texel k is lattice point n - 1 - k, both ways.
    let orient = |c: i64, sign: f64| if sign > 0.0 { c } else { n - 1 - c };
    let row = face_row(face);
    let mut lattice = [0i64; 3];
    lattice[row.ma] = if row.negative { 0 } else { n - 1 };
    lattice[row.s_axis] = orient(i, row.s_sign);
    lattice[row.t_axis] = orient(j, row.t_sign);
    let axis = (0..3).find(|&k| !inside(lattice[k])).expect("one coordinate is outside");
    let to = face_of(axis, lattice[axis] < 0);
    let r = face_row(to);
    Some((to, orient(lattice[r.s_axis], r.s_sign), orient(lattice[r.t_axis], r.t_sign)))
}

/// `x.floor() as i64` without a call to the platform's `floor` (x86-64's baseline has no rounding
/// instruction): the same value for every `x`, NaN (0) and the saturated ends included, as the
/// truncation is exact and steps down only where it rounded up.
pub(crate) fn floor_index(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Whether a lookup's level of detail can change what [`filtered`] gives: not on a texture of one
/// level whose sampler magnifies and minifies with the same filter, where every level of detail
/// selects level 0 (Vulkan "Image Level(s) Selection": `d` is clamped to `q = 0`) and whichever
/// side of 0 it falls on, the same filter (Vulkan "Texel Filtering"). Callers skip its derivation
/// there, and give `filtered` any level of detail: the same range.
pub(crate) fn lod_selects(sampler: &Sampler, levels: usize) -> bool {
    levels > 1 || sampler.mag_filter != sampler.min_filter
}

/// The level-and-filter driver of a lookup whose level of detail lies in `lod` (before the
/// sampler's clamps) on a texture of `levels` levels: the hull of `level_range(level, filter)` over
/// every level and filter the spec allows. `lambda <= 0` magnifies and `> 0` minifies, so an
/// interval across 0 takes both filters; a nearest mip filter takes either rounding of
/// `lambda + 1/2`, a linear one the blends of each pair of neighbouring levels at the interval's
/// fractions. The filter's own arithmetic is the caller's ([`widen_for_filter`]).
pub(crate) fn filtered(
    sampler: &Sampler,
    lod: [f64; 2],
    levels: usize,
    mut level_range: impl FnMut(usize, FilterMode) -> Range4,
) -> Range4 {
    let clamp = |l: f64| l.clamp(f64::from(sampler.lod_min_clamp), f64::from(sampler.lod_max_clamp));
    let (l_lo, l_hi) = (clamp(lod[0]), clamp(lod[1]));
    // Both filters when the range straddles 0; one pass when they are the same filter (the same
    // levels and blends again would add nothing to the hull).
    let mag = (l_lo <= 0.0).then_some(sampler.mag_filter);
    let min = (l_hi > 0.0).then_some(sampler.min_filter).filter(|&f| mag != Some(f));
    let filters = [mag, min];
    let q = levels - 1;
    let (l_lo, l_hi) = (l_lo.clamp(0.0, q as f64), l_hi.clamp(0.0, q as f64));
    let mut out = EMPTY;
    for filter in filters.into_iter().flatten() {
        match sampler.mipmap_filter {
            MipmapFilterMode::Nearest => {
                let d_lo = ((l_lo + 0.5).ceil() - 1.0).clamp(0.0, q as f64) as usize;
                let d_hi = (l_hi + 0.5).floor().clamp(0.0, q as f64) as usize;
                for d in d_lo..=d_hi.max(d_lo) {
                    hull(&mut out, &level_range(d, filter));
                }
            }
            MipmapFilterMode::Linear => {
                let (d_lo, d_hi) = (l_lo.floor() as usize, (l_hi.floor() as usize).min(q));
                for d in d_lo..=d_hi.max(d_lo) {
                    let a = level_range(d, filter);
                    if d + 1 > q {
                        hull(&mut out, &a);
                        continue;
                    }
                    let b = level_range(d + 1, filter);
                    hull_between_levels(&mut out, &a, &b, [l_lo - d as f64, l_hi - d as f64]);
                }
            }
        }
    }
    out
}

/// Widens `out` by the blends of two levels' ranges `a` and `b` at fractions `frac` (each clamped
/// to [0, 1]): the linear mip filter between them, at either end of the level-of-detail interval.
fn hull_between_levels(out: &mut Range4, a: &Range4, b: &Range4, frac: [f64; 2]) {
    let delta = frac.map(|f| f.clamp(0.0, 1.0));
    for c in 0..4 {
        for &dl in &delta {
            let blend = I { lo: (1.0 - dl) * a[c].lo + dl * b[c].lo, hi: (1.0 - dl) * a[c].hi + dl * b[c].hi };
            out[c] = out[c].hull(blend);
        }
    }
}

/// Widens a filtered range by the filter's arithmetic: about 1 part in 10^5 (Vulkan
/// "Floating-Point Computation").
pub(crate) fn widen_for_filter(out: &mut Range4) {
    for c in out.iter_mut() {
        c.lo -= 1e-5 * c.lo.abs().max(1.0);
        c.hi += 1e-5 * c.hi.abs().max(1.0);
    }
}

/// Derivative candidates: pairs (from, to) along x, and along y.
pub(crate) type Pairs<T> = ([(T, T); 6], [(T, T); 6]);

/// The derivatives a quad may give a pixel, from the values `at(dx, dy)` around it: fine
/// differences of either quad alignment, and coarse ones from the quad's other row or column
/// (Vulkan leaves both open: "Derivative Operations").
pub(crate) fn derivative_pairs<T: Copy>(at: impl Fn(i64, i64) -> T) -> Pairs<T> {
    // Row (column) o = k / 2 - 1: the fine pair to the right (below), then the one to the left
    // (above).
    let dxs = std::array::from_fn(|k| {
        let o = k as i64 / 2 - 1;
        if k % 2 == 0 {
            (at(0, o), at(1, o))
        } else {
            (at(-1, o), at(0, o))
        }
    });
    let dys = std::array::from_fn(|k| {
        let o = k as i64 / 2 - 1;
        if k % 2 == 0 {
            (at(o, 0), at(o, 1))
        } else {
            (at(o, -1), at(o, 0))
        }
    });
    (dxs, dys)
}

/// log2 without libm: the exponent, and the crate's series on the mantissa (accurate to 2e-6),
/// widened by 1e-5 by the caller's mipmap slack. Zero gives -inf.
pub(crate) fn log2(x: f64) -> f64 {
    if !(x > 0.0) {
        return f64::NEG_INFINITY;
    }
    if x.is_infinite() {
        return f64::INFINITY;
    }
    let e = ((x.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    if e == -1023 {
        return log2(x * 2f64.powi(60)) - 60.0;
    }
    let m = f64::from_bits((x.to_bits() & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    e as f64 + f64::from(crate::texture::sampler::log2(m as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The judge's wrap and the renderer's are written apart; they agree on every coordinate near
    /// and far from the texture, for sizes with and without a power of two.
    #[test]
    fn wrap_agrees_with_the_renderers() {
        for mode in [AddressMode::ClampToEdge, AddressMode::Repeat, AddressMode::MirrorRepeat] {
            for n in [1, 2, 3, 5, 8, 13, 64] {
                for i in (-70..70).chain([i64::from(i32::MIN), -(1 << 40), 1 << 40, i64::from(i32::MAX)]) {
                    assert_eq!(wrap(mode, i, n), mode.wrap(i, n), "{mode:?} {i} of {n}");
                }
            }
        }
        // The spec's mirrored repeat of 3 texels from -4: -4..=-1 read 2 2 1 0, then 0 1 2 | 2 1 0 | 0 1 2.
        let m: Vec<i64> = (-4..9).map(|i| wrap(AddressMode::MirrorRepeat, i, 3)).collect();
        assert_eq!(m, [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1, 2]);
    }

    /// The judge's edge remap (the texel lattice) and the renderer's (folding a point over the
    /// edge) are written apart; they agree on every tap one step outside every face, and a tap
    /// across an edge lands on a texel of the face that edge borders.
    #[test]
    fn edge_remap_agrees_with_the_renderers() {
        for n in 1..=9i64 {
            for face in CubeFace::ALL {
                for i in -1..=n {
                    for j in -1..=n {
                        let got = remap_edge(face, i, j, n);
                        assert_eq!(got, crate::cube::resolve_texel(face, i, j, n), "{face:?} ({i}, {j}) of {n}");
                        if let Some((to, x, y)) = got {
                            assert!((0..n).contains(&x) && (0..n).contains(&y));
                            assert!((to == face) == ((0..n).contains(&i) && (0..n).contains(&j)));
                            assert!(to == face || face_row(to).ma != face_row(face).ma, "never the opposite face");
                        }
                    }
                }
            }
        }
    }

    /// The face table is the spec's: a direction inside each face gives that face's s and t.
    #[test]
    fn the_face_table_is_vulkans() {
        // +X: sc = -rz, tc = -ry; -Y: sc = +rx, tc = -rz; -Z: sc = -rx, tc = -ry.
        let sc_tc = |face: CubeFace, r: [f64; 3]| {
            let row = face_row(face);
            (row.s_sign * r[row.s_axis], row.t_sign * r[row.t_axis])
        };
        assert_eq!(sc_tc(CubeFace::PositiveX, [1.0, 0.25, 0.5]), (-0.5, -0.25));
        assert_eq!(sc_tc(CubeFace::NegativeY, [0.5, -1.0, 0.25]), (0.5, -0.25));
        assert_eq!(sc_tc(CubeFace::NegativeZ, [0.5, 0.25, -1.0]), (-0.5, -0.25));
        assert_eq!(sc_tc(CubeFace::PositiveY, [0.5, 1.0, 0.25]), (0.5, 0.25));
        for face in CubeFace::ALL {
            let row = face_row(face);
            assert_eq!(face_of(row.ma, row.negative), face);
        }
    }

    /// The level of detail is skipped only where no level of detail changes the driver's result,
    /// and with the default clamps wherever it changes nothing: one level, one filter both ways. Each level and filter reads a value of its
    /// own here, over every filter and mip filter, one to three levels, and clamps that keep 0 in
    /// or out of range.
    #[test]
    fn the_level_of_detail_is_skipped_only_where_it_selects_nothing() {
        let filters = [FilterMode::Nearest, FilterMode::Linear];
        let mut lods = vec![[0.0, 0.0]];
        for a in -12..=12 {
            for b in a..=12 {
                lods.push([f64::from(a) * 0.375, f64::from(b) * 0.375]);
            }
        }
        for (mag, min, mipmap) in filters.iter().flat_map(|&g| {
            filters.iter().flat_map(move |&n| [MipmapFilterMode::Nearest, MipmapFilterMode::Linear].map(|m| (g, n, m)))
        }) {
            for (lod_min_clamp, lod_max_clamp) in [(0.0, 32.0), (0.0, 0.0), (0.75, 4.0), (0.0, 1.25)] {
                let sampler = Sampler {
                    mag_filter: mag,
                    min_filter: min,
                    lod_min_clamp,
                    lod_max_clamp,
                    ..Sampler::new(mag, mipmap)
                };
                for levels in 1..=3 {
                    let run = |lod: [f64; 2]| {
                        let r = filtered(&sampler, lod, levels, |level, filter| {
                            [I::point((level * 2 + usize::from(filter == FilterMode::Linear)) as f64); 4]
                        });
                        r.map(|c| c.ends().map(f64::to_bits))
                    };
                    let at_zero = run([0.0, 0.0]);
                    let selects = lods.iter().any(|&lod| run(lod) != at_zero);
                    // Never skipped where it selects; with the default clamps, skipped wherever it
                    // selects nothing (clamps that fix the level may leave it derived anyway).
                    assert!(lod_selects(&sampler, levels) || !selects, "{sampler:?} {levels} levels");
                    if (lod_min_clamp, lod_max_clamp) == (0.0, 32.0) {
                        assert_eq!(lod_selects(&sampler, levels), selects, "{sampler:?} {levels} levels");
                    }
                }
            }
        }
    }

    /// The driver picks levels and filters as Vulkan's "Texel Filtering" and "Image Level(s)
    /// Selection" say: magnification at `lambda <= 0` after the sampler's clamps (so a `lod_max_clamp`
    /// of 0 always magnifies), either rounding of `lambda + 1/2` for a nearest mip filter (0.5 is a
    /// tie between levels 0 and 1), and for a linear one the blend of each level with the next,
    /// the last level alone. Level k's texels are the value k here.
    #[test]
    fn the_driver_selects_levels_and_filters_as_vulkan() {
        let run = |sampler: &Sampler, lod: [f64; 2], levels: usize| {
            let mut calls = Vec::new();
            let r = filtered(sampler, lod, levels, |level, filter| {
                calls.push((level, filter));
                [I::point(level as f64); 4]
            });
            (calls, (r[0].lo, r[0].hi))
        };
        let split = |mipmap| Sampler {
            mag_filter: FilterMode::Nearest,
            min_filter: FilterMode::Linear,
            ..Sampler::new(FilterMode::Linear, mipmap)
        };
        let nearest = split(MipmapFilterMode::Nearest);
        // lambda <= 0 magnifies, > 0 minifies, an interval across 0 takes both.
        assert_eq!(run(&nearest, [-1.0, -0.5], 3).0, [(0, FilterMode::Nearest)]);
        assert_eq!(run(&nearest, [0.0, 0.0], 3).0, [(0, FilterMode::Nearest)]);
        assert_eq!(run(&nearest, [-0.25, 0.25], 3).0, [(0, FilterMode::Nearest), (0, FilterMode::Linear)]);
        // Clamped to lod_max_clamp = 0 first: magnified whatever the derivatives say.
        let clamped = Sampler { lod_max_clamp: 0.0, ..nearest };
        assert_eq!(run(&clamped, [1.5, 2.5], 3).0, [(0, FilterMode::Nearest)]);
        // Nearest mip filter: 0.7 is level 1; 0.5 may round either way; the top level caps.
        assert_eq!(run(&nearest, [0.7, 0.7], 3), (vec![(1, FilterMode::Linear)], (1.0, 1.0)));
        assert_eq!(run(&nearest, [0.5, 0.5], 3), (vec![(0, FilterMode::Linear), (1, FilterMode::Linear)], (0.0, 1.0)));
        assert_eq!(run(&nearest, [5.0, 9.0], 3).1, (2.0, 2.0));
        // Linear mip filter: level 0 blended with level 1 at 0.5 gives 0.5; at the top, the top alone.
        let linear = split(MipmapFilterMode::Linear);
        assert_eq!(run(&linear, [0.5, 0.5], 2).1, (0.5, 0.5));
        assert_eq!(run(&linear, [0.25, 0.75], 3).1, (0.25, 0.75));
        assert_eq!(run(&linear, [1.0, 4.0], 2).1, (1.0, 1.0));
        assert_eq!(run(&linear, [1.25, 1.75], 3).1, (1.25, 1.75));
    }

    /// The derivatives a pixel may get (Vulkan "Derivative Operations"): fine ones of either quad
    /// alignment along its own row or column, and coarse ones taken on the quad's other row or
    /// column, above or below (left or right), so every pair one step apart in the 3 x 3
    /// neighbourhood along the axis.
    #[test]
    fn derivative_candidates_are_every_neighbouring_pair() {
        let (dxs, dys) = derivative_pairs(|dx, dy| (dx, dy));
        let x = [
            ((0, -1), (1, -1)),
            ((-1, -1), (0, -1)),
            ((0, 0), (1, 0)),
            ((-1, 0), (0, 0)),
            ((0, 1), (1, 1)),
            ((-1, 1), (0, 1)),
        ];
        let y = [
            ((-1, 0), (-1, 1)),
            ((-1, -1), (-1, 0)),
            ((0, 0), (0, 1)),
            ((0, -1), (0, 0)),
            ((1, 0), (1, 1)),
            ((1, -1), (1, 0)),
        ];
        assert_eq!((dxs.as_slice(), dys.as_slice()), (x.as_slice(), y.as_slice()));
    }

    #[test]
    fn floor_index_is_floor_then_the_cast() {
        let mut xs = vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.5, -2.5, 1e300, -1e300, f64::NAN, f64::INFINITY];
        xs.extend([f64::NEG_INFINITY, f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 9.3e18, -9.3e18, 2f64.powi(63)]);
        xs.extend([-(2f64.powi(63)), 2f64.powi(52) + 0.5, -(2f64.powi(52)) - 1.0, 4503599627370495.5]);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..100_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            xs.extend([x, (state % 20_000) as f64 / 64.0 - 150.0]);
        }
        for x in xs {
            assert_eq!(floor_index(x), x.floor() as i64, "{x:e}");
        }
    }

    #[test]
    fn log2_matches_std_within_its_slack() {
        // 1e-310 and 5e-324 are subnormal: the exponent field is 0 there.
        for x in [5e-324, 1e-310, 1e-300, 1e-9, 0.3, 1.0, 7.5, 1e12] {
            assert!((log2(x) - x.log2()).abs() < 1e-5, "{x}");
        }
        assert_eq!(log2(0.0), f64::NEG_INFINITY);
    }
}
