//! Cube maps: six square faces in layer order +X, -X, +Y, -Y, +Z, -Z, sampled by direction.

mod container;
mod equirect;
mod face;
mod gather;
mod lanes;
mod layout;
mod mip;
mod procedural;
mod sample;
mod save;

pub use container::{container_bytes, probe_container, Container, ContainerInfo};
pub use equirect::{direction_to_equirect, equirect_to_direction, MAX_EQUIRECT_WIDTH};
pub use face::{direction_to_face, face_to_direction, resolve_texel, select_face, CubeFace};
#[cfg(feature = "backend")]
pub(crate) use face::{face_coords, select_face_lane};
pub use lanes::{ColorLanes, Lanes3, MAX_LANES};
pub use layout::{find_face_files, CubeLayout, FaceSource};
#[cfg(feature = "backend")]
pub(crate) use mip::cube_lod_scale;
pub use mip::CubeTexture;
#[cfg(feature = "backend")]
pub(crate) use mip::{cube_lod, cube_lod_x4};
pub use procedural::ProceduralSky;
pub use sample::nearest_texel;
pub use save::FileLayout;

use crate::error::{Error, Result};
use crate::pipeline::target::TextureFormat;

/// The largest face size accepted.
pub const MAX_FACE_SIZE: u32 = 8192;

/// A cube map. Texels are held as their format stores them: four 8-bit codes for the 8-bit formats
/// (decoded through the exact tables when sampled), the linear values for the float formats
/// (binary16 values widened exactly); filtering works on linear values as docs/DESIGN.md §1
/// requires.
#[derive(Clone)]
pub struct CubeMap {
    size: u32,
    format: TextureFormat,
    faces: Faces,
    /// Which texels under which format: a number no other cube map made in this process has
    /// (clones share it, having the same texels), so that values decoded from these texels and
    /// kept between calls (`gather::Decoded`) are found again only for them.
    id: u64,
}

impl PartialEq for CubeMap {
    fn eq(&self, other: &Self) -> bool {
        (self.size, self.format) == (other.size, other.format) && self.faces == other.faces
    }
}

/// A fresh [`CubeMap::id`]: never 0, which marks an empty slot.
fn next_id() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The six faces' storage, in layer order, one after the other (face `f` is texels
/// `f * N * N..(f + 1) * N * N`): one array, so that the lane kernel gathers taps of any face from
/// one base (docs/DESIGN.md §7).
#[derive(Clone, PartialEq)]
pub(crate) enum Faces {
    Eight(Vec<[u8; 4]>),
    Float(Vec<[f32; 4]>),
}

impl CubeMap {
    /// Builds a cube map from a function of (face, x, y) returning linear RGBA; each value is stored
    /// as `format` would hold it.
    pub fn try_from_fn(
        size: u32,
        format: TextureFormat,
        mut texel: impl FnMut(CubeFace, u32, u32) -> [f32; 4],
    ) -> Result<Self> {
        check_face_size(size)?;
        let n = size as usize * size as usize;
        let mut value = |k: usize| {
            let (face, i) = (CubeFace::ALL[k / n], (k % n) as u32);
            texel(face, i % size, i / size)
        };
        let faces = if format.is_unorm() {
            let texels = (0..6 * n).map(|k| format.encode8(value(k)));
            Faces::Eight(crate::limits::try_collect(6 * n, texels, "cube face texels")?)
        } else {
            let texels = (0..6 * n).map(|k| format.quantize(value(k)));
            Faces::Float(crate::limits::try_collect(6 * n, texels, "cube face texels")?)
        };
        Ok(Self { size, format, faces, id: next_id() })
    }

    /// [`try_from_fn`](Self::try_from_fn) with `texel` called from several threads, row by row:
    /// the same texels, as each is `texel`'s own value at its place (procedural skies).
    pub fn try_from_fn_par(
        size: u32,
        format: TextureFormat,
        texel: impl Fn(CubeFace, u32, u32) -> [f32; 4] + Sync,
    ) -> Result<Self> {
        use rayon::prelude::*;
        check_face_size(size)?;
        let (s, n) = (size as usize, 6 * size as usize * size as usize);
        // Row `r` of all six faces' rows: face r / size, row r % size.
        fn fill<T: Send>(out: &mut [T], s: usize, f: impl Fn(CubeFace, u32, u32) -> T + Sync) {
            out.par_chunks_mut(s).enumerate().for_each(|(r, row)| {
                let (face, y) = (CubeFace::ALL[r / s], (r % s) as u32);
                for (x, t) in row.iter_mut().enumerate() {
                    *t = f(face, x as u32, y);
                }
            });
        }
        let faces = if format.is_unorm() {
            let mut v = crate::limits::try_filled(n, [0u8; 4], "cube face texels")?;
            fill(&mut v, s, |face, x, y| format.encode8(texel(face, x, y)));
            Faces::Eight(v)
        } else {
            let mut v = crate::limits::try_filled(n, [0f32; 4], "cube face texels")?;
            fill(&mut v, s, |face, x, y| format.quantize(texel(face, x, y)));
            Faces::Float(v)
        };
        Ok(Self { size, format, faces, id: next_id() })
    }

    /// A cube map from six faces of linear texels already in `format`'s precision (mip levels):
    /// values of an 8-bit format are decoded codes, so encoding them gives those codes back.
    pub(crate) fn from_face_texels(size: u32, format: TextureFormat, faces: [Vec<[f32; 4]>; 6]) -> Self {
        let faces = if format.is_unorm() {
            Faces::Eight(faces.iter().flatten().map(|t| format.encode8(*t)).collect())
        } else {
            Faces::Float(faces.concat())
        };
        Self { size, format, faces, id: next_id() }
    }

    /// The same texels under `format`, a twin of this one's ([`TextureFormat::srgb_twin`]).
    pub(crate) fn viewed_as(self, format: TextureFormat) -> Self {
        debug_assert_eq!(self.format.srgb_twin(false), format.srgb_twin(false), "a twin of the same storage");
        // New decoded values: a new id.
        Self { format, id: next_id(), ..self }
    }

    /// Face width and height in texels.
    #[must_use]
    pub fn size(&self) -> u32 {
        self.size
    }

    /// The format its texels are held in.
    #[must_use]
    pub fn format(&self) -> TextureFormat {
        self.format
    }

    /// The stored texel `idx` (row-major) of face `face` (layer index), as its linear value.
    #[inline]
    pub(crate) fn tap(&self, face: usize, idx: usize) -> [f32; 4] {
        let k = face * self.face_len() + idx;
        match &self.faces {
            Faces::Eight(f) => self.format.decode8(f[k]),
            Faces::Float(f) => f[k],
        }
    }

    /// The stored (linear) texel (x, y) of `face`; row 0 is t = 0.
    ///
    /// # Panics
    /// When x or y is not below [`size`](Self::size).
    #[inline]
    #[must_use]
    pub fn texel(&self, face: CubeFace, x: u32, y: u32) -> [f32; 4] {
        assert!(x < self.size && y < self.size, "texel ({x}, {y}) outside a {} face", self.size);
        self.tap(face.index(), (y * self.size + x) as usize)
    }

    /// The 2 x 2 texels from (x, y) of `face` (00, 10, 01, 11), as [`texel`](Self::texel) gives
    /// each: one bounds check and one format dispatch for a bilinear cell's taps.
    ///
    /// # Panics
    /// When x + 1 or y + 1 is not below [`size`](Self::size).
    #[inline]
    #[must_use]
    pub fn cell_texels(&self, face: CubeFace, x: u32, y: u32) -> [[f32; 4]; 4] {
        assert!(x + 1 < self.size && y + 1 < self.size, "cell ({x}, {y}) outside a {} face", self.size);
        let s = self.size as usize;
        let k = face.index() * self.face_len() + y as usize * s + x as usize;
        let at = [k, k + 1, k + s, k + s + 1];
        // Written out, not `at.map`: the map's closure was not inlined, a call per tap on the
        // verdict's hottest path.
        match &self.faces {
            Faces::Eight(f) => {
                let d = |i: usize| self.format.decode8(f[i]);
                [d(at[0]), d(at[1]), d(at[2]), d(at[3])]
            }
            Faces::Float(f) => [f[at[0]], f[at[1]], f[at[2]], f[at[3]]],
        }
    }

    /// All texels of `face`, row-major, as linear values (a decoded copy for the 8-bit formats).
    #[must_use]
    pub fn face_texels(&self, face: CubeFace) -> std::borrow::Cow<'_, [[f32; 4]]> {
        let range = self.face_range(face);
        match &self.faces {
            Faces::Eight(f) => f[range].iter().map(|c| self.format.decode8(*c)).collect(),
            Faces::Float(f) => std::borrow::Cow::Borrowed(&f[range]),
        }
    }

    /// The texels of `face` as the format stores them (8-bit codes, or little-endian binary16 or
    /// binary32 per channel): what an upload or a container holds.
    #[must_use]
    pub fn face_bytes(&self, face: CubeFace) -> Vec<u8> {
        let range = self.face_range(face);
        match &self.faces {
            Faces::Eight(f) => f[range].as_flattened().to_vec(),
            Faces::Float(f) => crate::pipeline::target::texels_to_bytes(self.format, &f[range]),
        }
    }

    /// Texels in one face.
    #[inline]
    fn face_len(&self) -> usize {
        self.size as usize * self.size as usize
    }

    /// Where `face`'s texels lie in the storage.
    fn face_range(&self, face: CubeFace) -> std::ops::Range<usize> {
        let n = self.face_len();
        face.index() * n..(face.index() + 1) * n
    }
}

/// A face size the cube maps accept: `1..=MAX_FACE_SIZE`.
fn check_face_size(size: u32) -> Result<()> {
    if size == 0 || size > MAX_FACE_SIZE {
        return Err(Error::InvalidArgument(format!("cube face size {size} is outside 1..={MAX_FACE_SIZE}")));
    }
    Ok(())
}

impl std::fmt::Debug for CubeMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CubeMap").field("size", &self.size).field("format", &self.format).finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both builders take faces of 1..=MAX_FACE_SIZE texels and refuse 0 and one past it, naming
    /// the size, before they allocate.
    #[test]
    fn face_sizes_outside_the_range_are_refused() {
        let texel = |_: CubeFace, _: u32, _: u32| [0.5; 4];
        for size in [0, MAX_FACE_SIZE + 1] {
            for built in [
                CubeMap::try_from_fn(size, TextureFormat::Rgba8Unorm, texel),
                CubeMap::try_from_fn_par(size, TextureFormat::Rgba16Float, texel),
            ] {
                let Err(Error::InvalidArgument(m)) = built else { panic!("size {size} accepted") };
                assert!(m.contains(&format!("cube face size {size} is outside")), "{m}");
            }
        }
        assert_eq!(CubeMap::try_from_fn_par(1, TextureFormat::Rgba8Unorm, texel).unwrap().size(), 1);
    }

    /// A cell's taps in one call are the four texels, in every storage (unorm, sRGB, float), at
    /// every cell of faces of 2 and 5 texels.
    #[test]
    fn cell_texels_are_the_four_texels() {
        for format in [TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba16Float] {
            for size in [2, 5] {
                let cube = CubeMap::try_from_fn(size, format, |f, x, y| {
                    let h = (f.index() as u32 * 31 + x * 7 + y * 13) % 17;
                    [h as f32 / 16.0, x as f32 / 8.0, y as f32 / 8.0, 1.0 - h as f32 / 32.0]
                })
                .unwrap();
                for face in CubeFace::ALL {
                    for y in 0..size - 1 {
                        for x in 0..size - 1 {
                            let want =
                                [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)].map(|(x, y)| cube.texel(face, x, y));
                            assert_eq!(cube.cell_texels(face, x, y), want, "{format:?} {size} {face:?} ({x}, {y})");
                        }
                    }
                }
            }
        }
    }
}
