//! `textureSample` and `textureSampleBias` of a cube view over a whole run of lanes at once
//! (docs/DESIGN.md §13.7): the faces, face coordinates and levels of detail of every lane in lane
//! loops the compiler vectorises (compiled for each SIMD level, `crate::simd::dispatch`), then each
//! lane's levels filtered as `sample_quad` filters them. Every lane does `sample_quad`'s IEEE
//! operations in its order (selects in place of branches), so the values are its values to the bit;
//! a test holds them equal over random cubes, samplers and quads.

use super::sample::{lerp, oracle_sampler, FaceCoord, Taps};
use super::BoundView;
use crate::backend::shader::{SamplerState, ViewDimension};
use crate::cube::{cube_lod_scale, CubeFace};
use crate::math::{filter_weight, floor};
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::texture::{log2_lane, FilterMode};

/// The most lanes one call takes (the interpreter's run).
const MAX: usize = 128;

/// Each lane's face, face coordinates and level of detail.
struct Lanes {
    face: [u32; MAX],
    s: [f32; MAX],
    t: [f32; MAX],
    lambda: [f32; MAX],
}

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
    if view.view.dimension != ViewDimension::Cube
        || !n.is_multiple_of(4)
        || n > MAX
        || coords.iter().any(|c| c.len() < n)
        || bias.is_some_and(|b| b.len() < n)
        || out.iter().any(|o| o.len() < n)
    {
        return false;
    }
    let mut lanes = Lanes { face: [0; MAX], s: [0.0; MAX], t: [0.0; MAX], lambda: [0.0; MAX] };
    let size = view.extent(0)[0] as f32;
    crate::simd::dispatch!(setup(coords, bias, n, size, &mut lanes));
    let oracle = oracle_sampler(sampler, view.unfilterable(false));
    let levels = (view.view.mip_count as usize).min(MAX_LEVELS);
    let taps = Taps::new(view, sampler);
    let mut planes = Planes { view, sizes: [0; MAX_LEVELS], faces: [[None; 6]; MAX_LEVELS] };
    for (k, size) in planes.sizes.iter_mut().enumerate().take(levels) {
        *size = view.extent(k as u32)[0];
    }
    for q in (0..n).step_by(4) {
        if active >> q & 0xf == 0 {
            out.iter_mut().for_each(|o| o[q..q + 4].fill(0));
            continue;
        }
        for l in q..q + 4 {
            let face = CubeFace::ALL[lanes.face[l] as usize % 6];
            let fst: FaceCoord = (face, lanes.s[l], lanes.t[l]);
            let (filter, lo, hi, frac) = oracle.select(lanes.lambda[l], levels);
            let mut at = |level: usize| match filter {
                FilterMode::Linear => {
                    planes.bilinear(level, fst).unwrap_or_else(|| taps.cube_level(level as u32, 0, fst, filter))
                }
                FilterMode::Nearest => taps.cube_level(level as u32, 0, fst, filter),
            };
            let a = at(lo);
            let v = if hi == lo || frac == 0.0 { a } else { lerp(a, at(hi), frac) };
            for (o, v) in out.iter_mut().zip(v) {
                o[l] = v.to_bits();
            }
        }
    }
    true
}

/// Levels a view can have (a 2^15 face has 16).
const MAX_LEVELS: usize = 16;

/// The view's face planes per level, looked up once per call and only where a lane reads them.
struct Planes<'v, 'a> {
    view: &'v BoundView<'a>,
    sizes: [u32; MAX_LEVELS],
    faces: [[Option<&'v [[u32; 4]]>; 6]; MAX_LEVELS],
}

impl Planes<'_, '_> {
    /// `Taps::cube_level`'s linear filter where all four taps lie on the lane's face (`None`
    /// elsewhere: edges and corners, and levels past the view's): the same footprint, weights and
    /// nested lerps.
    #[inline]
    fn bilinear(&mut self, level: usize, (face, s, t): FaceCoord) -> Option<[f32; 4]> {
        let n = *self.sizes.get(level)?;
        if n == 0 {
            return None;
        }
        let (size, nf) = (i64::from(n), n as f32);
        let u = s * nf - 0.5;
        let v = t * nf - 0.5;
        let fu = floor(u);
        let fv = floor(v);
        let a = filter_weight(u, fu);
        let b = filter_weight(v, fv);
        let i0 = (fu as i64).clamp(-1, size - 1);
        let j0 = (fv as i64).clamp(-1, size - 1);
        if !(i0 >= 0 && j0 >= 0 && i0 + 1 < size && j0 + 1 < size) {
            return None;
        }
        let k = face.index();
        let plane = *self.faces[level][k].get_or_insert_with(|| self.view.plane(level as u32, k as u32));
        let (w, i, j) = (n as usize, i0 as usize, j0 as usize);
        let (r0, r1) = (j * w + i, (j + 1) * w + i);
        let texel = |i: usize| plane.get(i).copied().unwrap_or([0; 4]).map(f32::from_bits);
        let [t00, t10, t01, t11] = [texel(r0), texel(r0 + 1), texel(r1), texel(r1 + 1)];
        Some(lerp(lerp(t00, t10, a), lerp(t01, t11, a), b))
    }
}

/// Every lane's `select_face`, `face_coords` and `cube_lod_x4` from fine derivatives, plus its bias,
/// as `sample_quad` computes them, over whole arrays (loops with no branches, so that they vectorise).
#[inline(always)]
fn setup(coords: [&[u32]; 3], bias: Option<&[u32]>, n: usize, size: f32, out: &mut Lanes) {
    let mut d = [[[0.0f32; MAX]; 3]; 2];
    let v = coords.map(|c| -> [f32; MAX] { std::array::from_fn(|l| f32::from_bits(c.get(l).copied().unwrap_or(0))) });
    let extra: [f32; MAX] = match bias {
        Some(b) => std::array::from_fn(|l| f32::from_bits(b.get(l).copied().unwrap_or(0))),
        None => [0.0; MAX],
    };
    for q in (0..n).step_by(4) {
        for (k, c) in v.iter().enumerate() {
            let quad = [c[q], c[q + 1], c[q + 2], c[q + 3]];
            d[0][k][q..q + 4].copy_from_slice(&dpdx_fine(quad));
            d[1][k][q..q + 4].copy_from_slice(&dpdy_fine(quad));
        }
    }
    let n = n.min(MAX);
    for l in 0..n {
        let (x, y, z) = (v[0][l], v[1][l], v[2][l]);
        let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
        // select_face's cases as selects.
        let zmaj = az >= ax && az >= ay;
        let ymaj = !zmaj && ay >= ax;
        let xmaj = !zmaj && !ymaj;
        let neg = (zmaj && z < 0.0) || (ymaj && y < 0.0) || (xmaj && x < 0.0);
        let ma = if zmaj {
            az
        } else if ymaj {
            ay
        } else {
            ax
        };
        let sc = if zmaj || ymaj { x } else { z };
        let sc = if (zmaj && neg) || (xmaj && !neg) { -sc } else { sc };
        let tc = if ymaj { z } else { y };
        let tc = if !ymaj || neg { -tc } else { tc };
        out.face[l] = if zmaj {
            4
        } else if ymaj {
            2
        } else {
            0
        } + u32::from(neg);
        out.s[l] = (sc / ma) * 0.5 + 0.5;
        out.t[l] = (tc / ma) * 0.5 + 0.5;
        // The face's axes (`CubeFace::axes`): the major component with its sign, then s's and t's.
        let ms = if neg { -1.0 } else { 1.0 };
        // s runs against x on -Z, against z on +X; t with z on +Y only.
        let ss = if (zmaj && neg) || (xmaj && !neg) { -1.0 } else { 1.0 };
        let ts = if ymaj && !neg { 1.0 } else { -1.0 };
        let axes = |dv: &[[f32; MAX]; 3]| {
            let major = if zmaj {
                dv[2][l]
            } else if ymaj {
                dv[1][l]
            } else {
                dv[0][l]
            };
            let along_s = if xmaj { dv[2][l] } else { dv[0][l] };
            let along_t = if ymaj { dv[2][l] } else { dv[1][l] };
            [ms * major, ss * along_s, ts * along_t]
        };
        let ([a, b, c], [e, f, g]) = (axes(&d[0]), axes(&d[1]));
        let r = cube_lod_scale(ma, sc, tc, [a, b, c, e, f, g], size);
        out.lambda[l] = 0.5 * log2_lane(r) + extra[l];
    }
}
