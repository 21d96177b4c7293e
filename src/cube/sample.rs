//! Filtering a cube map by direction (DESIGN 3): nearest, and bilinear across face edges with the
//! corner rule.

use glam::Vec3;
use serde::Deserialize;

use super::face::{direction_to_face, resolve_texel, CubeFace};
use super::CubeMap;

/// Texture filter (wgpu `FilterMode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterMode {
    Nearest,
    #[default]
    Linear,
}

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
        self.faces[face.index()][(j * self.size + i) as usize]
    }

    /// Bilinear: `u = s * N - 0.5`, `i0 = floor(u)`, `a = u - i0` (likewise v). Taps outside the face in
    /// one coordinate come from the adjacent face; a tap outside in both (a cube corner) is dropped and
    /// its weight split evenly among the other three (the D3D11 reference rule). Weighted taps are
    /// summed in the fixed order (i0, j0), (i1, j0), (i0, j1), (i1, j1).
    #[must_use]
    pub fn sample_linear(&self, dir: Vec3) -> [f32; 4] {
        let (face, s, t) = direction_to_face(dir);
        let size = self.size as i64;
        let n = self.size as f32;
        let u = s * n - 0.5;
        let v = t * n - 0.5;
        let fu = u.floor();
        let fv = v.floor();
        let a = u - fu;
        let b = v - fv;
        // s, t in [0, 1] put i0 in [-1, N - 1]; the clamp only matters for NaN and rounding.
        let i0 = (fu as i64).clamp(-1, size - 1);
        let j0 = (fv as i64).clamp(-1, size - 1);
        let mut w = [(1.0 - a) * (1.0 - b), a * (1.0 - b), (1.0 - a) * b, a * b];
        let taps = [(i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1)];

        let mut texels = [[0.0f32; 4]; 4];
        if i0 >= 0 && j0 >= 0 && i0 + 1 < size && j0 + 1 < size {
            let f = &self.faces[face.index()];
            for (k, &(i, j)) in taps.iter().enumerate() {
                texels[k] = f[(j * size + i) as usize];
            }
        } else {
            let mut corner = None;
            for (k, &(i, j)) in taps.iter().enumerate() {
                match resolve_texel(face, i, j, size) {
                    Some((f, x, y)) => texels[k] = self.faces[f.index()][(y * size + x) as usize],
                    None => corner = Some(k),
                }
            }
            if let Some(c) = corner {
                let share = w[c] / 3.0;
                w[c] = 0.0;
                for (k, wk) in w.iter_mut().enumerate() {
                    if k != c {
                        *wk += share;
                    }
                }
            }
        }
        std::array::from_fn(|c| texels[0][c] * w[0] + texels[1][c] * w[1] + texels[2][c] * w[2] + texels[3][c] * w[3])
    }
}

/// The texel a nearest sample of `dir` reads, as (face, x, y): what tests check samplers against.
#[must_use]
pub fn nearest_texel(dir: Vec3, size: u32) -> (CubeFace, u32, u32) {
    let (face, s, t) = direction_to_face(dir);
    let n = size as f32;
    let last = size as i64 - 1;
    let i = ((s * n).floor() as i64).clamp(0, last);
    let j = ((t * n).floor() as i64).clamp(0, last);
    (face, i as u32, j as u32)
}
