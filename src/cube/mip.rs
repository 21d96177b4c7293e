//! Mipmapped cube maps: a chain of [`CubeMap`] levels built per face with the 2x2 box rule of
//! [`crate::texture`], and Vulkan's cube-map level of detail.
//!
//! Vulkan "Cube Map Face Selection and Transformations": on the face each lane selected,
//! `ds/dx = 1/2 (dsc/dx / |ma| - sc d|ma|/dx / ma^2)` (likewise t and y), in texels of level 0, then
//! `lambda = log2(max(|(du, dv)/dx|, |(du, dv)/dy|))`. Levels are filtered with the same seamless
//! rules as level 0.

use glam::Vec3;

use super::face::{select_face, CubeFace};
use super::CubeMap;
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::texture::sampler::{lod_from_derivatives, Sampler};
use crate::texture::{downsample, mip_count};

/// A cube map with mip levels.
#[derive(Clone, Debug, PartialEq)]
pub struct CubeTexture {
    levels: Vec<CubeMap>,
}

/// (major axis, its sign, sc's axis and sign, tc's axis and sign) of `face` (`CubeFace::axes`),
/// the signs as the f32 factors the derivatives take.
fn face_axes(face: CubeFace) -> (usize, f32, usize, f32, usize, f32) {
    let a = face.axes();
    (a.major, f32::from(a.major_sign), a.s, f32::from(a.s_sign), a.t, f32::from(a.t_sign))
}

impl CubeTexture {
    /// A chain of `levels` levels (0 = full chain) built from `base`.
    #[must_use]
    pub fn new(base: CubeMap, levels: u32) -> Self {
        Self::try_new(base, levels).expect("memory for the mip chain")
    }

    /// [`new`](Self::new), with the levels allocated fallibly ([`Error::OutOfMemory`](crate::Error::OutOfMemory)).
    pub fn try_new(base: CubeMap, levels: u32) -> crate::error::Result<Self> {
        let n = mip_count(levels, base.size(), base.size()) as usize;
        let mut chain = vec![base];
        while chain.len() < n {
            let prev = chain.last().expect("level 0");
            let format = prev.format();
            let mut faces = Vec::with_capacity(6);
            for f in CubeFace::ALL {
                faces.push(downsample(prev.size(), prev.size(), &prev.face_texels(f), format)?.texels);
            }
            let size = (prev.size() / 2).max(1);
            chain.push(CubeMap::from_face_texels(size, format, faces.try_into().expect("six faces")));
        }
        Ok(Self { levels: chain })
    }

    /// A chain from explicit levels: each must be half the size of the one before (at least 1) and of
    /// the same format.
    pub fn from_levels(levels: Vec<CubeMap>) -> crate::error::Result<Self> {
        let Some(first) = levels.first() else {
            return Err(crate::error::Error::InvalidArgument("a cube texture needs at least one level".into()));
        };
        for (k, pair) in levels.windows(2).enumerate() {
            if pair[1].size() != (pair[0].size() / 2).max(1) || pair[1].format() != first.format() {
                return Err(crate::error::Error::InvalidArgument(format!(
                    "cube level {} is {} {}, expected {} {}",
                    k + 1,
                    pair[1].size(),
                    pair[1].format(),
                    (pair[0].size() / 2).max(1),
                    first.format()
                )));
            }
        }
        Ok(Self { levels })
    }

    /// The levels, level 0 first.
    #[must_use]
    pub fn into_levels(self) -> Vec<CubeMap> {
        self.levels
    }

    /// The same texels viewed as their format's sRGB (`srgb`) or linear twin
    /// ([`TextureFormat::srgb_twin`](crate::TextureFormat::srgb_twin)), every level; `None` for a
    /// format without one.
    #[must_use]
    pub fn viewed_as_srgb(self, srgb: bool) -> Option<Self> {
        let format = self.base().format().srgb_twin(srgb)?;
        let levels = self.levels.into_iter().map(|l| l.viewed_as(format)).collect();
        Some(Self { levels })
    }

    /// Level 0.
    #[must_use]
    pub fn base(&self) -> &CubeMap {
        &self.levels[0]
    }

    /// Level `k` (0 is the base).
    #[must_use]
    pub fn level(&self, k: usize) -> &CubeMap {
        &self.levels[k]
    }

    /// How many levels the chain has.
    #[must_use]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Samples direction `dir` at level of detail `lambda` (see [`CubeTexture::lod_quad`]).
    #[must_use]
    pub fn sample(&self, dir: Vec3, lambda: f32, sampler: &Sampler) -> [f32; 4] {
        let (filter, lo, hi, frac) = sampler.select(lambda, self.levels.len());
        let a = self.levels[lo].sample(dir, filter);
        if hi == lo || frac == 0.0 {
            return a;
        }
        let b = self.levels[hi].sample(dir, filter);
        std::array::from_fn(|c| a[c] + (b[c] - a[c]) * frac)
    }

    /// Each lane's level of detail for a quad of directions, from their fine derivatives, on the face
    /// the lane selects (Vulkan's cube-map derivative rule).
    #[must_use]
    pub fn lod_quad(&self, dirs: [Vec3; 4]) -> [f32; 4] {
        let n = self.levels[0].size() as f32;
        let comp = |k: usize| dirs.map(|d| d[k]);
        let dx = [dpdx_fine(comp(0)), dpdx_fine(comp(1)), dpdx_fine(comp(2))];
        let dy = [dpdy_fine(comp(0)), dpdy_fine(comp(1)), dpdy_fine(comp(2))];
        std::array::from_fn(|i| cube_lod(dirs[i], dx.map(|d| d[i]), dy.map(|d| d[i]), n))
    }
}

/// The level of detail of direction `dir` with screen derivatives `dx`, `dy` (per axis) on an
/// `n`-texel level 0, on the face `dir` selects (Vulkan's cube-map derivative rule, docs/DESIGN.md
/// §3.4): what [`CubeTexture::lod_quad`] computes per lane, and explicit gradients use.
#[must_use]
#[inline(always)]
pub(crate) fn cube_lod(dir: Vec3, dx: [f32; 3], dy: [f32; 3], n: f32) -> f32 {
    let (face, ma, sc, tc) = select_face(dir);
    let (m, ms, si, ss, ti, ts) = face_axes(face);
    let ma2 = ma * ma;
    let d = |dv: [f32; 3]| {
        let dma = ms * dv[m];
        let dsc = ss * dv[si];
        let dtc = ts * dv[ti];
        (0.5 * (dsc / ma - sc * dma / ma2) * n, 0.5 * (dtc / ma - tc * dma / ma2) * n)
    };
    let (dudx, dvdx) = d(dx);
    let (dudy, dvdy) = d(dy);
    lod_from_derivatives(dudx, dvdx, dudy, dvdy)
}

/// The square of [`cube_lod`]'s scale factor, before its log: from the lane's major magnitude `ma`,
/// its `sc` and `tc`, and `d` (the major, s and t components of the x derivative as the face's
/// signs turn them, then the y derivative's), on an `n`-texel level 0. The per-lane arithmetic of
/// [`cube_lod_x4`] and of the adapter's lane sampler, in `cube_lod`'s operations and order.
#[cfg(feature = "backend")]
#[must_use]
#[inline(always)]
pub(crate) fn cube_lod_scale(ma: f32, sc: f32, tc: f32, d: [f32; 6], n: f32) -> f32 {
    let ma2 = ma * ma;
    let [dmax, dscx, dtcx, dmay, dscy, dtcy] = d;
    let dudx = 0.5 * (dscx / ma - sc * dmax / ma2) * n;
    let dvdx = 0.5 * (dtcx / ma - tc * dmax / ma2) * n;
    let dudy = 0.5 * (dscy / ma - sc * dmay / ma2) * n;
    let dvdy = 0.5 * (dtcy / ma - tc * dmay / ma2) * n;
    // `lod_from_derivatives`, up to its log.
    let rx = dudx * dudx + dvdx * dvdx;
    let ry = dudy * dudy + dvdy * dvdy;
    rx.max(ry)
}

/// [`cube_lod`] of four lanes whose faces `sel` ([`select_face`] of each direction) are known: the
/// same operations per lane, laid out as arrays so the divisions and the log run four wide.
#[cfg(feature = "backend")]
#[must_use]
#[inline]
pub(crate) fn cube_lod_x4(
    sel: [(CubeFace, f32, f32, f32); 4],
    dx: [[f32; 3]; 4],
    dy: [[f32; 3]; 4],
    n: f32,
) -> [f32; 4] {
    // Per lane, the face's axes picked out (scalar), then the arithmetic four wide.
    let mut ma = [0.0f32; 4];
    let mut sc = [0.0f32; 4];
    let mut tc = [0.0f32; 4];
    let mut d = [[0.0f32; 4]; 6];
    for l in 0..4 {
        let (face, a, s, t) = sel[l];
        let (m, ms, si, ss, ti, ts) = face_axes(face);
        (ma[l], sc[l], tc[l]) = (a, s, t);
        let (x, y) = (dx[l], dy[l]);
        [d[0][l], d[1][l], d[2][l]] = [ms * x[m], ss * x[si], ts * x[ti]];
        [d[3][l], d[4][l], d[5][l]] = [ms * y[m], ss * y[si], ts * y[ti]];
    }
    let r: [f32; 4] = std::array::from_fn(|l| cube_lod_scale(ma[l], sc[l], tc[l], std::array::from_fn(|k| d[k][l]), n));
    crate::texture::log2_x4(r).map(|v| 0.5 * v)
}

#[cfg(all(test, feature = "backend"))]
mod tests {
    use super::*;

    /// The four-wide rule is the per-lane rule, bit for bit, on every face, at ties, on degenerate
    /// directions and derivatives.
    #[test]
    fn cube_lod_x4_is_cube_lod() {
        let mut seed = 0x9e37_79b9_u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            match seed % 16 {
                0 => 0.0,
                1 => -0.0,
                2 => 1.0,
                3 => -1.0,
                4 => f32::NAN,
                5 => f32::INFINITY,
                6 => 1e-30,
                _ => (seed >> 8) as f32 / (1 << 23) as f32 * 4.0 - 2.0,
            }
        };
        for _ in 0..20000 {
            let dirs: [Vec3; 4] = std::array::from_fn(|_| Vec3::new(next(), next(), next()));
            let dx: [[f32; 3]; 4] = std::array::from_fn(|_| [next(), next(), next()].map(|v| v * 0.01));
            let dy: [[f32; 3]; 4] = std::array::from_fn(|_| [next(), next(), next()].map(|v| v * 0.01));
            let n = 256.0;
            let got = cube_lod_x4(dirs.map(select_face), dx, dy, n);
            for l in 0..4 {
                let want = cube_lod(dirs[l], dx[l], dy[l], n);
                assert_eq!(got[l].to_bits(), want.to_bits(), "{:?} {:?} {:?}", dirs[l], dx[l], dy[l]);
            }
        }
    }
}
