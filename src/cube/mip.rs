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

/// For each face: (major axis, its sign, sc's axis and sign, tc's axis and sign), the Vulkan table.
fn face_axes(face: CubeFace) -> (usize, f32, usize, f32, usize, f32) {
    match face {
        CubeFace::PositiveX => (0, 1.0, 2, -1.0, 1, -1.0),
        CubeFace::NegativeX => (0, -1.0, 2, 1.0, 1, -1.0),
        CubeFace::PositiveY => (1, 1.0, 0, 1.0, 2, 1.0),
        CubeFace::NegativeY => (1, -1.0, 0, 1.0, 2, -1.0),
        CubeFace::PositiveZ => (2, 1.0, 0, 1.0, 1, -1.0),
        CubeFace::NegativeZ => (2, -1.0, 0, -1.0, 1, -1.0),
    }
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
