//! Hulls of rectangles of a cube map's texels at the cost of their border: each level's faces as
//! 8 x 8 blocks, each block's hull built on first use. A coarse precision profile (or a huge
//! derivative) gives a lookup a footprint of a whole face; without these its verdict read every
//! texel under it, per pixel (docs/DESIGN.md §11.2).

use std::sync::OnceLock;

use super::cube::CubeTexels;
use super::lookup::{hull, Range4, EMPTY};
use crate::cube::CubeFace;

/// A block's side in texels.
const BLOCK: u32 = 8;

/// `inner`'s texels, with block hulls for [`CubeTexels::rect_hull`].
pub(crate) struct Blocked<'a> {
    inner: &'a dyn CubeTexels,
    /// Per level and face, per block (row-major), its hull, or `None` where a texel of it is not
    /// finite.
    blocks: Vec<[OnceLock<Vec<Option<Range4>>>; 6]>,
    /// Per level, the hull of all its texels (built on first use).
    levels: Vec<OnceLock<Option<Range4>>>,
}

impl<'a> Blocked<'a> {
    pub fn new(inner: &'a dyn CubeTexels) -> Self {
        let n = inner.levels();
        Self {
            inner,
            blocks: (0..n).map(|_| Default::default()).collect(),
            levels: (0..n).map(|_| OnceLock::new()).collect(),
        }
    }

    /// Level `k`'s blocks per row, and its blocks of `face`.
    fn blocks(&self, k: usize, face: CubeFace) -> (u32, &[Option<Range4>]) {
        let n = self.inner.size(k);
        let per_row = n.div_ceil(BLOCK);
        let blocks = self.blocks[k][face.index()].get_or_init(|| {
            (0..per_row * per_row)
                .map(|b| {
                    let (x0, y0) = ((b % per_row) * BLOCK, (b / per_row) * BLOCK);
                    let end = |a: u32| (a + BLOCK).min(n) - 1;
                    self.inner.rect_hull(k, face, [x0, end(x0)], [y0, end(y0)])
                })
                .collect()
        });
        (per_row, blocks)
    }
}

impl CubeTexels for Blocked<'_> {
    fn levels(&self) -> usize {
        self.inner.levels()
    }
    fn size(&self, k: usize) -> u32 {
        self.inner.size(k)
    }
    fn texel(&self, k: usize, face: CubeFace, x: u32, y: u32) -> Range4 {
        self.inner.texel(k, face, x, y)
    }
    fn interior_cell(&self, k: usize, face: CubeFace, xy: [u32; 2], a: [f64; 2], b: [f64; 2]) -> Range4 {
        self.inner.interior_cell(k, face, xy, a, b)
    }

    /// Built once per level, from the faces' blocks.
    fn level_hull(&self, k: usize) -> Option<Range4> {
        *self.levels[k].get_or_init(|| super::cube::faces_hull(self, k))
    }

    /// The blocks wholly inside the rectangle from their hulls, the texels around them one by
    /// one: the same hull as the texels', in reads that grow with the rectangle's border.
    fn rect_hull(&self, k: usize, face: CubeFace, [x0, x1]: [u32; 2], [y0, y1]: [u32; 2]) -> Option<Range4> {
        let n = self.inner.size(k);
        debug_assert!(x0 <= x1 && x1 < n && y0 <= y1 && y1 < n);
        // Blocks b with b * BLOCK >= lo and their last texel <= hi (a face's last block may be short).
        let whole = |lo: u32, hi: u32| {
            let first = lo.div_ceil(BLOCK);
            let last = if hi == n - 1 { (n - 1) / BLOCK } else { ((hi + 1) / BLOCK).wrapping_sub(1) };
            (first <= last && last != u32::MAX).then_some((first, last))
        };
        let (Some((bx0, bx1)), Some((by0, by1))) = (whole(x0, x1), whole(y0, y1)) else {
            return self.inner.rect_hull(k, face, [x0, x1], [y0, y1]);
        };
        let (per_row, blocks) = self.blocks(k, face);
        let mut out = EMPTY;
        for by in by0..=by1 {
            for bx in bx0..=bx1 {
                hull(&mut out, blocks[(by * per_row + bx) as usize].as_ref()?);
            }
        }
        // The blocks cover columns cx0..=cx1 and rows cy0..=cy1; the rest of the rectangle around.
        let (cx0, cx1) = (bx0 * BLOCK, ((bx1 + 1) * BLOCK).min(n) - 1);
        let (cy0, cy1) = (by0 * BLOCK, ((by1 + 1) * BLOCK).min(n) - 1);
        let mut around = |xs: [u32; 2], ys: [u32; 2]| {
            if xs[0] <= xs[1] && ys[0] <= ys[1] {
                hull(&mut out, &self.inner.rect_hull(k, face, xs, ys)?);
            }
            Some(())
        };
        if cy0 > y0 {
            around([x0, x1], [y0, cy0 - 1])?;
        }
        if cy1 < y1 {
            around([x0, x1], [cy1 + 1, y1])?;
        }
        if cx0 > x0 {
            around([x0, cx0 - 1], [cy0, cy1])?;
        }
        if cx1 < x1 {
            around([cx1 + 1, x1], [cy0, cy1])?;
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cube::CubeTexture;
    use crate::pipeline::target::TextureFormat;

    /// Every rectangle's hull (and `None` over a non-finite texel) is the texel loop's, on faces
    /// whose size is and is not a multiple of the block (9 and 17: a last block one texel wide, where
    /// a rectangle's strips around its blocks must stop at the face's edge), on every level.
    #[test]
    fn block_hulls_are_the_texels_hulls() {
        for size in [1u32, 7, 8, 9, 17, 21, 32] {
            let cube = crate::cube::CubeMap::try_from_fn(size, TextureFormat::Rgba32Float, |f, x, y| {
                let h = (f.index() as u32 * 7919 + x * 104_729 + y * 1_299_709) % 1009;
                let v = if h == 17 {
                    f32::NAN
                } else if h == 400 {
                    f32::INFINITY
                } else {
                    h as f32 / 1009.0
                };
                [v, (x + y) as f32, (x * y % 13) as f32, 1.0 - h as f32 / 2000.0]
            })
            .unwrap();
            let cube = CubeTexture::try_new(cube, 0).unwrap();
            let blocked = Blocked::new(&cube);
            let mut seed = 0x2545_f491u32;
            let mut rnd = |n: u32| {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                seed % n
            };
            for k in 0..cube.levels() {
                let n = cube.size(k);
                for _ in 0..300 {
                    let face = CubeFace::ALL[rnd(6) as usize];
                    let (xa, xb, ya, yb) = (rnd(n), rnd(n), rnd(n), rnd(n));
                    let (xs, ys) = ([xa.min(xb), xa.max(xb)], [ya.min(yb), ya.max(yb)]);
                    let want = (&cube as &dyn CubeTexels).rect_hull(k, face, xs, ys);
                    assert_eq!(
                        blocked.rect_hull(k, face, xs, ys),
                        want,
                        "size {size} level {k} {face:?} {xs:?} {ys:?}"
                    );
                }
                // The whole face, and one texel.
                let face = CubeFace::ALL[rnd(6) as usize];
                assert_eq!(
                    blocked.rect_hull(k, face, [0, n - 1], [0, n - 1]),
                    (&cube as &dyn CubeTexels).rect_hull(k, face, [0, n - 1], [0, n - 1])
                );
            }
        }
    }
}
