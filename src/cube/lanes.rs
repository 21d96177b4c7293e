//! Bilinear cube sampling of many directions at once, in structure-of-arrays form: each step is a
//! loop over the lanes with no branches, which the compiler turns into SIMD instructions of the width
//! the CPU offers. Every lane does the IEEE operations of [`CubeMap::sample_linear`] in the same
//! order (selects in place of branches, never a different formula), so the values are the same bit
//! for bit; lanes whose taps leave their face take the scalar path itself (docs/DESIGN.md §3, §7).
//!
//! Three steps: the face, weights and first tap of every lane (a lane loop); the four taps read and
//! filtered (`cube::gather`: gathers on AVX2 and AVX-512, a plain loop elsewhere); the lanes whose
//! taps leave the face sampled again by `sample_linear` itself.

use glam::Vec3;

use super::face::select_face_lane;
use super::gather::{filter_taps, Taps, LANE_CHUNK};
use super::CubeMap;
use crate::math::floor_lane_at;

/// The most lanes one call takes: a batch of quads.
pub const MAX_LANES: usize = crate::pipeline::shader::MAX_BATCH_LANES;

pub use crate::pipeline::shader::ColorLanes;

/// Directions, one array per component.
#[derive(Clone, Copy)]
pub struct Lanes3 {
    /// How many lanes are in use.
    pub len: usize,
    /// x of each lane.
    pub x: [f32; MAX_LANES],
    /// y of each lane.
    pub y: [f32; MAX_LANES],
    /// z of each lane.
    pub z: [f32; MAX_LANES],
}

impl Lanes3 {
    /// No lanes.
    #[must_use]
    pub fn new() -> Self {
        Self { len: 0, x: [0.0; MAX_LANES], y: [0.0; MAX_LANES], z: [0.0; MAX_LANES] }
    }

    /// The first `len` lanes of three component arrays.
    #[must_use]
    pub fn from_slices(len: usize, x: &[f32; MAX_LANES], y: &[f32; MAX_LANES], z: &[f32; MAX_LANES]) -> Self {
        Self { len, x: *x, y: *y, z: *z }
    }

    /// Adds a lane.
    ///
    /// # Panics
    /// When all [`MAX_LANES`] are in use.
    #[inline]
    pub fn push(&mut self, d: [f32; 3]) {
        let k = self.len;
        (self.x[k], self.y[k], self.z[k]) = (d[0], d[1], d[2]);
        self.len += 1;
    }

    /// Lane `k` as a vector.
    #[inline]
    #[must_use]
    pub fn get(&self, k: usize) -> Vec3 {
        Vec3::new(self.x[k], self.y[k], self.z[k])
    }

    /// Every lane turned by `m` (`math::rotate3`'s order).
    #[must_use]
    pub fn rotated(&self, m: &glam::Mat3) -> Self {
        let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
        let mut out = *self;
        for k in 0..self.len {
            let (x, y, z) = (self.x[k], self.y[k], self.z[k]);
            out.x[k] = a.x * x + b.x * y + c.x * z;
            out.y[k] = a.y * x + b.y * y + c.y * z;
            out.z[k] = a.z * x + b.z * y + c.z * z;
        }
        out
    }
}

impl Default for Lanes3 {
    fn default() -> Self {
        Self::new()
    }
}

impl CubeMap {
    /// `sample_linear` of every lane of `dirs`, into `out[c][..dirs.len]`, at the SIMD width of
    /// [`crate::simd::level`].
    pub fn sample_linear_lanes(&self, dirs: &Lanes3, out: &mut ColorLanes) {
        self.sample_linear_lanes_at(crate::simd::level(), dirs, out);
    }

    /// [`sample_linear_lanes`](Self::sample_linear_lanes) at `level` (one the CPU has).
    pub(crate) fn sample_linear_lanes_at(&self, level: crate::simd::Level, dirs: &Lanes3, out: &mut ColorLanes) {
        self.sample_linear_components(level, dirs.len, [&dirs.x, &dirs.y, &dirs.z], out);
    }

    /// [`sample_linear_lanes_at`](Self::sample_linear_lanes_at) of the first `len` lanes of three
    /// component arrays (a shader's varyings, read in place).
    pub(crate) fn sample_linear_components(
        &self,
        level: crate::simd::Level,
        len: usize,
        dirs: [&[f32; MAX_LANES]; 3],
        out: &mut ColorLanes,
    ) {
        assert!(level.available(), "{level:?} on a CPU without it");
        let n = len.next_multiple_of(LANE_CHUNK).min(MAX_LANES);
        // Each thread's step-1 scratch, kept: a call then clears none of its 3 KiB (step 1 writes
        // every lane the others read).
        thread_local! {
            static TAPS: std::cell::RefCell<Taps> = const { std::cell::RefCell::new(Taps::new()) };
        }
        TAPS.with_borrow_mut(|taps| {
            if level.rounds() {
                crate::simd::dispatch!(@ level, self.setup_lanes::<true>(dirs, n, taps));
            } else {
                crate::simd::dispatch!(@ level, self.setup_lanes::<false>(dirs, n, taps));
            }
            filter_taps(self, taps, n, out, level);
            self.fix_edge_lanes(taps, len, dirs, out);
        });
    }

    /// Step 3: the lanes whose taps leave the face (edges and corners: a few in a frame) on the
    /// scalar path, found 16 lanes at a time.
    fn fix_edge_lanes(&self, taps: &Taps, len: usize, dirs: [&[f32; MAX_LANES]; 3], out: &mut ColorLanes) {
        for (c, chunk) in taps.inside[..len].chunks(LANE_CHUNK).enumerate() {
            if chunk.iter().fold(true, |all, &inside| all & inside) {
                continue;
            }
            for (i, _) in chunk.iter().enumerate().filter(|(_, &inside)| !inside) {
                let k = c * LANE_CHUNK + i;
                let c = self.sample_linear(Vec3::new(dirs[0][k], dirs[1][k], dirs[2][k]));
                (0..4).for_each(|ch| out[ch][k] = c[ch]);
            }
        }
    }

    /// Step 1, over the first `n` lanes: each lane's face, weights and first tap, and whether all
    /// four taps lie on its face; `taps.first` is 0 for a lane whose taps do not (so every index
    /// read is in the storage).
    #[inline(always)]
    fn setup_lanes<const ROUNDS: bool>(&self, [dx, dy, dz]: [&[f32; MAX_LANES]; 3], n: usize, taps: &mut Taps) {
        let nf = self.size as f32;
        let last = (self.size - 1) as f32;
        let size = self.size as i32;
        let face_len = size * size;
        for k in 0..n.min(MAX_LANES) {
            let (x, y, z) = (dx[k], dy[k], dz[k]);
            let (face, ma, sc, tc) = select_face_lane(x, y, z);
            let s = (sc / ma) * 0.5 + 0.5;
            let t = (tc / ma) * 0.5 + 0.5;
            let u = s * nf - 0.5;
            let v = t * nf - 0.5;
            let fu = floor_lane_at::<ROUNDS>(u);
            let fv = floor_lane_at::<ROUNDS>(v);
            // filter_weight: a NaN or negative weight reads as 0.
            let wa = u - fu;
            let wb = v - fv;
            taps.a[k] = if wa >= 0.0 { wa } else { 0.0 };
            taps.b[k] = if wb >= 0.0 { wb } else { 0.0 };
            // The scalar path clamps the integer to [-1, N - 1]; clamping the float first gives the
            // same integer for every finite value, and NaN (-1 here, 0 there) lands outside the face
            // either way, on the scalar path.
            // SAFETY: clamped to [-1, N - 1] (max and min return the other operand for NaN), so
            // the value is finite and in i32's range.
            let i = unsafe { fu.max(-1.0).min(last).to_int_unchecked::<i32>() };
            // SAFETY: as above.
            let j = unsafe { fv.max(-1.0).min(last).to_int_unchecked::<i32>() };
            let inside = (i >= 0) & (j >= 0) & (i + 1 < size) & (j + 1 < size);
            taps.inside[k] = inside;
            taps.row[k] = face * size + j;
            taps.col[k] = i;
            // At most 6 * 8192^2 + 8193: within i32 (MAX_FACE_SIZE).
            taps.first[k] = if inside { face * face_len + j * size + i } else { 0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::target::TextureFormat;
    use crate::simd::Level;

    /// Lanes as a frame has them, 8 x 2 pixels of nearby directions, at spacings that put their
    /// taps in a 4 x 4 window, an 8 x 4 one and neither (the AVX-512 kernel's three ways; AVX2's
    /// 3 x 8 window kept across lanes moving either way through a face), across face edges and
    /// across the rows where one face's storage follows another's: every lane gives
    /// `sample_linear`'s bits.
    #[test]
    fn neighbouring_lanes_sample_exactly_as_the_scalar_path() {
        let mut seed = 0x2545_f491u32;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed >> 8) as f32 / 16_777_216.0
        };
        // (9, 39, 40, 48 and 73: rows of one segment of 9 texels, a last slot of 7 (too short for
        // a window) and of exactly 8 or 16 (AVX2's and AVX-512's windows), and slots reaching into
        // the next segment.)
        for size in [4u32, 5, 8, 9, 32, 39, 40, 48, 73] {
            for format in [TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba8Unorm] {
                let cube = CubeMap::try_from_fn(size, format, |f, x, y| {
                    let h = (f.index() as u32 * 7919 + x * 104_729 + y * 1_299_709) % 251;
                    [
                        h as f32 / 250.0,
                        (x + y) as f32 / (2 * size) as f32,
                        0.3,
                        if h.is_multiple_of(3) { 1.0 } else { 0.5 },
                    ]
                })
                .unwrap();
                for k in 0..400 {
                    // Texels between neighbouring pixels: 4 x 4 fits below about 0.4, 8 x 4 below
                    // about 0.9 (8 pixels span 7 steps).
                    let step = [0.1, 0.3, 0.45, 0.8, 0.95, 2.0][k % 6] * 2.0 / size as f32;
                    let (x0, y0) = (rnd() * 2.0 - 1.0, rnd() * 2.0 - 1.0);
                    let turn = rnd() * 0.5;
                    let mut lanes = Lanes3::new();
                    for lane in 0..MAX_LANES {
                        let (q, i) = ((lane % 16) / 4, lane % 4);
                        let (px, py) = ((2 * q + (i & 1)) as f32, (i >> 1) as f32 + (lane / 16) as f32 * 2.0);
                        let (sx, sy) = (px * step, py * step);
                        let (x, y) = (x0 + sx - sy * turn, y0 + sy + sx * turn);
                        // On +Z mostly; every third chunk on -Y's last rows and -Z's first (which
                        // follow each other in storage), every fifth across +Z's edges, every
                        // seventh on -Z's last rows (the storage's last).
                        let d = match (k % 3, k % 5) {
                            _ if k % 7 == 0 => [x * 0.2, -1.0 + step * 0.3 * (py + 1.0), -1.0],
                            (0, _) if lane % 2 == 0 => [x, -1.0, 1.0 - step * 0.5 * (py + 1.0)],
                            (0, _) => [-x, -1.0 + step * 0.5 * (py + 1.0), -1.0],
                            (_, 0) => [x * 1.5, y * 1.5, 1.0],
                            _ => [x, y, 1.0],
                        };
                        lanes.push(d);
                    }
                    let want: Vec<[u32; 4]> =
                        (0..MAX_LANES).map(|l| cube.sample_linear(lanes.get(l)).map(f32::to_bits)).collect();
                    for level in crate::simd::levels_under_test().into_iter().filter(|&l| l != Level::Reference) {
                        let mut out = [[f32::NAN; MAX_LANES]; 4];
                        cube.sample_linear_lanes_at(level, &lanes, &mut out);
                        for (l, want) in want.iter().enumerate() {
                            let got = [out[0][l], out[1][l], out[2][l], out[3][l]].map(f32::to_bits);
                            assert_eq!(
                                &got,
                                want,
                                "{level:?} {format} size {size} step {step} lane {l}: {:?}",
                                lanes.get(l)
                            );
                        }
                    }
                }
            }
        }
    }

    /// Every lane gives `sample_linear`'s bits: directions near and on face edges, corners, zero,
    /// NaN and huge components included.
    #[test]
    fn lanes_sample_exactly_as_the_scalar_path() {
        // Every storage: 8-bit codes decoded as sRGB or unorm, and float values.
        let cubes =
            [TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba8Unorm, TextureFormat::Rgba16Float].map(|format| {
                CubeMap::try_from_fn(5, format, |f, x, y| {
                    [
                        f.index() as f32 * 0.1 + x as f32 * 0.03,
                        y as f32 * 0.07,
                        (x * y) as f32 * 0.01,
                        0.5 + x as f32 * 0.1,
                    ]
                })
                .unwrap()
            });
        // And channels that hold one code everywhere (an opaque alpha, a flat green), which the
        // AVX-512 kernel filters without gathers.
        let flat = CubeMap::try_from_fn(16, TextureFormat::Rgba8UnormSrgb, |f, x, _| {
            [f.index() as f32 * 0.1 + x as f32 * 0.03, 0.5, 0.02 * x as f32, 1.0]
        })
        .unwrap();
        let cubes: Vec<CubeMap> = cubes.into_iter().chain([flat]).collect();
        let mut seed = 0x9e37_79b9u32;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed >> 8) as f32 / 16_777_216.0 * 2.0 - 1.0
        };
        let mut dirs = Vec::new();
        for k in 0..20_000 {
            let mut d = [rnd(), rnd(), rnd()];
            // Push some onto face edges and corners.
            match k % 5 {
                0 => d[1] = d[0],
                1 => (d[1], d[2]) = (d[0], -d[0]),
                _ => {}
            }
            dirs.push(d);
        }
        dirs.extend([[0.0; 3], [f32::NAN, 1.0, 0.0], [1e30, -1e30, 1.0], [1.0, 1.0, 1.0], [-1.0, 0.0, -0.0]]);
        for (cube, chunk) in cubes.iter().flat_map(|c| dirs.chunks(MAX_LANES).map(move |d| (c, d))) {
            let mut lanes = Lanes3::new();
            chunk.iter().for_each(|&d| lanes.push(d));
            // Each width the CPU has, chosen per call (so other tests' levels do not matter).
            let all: Vec<(Level, ColorLanes)> = crate::simd::levels_under_test()
                .into_iter()
                .filter(|&l| l != Level::Reference)
                .map(|level| {
                    let mut out = [[f32::NAN; MAX_LANES]; 4];
                    cube.sample_linear_lanes_at(level, &lanes, &mut out);
                    (level, out)
                })
                .collect();
            for (k, d) in chunk.iter().enumerate() {
                let want = cube.sample_linear(Vec3::from_array(*d));
                for (level, out) in &all {
                    let got = [out[0][k], out[1][k], out[2][k], out[3][k]];
                    assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "{level:?} {}: {d:?}", cube.format());
                }
            }
        }
    }
}
