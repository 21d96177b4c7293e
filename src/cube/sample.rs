//! Filtering a cube map by direction (docs/DESIGN.md §3): nearest, and bilinear across face edges with the
//! corner rule.

use glam::{Vec3, Vec4};

use super::face::{direction_to_face, resolve_texel, CubeFace};
use super::CubeMap;
use crate::math::{filter_weight, floor};
use crate::texture::sampler::FilterMode;

impl CubeMap {
    /// Samples the map in direction `dir` (any length) with `filter`.
    #[inline]
    #[must_use]
    pub fn sample(&self, dir: Vec3, filter: FilterMode) -> [f32; 4] {
        match filter {
            FilterMode::Nearest => self.sample_nearest(dir),
            FilterMode::Linear => self.sample_linear(dir),
        }
    }

    /// Nearest: texel `floor(s * N)`, clamped to `[0, N - 1]` (NaN coordinates clamp to 0).
    #[must_use]
    pub fn sample_nearest(&self, dir: Vec3) -> [f32; 4] {
        let (face, i, j) = nearest_texel(dir, self.size);
        self.tap(face.index(), (j * self.size + i) as usize)
    }

    /// Bilinear: `u = s * N - 0.5`, `i0 = floor(u)`, `a = u - i0` (likewise v). Taps outside the face in
    /// one coordinate come from the adjacent face; a tap outside in both (a cube corner) is dropped and
    /// its weight split evenly among the other three (the D3D11 reference rule). The result is
    /// `lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)` with `lerp(x, y, w) = x + w * (y - x)`.
    #[must_use]
    pub fn sample_linear(&self, dir: Vec3) -> [f32; 4] {
        let (face, s, t) = direction_to_face(dir);
        let size = self.size as i64;
        let n = self.size as f32;
        let u = s * n - 0.5;
        let v = t * n - 0.5;
        let fu = floor(u);
        let fv = floor(v);
        let a = filter_weight(u, fu);
        let b = filter_weight(v, fv);
        // s, t in [0, 1] put i0 in [-1, N - 1]; the clamp only matters for NaN and rounding.
        let i0 = (fu as i64).clamp(-1, size - 1);
        let j0 = (fv as i64).clamp(-1, size - 1);
        let taps = [(i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1)];

        let mut t = [[0.0f32; 4]; 4];
        if i0 >= 0 && j0 >= 0 && i0 + 1 < size && j0 + 1 < size {
            // All four taps on this face: two adjacent pairs in two adjacent rows.
            let f = face.index();
            let row0 = j0 as usize * self.size as usize + i0 as usize;
            let row1 = row0 + self.size as usize;
            t = [self.tap(f, row0), self.tap(f, row0 + 1), self.tap(f, row1), self.tap(f, row1 + 1)];
        } else {
            let mut corner = None;
            for (k, &(i, j)) in taps.iter().enumerate() {
                match resolve_texel(face, i, j, size) {
                    Some((f, x, y)) => t[k] = self.tap(f.index(), (y * size + x) as usize),
                    None => corner = Some(k),
                }
            }
            if let Some(c) = corner {
                // Splitting the dropped tap's weight evenly among the other three is the same as
                // standing in their mean for it; written as an offset from one of them so that equal
                // taps give that value exactly.
                let [p, q, r] = [(c + 1) % 4, (c + 2) % 4, (c + 3) % 4].map(|k| t[k]);
                t[c] = std::array::from_fn(|ch| p[ch] + ((q[ch] - p[ch]) + (r[ch] - p[ch])) / 3.0);
            }
        }
        // Two lerps along s, one along t, per channel (as llvmpipe filters): lerp(x, y, w) = x + w * (y - x),
        // so a constant neighbourhood samples exactly constant.
        let [t00, t10, t01, t11] = t.map(Vec4::from_array);
        let lerp = |x: Vec4, y: Vec4, w: f32| x + (y - x) * w;
        lerp(lerp(t00, t10, a), lerp(t01, t11, a), b).to_array()
    }
}

/// The texel a nearest sample of `dir` reads, as (face, x, y): what tests check samplers against.
#[must_use]
pub fn nearest_texel(dir: Vec3, size: u32) -> (CubeFace, u32, u32) {
    let (face, s, t) = direction_to_face(dir);
    let n = size as f32;
    let last = size as i64 - 1;
    let i = (floor(s * n) as i64).clamp(0, last);
    let j = (floor(t * n) as i64).clamp(0, last);
    (face, i as u32, j as u32)
}
