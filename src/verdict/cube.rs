//! The interval of values a conformant cube-map lookup may return (docs/DESIGN.md §11.2): the CTS's
//! per-lookup method (`tcuTexLookupVerifier.cpp`, `isLookupResultValid` for cube views) in closed
//! form. Every face the direction's error allows, every level the level of detail's interval
//! allows, every cell the texel coordinates' interval touches, and the bilinear extremes over the
//! weights' ranges, which lie at their corners because the form is affine in each weight.

use glam::DVec3;

use super::bilinear::{bilinear, bilinear_points, cell_weights};
use super::interval::I;
use super::lookup::{
    capped, derivative_pairs, face_of, face_row, filtered, floor_index, hull, lod_selects, log2, point, remap_edge,
    widen_for_filter, FaceRow, Range4, CAPPED_FOOTPRINT, EMPTY,
};
use super::precision::{ulp_bits, Precision};
use crate::cube::{CubeFace, CubeTexture};
use crate::pipeline::target::TextureFormat;
use crate::texture::sampler::{FilterMode, Sampler};

/// The texels a lookup reads: a cube map's own (points), or the ranges of a cube map some
/// implementation rendered itself (a dynamic environment), per level.
pub(crate) trait CubeTexels: Sync {
    /// The number of levels.
    fn levels(&self) -> usize;
    /// Level `k`'s face size.
    fn size(&self, k: usize) -> u32;
    /// Texel (x, y) of `face` on level `k`, as a range per channel.
    fn texel(&self, k: usize, face: CubeFace, x: u32, y: u32) -> Range4;
    /// The bilinear range of the cell whose first tap is (x, y), its four taps inside `face`, over
    /// the weight box `a` x `b`: one call where no edge remap is needed.
    fn interior_cell(&self, k: usize, face: CubeFace, [x, y]: [u32; 2], a: [f64; 2], b: [f64; 2]) -> Range4 {
        let taps = [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)].map(|(x, y)| self.texel(k, face, x, y));
        bilinear(&taps, a, b)
    }
    /// The hull of the texels `x0..=x1` x `y0..=y1` (inside the face) of `face` on level `k`;
    /// `None` where one of them is not finite (which min and max would skip).
    fn rect_hull(&self, k: usize, face: CubeFace, [x0, x1]: [u32; 2], [y0, y1]: [u32; 2]) -> Option<Range4> {
        let mut out = EMPTY;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let t = self.texel(k, face, x, y);
                if t.iter().any(|v| !(v.lo.is_finite() && v.hi.is_finite())) {
                    return None;
                }
                hull(&mut out, &t);
            }
        }
        Some(out)
    }
    /// The hull of every texel of level `k`, all six faces; `None` where one is not finite.
    fn level_hull(&self, k: usize) -> Option<Range4> {
        faces_hull(self, k)
    }
}

/// The hull of the six faces of `texels`' level `k`, each from [`CubeTexels::rect_hull`].
pub(crate) fn faces_hull(texels: &(impl CubeTexels + ?Sized), k: usize) -> Option<Range4> {
    let last = texels.size(k) - 1;
    let mut out = EMPTY;
    for face in CubeFace::ALL {
        hull(&mut out, &texels.rect_hull(k, face, [0, last], [0, last])?);
    }
    Some(out)
}

impl CubeTexels for CubeTexture {
    fn levels(&self) -> usize {
        self.level_count()
    }
    fn size(&self, k: usize) -> u32 {
        self.level(k).size()
    }
    fn texel(&self, k: usize, face: CubeFace, x: u32, y: u32) -> Range4 {
        point(self.level(k).texel(face, x, y))
    }
    /// Its texels are points: their values straight into the filter.
    fn interior_cell(&self, k: usize, face: CubeFace, [x, y]: [u32; 2], a: [f64; 2], b: [f64; 2]) -> Range4 {
        bilinear_points(&self.level(k).cell_texels(face, x, y), a, b)
    }
}

/// A cube map known only to within ranges: a dynamic environment as a conformant implementation
/// may have rendered it, with its mip chain by the box rule over each end (monotone, so the ends'
/// boxes bound every chain an implementation may build), each level rounded either way into the
/// environment's format.
pub(crate) struct RangeCube {
    /// Per level: size, and per face the texels' ranges, row-major.
    levels: Vec<(u32, [Vec<Range4>; 6])>,
}

impl RangeCube {
    /// Level 0 from per-face texel ranges, and `mip_levels` levels (0: the full chain).
    pub fn new(size: u32, faces: [Vec<Range4>; 6], mip_levels: u32, format: TextureFormat) -> Self {
        let n = crate::texture::mip_count(mip_levels, size, size) as usize;
        let mut levels = vec![(size, faces)];
        while levels.len() < n {
            let (prev, faces) = levels.last().expect("level 0");
            let prev = *prev;
            let size = (prev / 2).max(1);
            let next: [Vec<Range4>; 6] = std::array::from_fn(|f| {
                let at = |x: u32, y: u32| &faces[f][(y.min(prev - 1) * prev + x.min(prev - 1)) as usize];
                (0..size * size)
                    .map(|i| {
                        let (x, y) = (2 * (i % size), 2 * (i / size));
                        let q = [at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1)];
                        let mut r = [I::ZERO; 4];
                        for c in 0..4 {
                            let at =
                                |e: fn(&I) -> f64| 0.25 * ((e(&q[0][c]) + e(&q[1][c])) + (e(&q[2][c]) + e(&q[3][c])));
                            r[c] = I { lo: at(|i| i.lo), hi: at(|i| i.hi) };
                        }
                        super::formats::round_either_way(format, &r)
                    })
                    .collect()
            });
            levels.push((size, next));
        }
        Self { levels }
    }
}

impl CubeTexels for RangeCube {
    fn levels(&self) -> usize {
        self.levels.len()
    }
    fn size(&self, k: usize) -> u32 {
        self.levels[k].0
    }
    fn texel(&self, k: usize, face: CubeFace, x: u32, y: u32) -> Range4 {
        let (n, faces) = &self.levels[k];
        faces[face.index()][(y * n + x) as usize]
    }
}

/// The faces a direction `r` known to within `e` per component may select: its major axis when it
/// beats both others by more than the error, otherwise every axis that may be the largest, with the
/// sign of its component (the spec leaves only the tie rule free; CTS's TVU `getPossibleCubeFaces`).
pub(crate) fn candidate_faces(r: DVec3, e: f64) -> impl Iterator<Item = CubeFace> + Clone {
    let a = r.abs().to_array();
    let r = r.to_array();
    let max_lo = (0..3).map(|k| a[k] - e).fold(f64::NEG_INFINITY, f64::max);
    (0..3).filter(move |&k| a[k] + e >= max_lo && a[k] > e).map(move |k| face_of(k, r[k] < 0.0))
}

/// The face coordinates (s, t) in [0, 1] over the box `r +- e`, each as [lo, hi].
pub(crate) fn face_coords(face: CubeFace, r: DVec3, e: f64, p: &Precision) -> [[f64; 2]; 2] {
    let FaceRow { ma, s_axis, s_sign, t_axis, t_sign, .. } = face_row(face);
    let r = r.to_array();
    let m_lo = (r[ma].abs() - e).max(f64::MIN_POSITIVE);
    let m_hi = r[ma].abs() + e;
    let slack = ulp_bits(p.coord_bits);
    // The quotient's extremes over m in [m_lo, m_hi] (0 < m_lo <= m_hi, neither NaN: the face was
    // a candidate) are at the end the numerator's sign picks, and a correctly rounded quotient is
    // monotone in its divisor: so one division per end, the same bits as the min and max of both
    // (`the_face_coordinates_take_one_division_per_end`).
    let range = |c: f64| {
        let (lo, hi) = (c - e, c + e);
        let q_lo = if lo >= 0.0 { lo / m_hi } else { lo / m_lo };
        let q_hi = if hi >= 0.0 { hi / m_lo } else { hi / m_hi };
        [(q_lo + 1.0) * 0.5 - slack, (q_hi + 1.0) * 0.5 + slack]
    };
    [range(s_sign * r[s_axis]), range(t_sign * r[t_axis])]
}

/// The level of detail's interval on `face` for the directions `around` the lookup's pixel (the
/// 3 x 3 neighbourhood, index `(dy + 1) * 3 + dx + 1`), whose neighbouring pairs are the derivative
/// candidates ([`derivative_pairs`]), each direction known to within `ed` per component: the
/// scale factor's envelope `max(|m_u|, |m_v|) <= rho <= sqrt(2) (|m_u| + |m_v|)` (Vulkan "Scale
/// Factor Operation") over every candidate, then `mipmapPrecisionBits`. The two directions'
/// candidates combine freely, as a lane may take its x derivative from one pair and its y
/// derivative from another.
///
/// The sky's attribute is the point on the box, interpolated over the triangle of the lane's own
/// box face, helper lanes included: so each direction is taken on that face's plane (scaled to
/// unit major component) before the pairs are differenced (once per direction, not per pair: the
/// same values).
pub(crate) fn lod_range(face: CubeFace, r: DVec3, around: &[DVec3; 9], ed: f64, size: u32, p: &Precision) -> [f64; 2] {
    let FaceRow { ma, s_axis, s_sign, t_axis, t_sign, .. } = face_row(face);
    // A direction whose major component is below the smallest normal (no sky's or reflection's,
    // but the rule holds for any) has its neighbourhood scaled by a power of two first, exactly:
    // the level of detail does not depend on the directions' length, and a division by that
    // component then puts it on the plane too (`a_subnormal_direction_has_the_lod_of_its_scaled_copy`).
    // A candidate face's major component is not zero, so on the plane it is exactly 1 (x / |x|).
    let k = if r.to_array()[ma].abs() < f64::MIN_POSITIVE { 2f64.powi(1000) } else { 1.0 };
    let on_plane = |v: DVec3| {
        let v = v * k;
        v / v.to_array()[ma].abs().max(f64::MIN_POSITIVE)
    };
    let r = on_plane(r);
    let ra = r.to_array();
    let m_sign = ra[ma].signum();
    let (sc, tc) = (s_sign * ra[s_axis], t_sign * ra[t_axis]);
    let half = 0.5 * f64::from(size);
    let rel = ulp_bits(p.derivative_bits);
    let planar = around.map(on_plane);
    let (dxs, dys) = derivative_pairs(|dx, dy| planar[((dy + 1) * 3 + dx + 1) as usize]);
    // For one derivative: the lowest and highest footprint it allows along its axis. The face
    // coordinate is c / m, whose derivative (dc m - c dm) / m^2 has m = 1 on the plane.
    let footprint = |&(from, to): &(DVec3, DVec3)| {
        let d = (to - from).to_array();
        let dm = m_sign * d[ma];
        let du = half * (s_sign * d[s_axis] - sc * dm);
        let dv = half * (t_sign * d[t_axis] - tc * dm);
        let (base_u, base_v) = (half * ed * (1.0 + sc.abs()), half * ed * (1.0 + tc.abs()));
        // The derivative's own error, through the same formula, and its float precision.
        let err_u = base_u + du.abs() * rel;
        let err_v = base_v + dv.abs() * rel;
        let (au, av) = (du.abs(), dv.abs());
        let lo = (au - err_u).max(0.0).max((av - err_v).max(0.0));
        let hi = std::f64::consts::SQRT_2 * (au + err_u + av + err_v);
        (lo, hi)
    };
    let fold = |ds: &[(DVec3, DVec3)]| {
        ds.iter().map(footprint).fold((f64::INFINITY, 0.0f64), |(lo, hi), (l, h)| (lo.min(l), hi.max(h)))
    };
    let ((x_lo, x_hi), (y_lo, y_hi)) = (fold(&dxs), fold(&dys));
    let lod_err = ulp_bits(p.mipmap_bits);
    [log2(x_lo.max(y_lo)) - lod_err, log2(x_hi.max(y_hi)) + lod_err]
}

/// A texel of `level` as a point range; a cube corner (no texel) from its three neighbours: their
/// value when they are equal (the spec's "must"), otherwise anything between their min and max.
fn cell(cube: &dyn CubeTexels, level: usize, face: CubeFace, i: i64, j: i64) -> [Range4; 4] {
    let n = i64::from(cube.size(level));
    let taps = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)];
    let mut t: [Option<Range4>; 4] = [None; 4];
    for (k, &(a, b)) in taps.iter().enumerate() {
        t[k] = remap_edge(face, a, b, n).map(|(f, x, y)| cube.texel(level, f, x as u32, y as u32));
    }
    let mut out = [EMPTY; 4];
    for k in 0..4 {
        out[k] = match t[k] {
            Some(v) => v,
            None => {
                let mut r = EMPTY;
                for v in (0..4).filter(|&o| o != k).filter_map(|o| t[o]) {
                    hull(&mut r, &v);
                }
                r
            }
        };
    }
    out
}

/// Footprints of more cells than this take their interior cells as one hull of texels.
const BIG_FOOTPRINT: i64 = 64;

/// The lookup's range on one level with one filter, for face coordinates `st` ([lo, hi] each).
fn level_range(
    cube: &dyn CubeTexels,
    level: usize,
    face: CubeFace,
    st: [[f64; 2]; 2],
    filter: FilterMode,
    p: &Precision,
) -> Range4 {
    let size = cube.size(level);
    let n = f64::from(size);
    let sub = ulp_bits(p.sub_texel_bits);
    let u = [st[0][0] * n - sub, st[0][1] * n + sub];
    let v = [st[1][0] * n - sub, st[1][1] * n + sub];
    let last = i64::from(size) - 1;
    let mut out = EMPTY;
    match filter {
        FilterMode::Nearest => {
            // Nearest reads one face, clamped to its edges (Vulkan "Cube Map Edge Handling").
            let (i0, i1) = (floor_index(u[0]).clamp(0, last), floor_index(u[1]).clamp(0, last));
            let (j0, j1) = (floor_index(v[0]).clamp(0, last), floor_index(v[1]).clamp(0, last));
            if (i1 - i0 + 1) * (j1 - j0 + 1) > CAPPED_FOOTPRINT {
                return capped(cube.level_hull(level));
            }
            // The texels' hull at once where all are finite (the loop's result then), else the loop.
            if (i1 - i0 + 1) * (j1 - j0 + 1) > BIG_FOOTPRINT {
                let rect = |a: i64, b: i64| [a as u32, b as u32];
                if let Some(texels) = cube.rect_hull(level, face, rect(i0, i1), rect(j0, j1)) {
                    return texels;
                }
            }
            for j in j0..=j1 {
                for i in i0..=i1 {
                    hull(&mut out, &cube.texel(level, face, i as u32, j as u32));
                }
            }
        }
        FilterMode::Linear => {
            let (i0, i1) = (floor_index(u[0] - 0.5).clamp(-1, last), floor_index(u[1] - 0.5).clamp(-1, last));
            let (j0, j1) = (floor_index(v[0] - 0.5).clamp(-1, last), floor_index(v[1] - 0.5).clamp(-1, last));
            if (i1 - i0 + 1) * (j1 - j0 + 1) > CAPPED_FOOTPRINT {
                return capped(cube.level_hull(level));
            }
            let w = cell_weights;
            // A footprint of many cells (coarse precision, a huge derivative): a cell strictly
            // inside the footprint's range (weights taking every value in [0, 1]) with its four
            // taps on the face contributes exactly its taps' hull (a bilinear's extremes are at
            // its corners, weights 0 and 1 giving the taps' values exactly), so one hull of the
            // texels under those cells stands for them: a read a texel instead of four taps and a
            // filter a cell. Cells at the range's border and those reading a neighbour face keep
            // their own ranges. The same range, so the same verdict (a texel that is not finite,
            // which a filter's zero weights turn into NaN, takes the cells' way), in time that
            // grows as the texels do.
            // The strict interior of i0..=i1 within the cells with four taps (0..last); i0 >= -1
            // and i1 <= last (the clamps above) put it there already.
            let (xa, xb) = (i0 + 1, i1 - 1);
            let (ya, yb) = (j0 + 1, j1 - 1);
            let mut inner = (i1 - i0 + 1) * (j1 - j0 + 1) > BIG_FOOTPRINT && xa <= xb && ya <= yb;
            if inner {
                let rect = |a: i64, b: i64| [a as u32, b as u32 + 1];
                match cube.rect_hull(level, face, rect(xa, xb), rect(ya, yb)) {
                    Some(texels) => hull(&mut out, &texels),
                    None => inner = false,
                }
            }
            for j in j0..=j1 {
                for i in i0..=i1 {
                    if inner && (xa..=xb).contains(&i) && (ya..=yb).contains(&j) {
                        continue;
                    }
                    // A cell inside the face reads its four taps as they are (what `cell` gives it).
                    let range = if (0..last).contains(&i) && (0..last).contains(&j) {
                        cube.interior_cell(level, face, [i as u32, j as u32], w(u, i), w(v, j))
                    } else {
                        bilinear(&cell(cube, level, face, i, j), w(u, i), w(v, j))
                    };
                    hull(&mut out, &range);
                }
            }
        }
    }
    out
}

/// A lookup's direction and what the frame says about its neighbourhood.
pub(crate) struct Footprint<'a> {
    /// The direction (any length).
    pub r: DVec3,
    /// Its error per component, in its own scale.
    pub e: f64,
    /// The directions at the 3 x 3 neighbourhood's centres (index `(dy + 1) * 3 + dx + 1`), on
    /// the same triangle's planes: the derivative candidates are their neighbouring pairs.
    pub around: &'a [DVec3; 9],
    /// The derivatives' error per component, on the box's planes (unit major component).
    pub ed: f64,
}

/// The range of a lookup of `cube` with `sampler` at `f`. `None` when the direction is too small
/// for any face (the result is undefined: anything goes).
pub(crate) fn lookup_range(cube: &dyn CubeTexels, sampler: &Sampler, p: &Precision, f: &Footprint) -> Option<Range4> {
    let Footprint { r, e, around, ed } = *f;
    let mut faces = candidate_faces(r, e).peekable();
    faces.peek()?;
    let mut out = EMPTY;
    for face in faces {
        let st = face_coords(face, r, e, p);
        let lod = if lod_selects(sampler, cube.levels()) {
            lod_range(face, r, around, ed, cube.size(0), p)
        } else {
            [0.0; 2]
        };
        let range =
            filtered(sampler, lod, cube.levels(), |level, filter| level_range(cube, level, face, st, filter, p));
        hull(&mut out, &range);
    }
    widen_for_filter(&mut out);
    Some(out)
}

#[cfg(test)]
mod tests;
