//! Bilinear cube sampling of many directions at once, in structure-of-arrays form: each step is a
//! loop over the lanes with no branches, which the compiler turns into SIMD instructions of the width
//! the CPU offers. Every lane does the IEEE operations of [`CubeMap::sample_linear`] in the same
//! order (selects in place of branches, never a different formula), so the values are the same bit
//! for bit; lanes whose taps leave their face take the scalar path itself (docs/DESIGN.md §3, §7).

use glam::{Vec3, Vec4};

use super::CubeMap;
use crate::pipeline::target::TextureFormat;

/// The most lanes one call takes: a batch of quads.
pub const MAX_LANES: usize = 4 * crate::pipeline::shader::MAX_BATCH_QUADS;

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

/// [`crate::math::floor`] without branches: the same value for every input.
#[inline(always)]
fn floor_lane(x: f32) -> f32 {
    let small = x.abs() < 8_388_608.0;
    // SAFETY: 0 or a value below 2^23 in magnitude: finite and in i32's range (so no saturating
    // conversion, which does not vectorise well).
    let t = unsafe { (if small { x } else { 0.0 }).to_int_unchecked::<i32>() } as f32;
    let t = if t > x { t - 1.0 } else { t };
    if small && x != 0.0 {
        t
    } else {
        x
    }
}

impl CubeMap {
    /// `sample_linear` of every lane of `dirs`, into `out[..dirs.len]`, at the SIMD width of
    /// [`crate::simd::level`].
    pub fn sample_linear_lanes(&self, dirs: &Lanes3, out: &mut [[f32; 4]]) {
        crate::simd::dispatch!(self.sample_linear_lanes_impl(dirs, out))
    }

    #[inline(always)]
    fn sample_linear_lanes_impl(&self, dirs: &Lanes3, out: &mut [[f32; 4]]) {
        let nf = self.size as f32;
        let last = (self.size - 1) as f32;
        // 1. Face, weights and first tap of every lane (all MAX_LANES: a fixed trip count without a
        //    remainder loop; unused lanes compute on zeros and are never read).
        let mut face = [0u32; MAX_LANES];
        let mut a = [0f32; MAX_LANES];
        let mut b = [0f32; MAX_LANES];
        let mut i0 = [0i32; MAX_LANES];
        let mut j0 = [0i32; MAX_LANES];
        for k in 0..MAX_LANES {
            let (x, y, z) = (dirs.x[k], dirs.y[k], dirs.z[k]);
            let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
            // select_face's three cases as selects.
            let zmaj = az >= ax && az >= ay;
            let ymaj = !zmaj && ay >= ax;
            let ma = if zmaj {
                az
            } else if ymaj {
                ay
            } else {
                ax
            };
            let sc = if zmaj {
                if z < 0.0 {
                    -x
                } else {
                    x
                }
            } else if ymaj {
                x
            } else if x < 0.0 {
                z
            } else {
                -z
            };
            let tc = if zmaj {
                -y
            } else if ymaj {
                if y < 0.0 {
                    -z
                } else {
                    z
                }
            } else {
                -y
            };
            let negative = if zmaj {
                z < 0.0
            } else if ymaj {
                y < 0.0
            } else {
                x < 0.0
            };
            let axis = if zmaj {
                4
            } else if ymaj {
                2
            } else {
                0
            };
            face[k] = axis + u32::from(negative);
            let s = (sc / ma) * 0.5 + 0.5;
            let t = (tc / ma) * 0.5 + 0.5;
            let u = s * nf - 0.5;
            let v = t * nf - 0.5;
            let fu = floor_lane(u);
            let fv = floor_lane(v);
            // filter_weight: a NaN or negative weight reads as 0.
            let wa = u - fu;
            let wb = v - fv;
            a[k] = if wa >= 0.0 { wa } else { 0.0 };
            b[k] = if wb >= 0.0 { wb } else { 0.0 };
            // The scalar path clamps the integer to [-1, N - 1]; clamping the float first gives the
            // same integer for every finite value, and NaN (-1 here, 0 there) lands outside the face
            // either way, on the scalar path.
            // SAFETY: clamped to [-1, N - 1] (max and min return the other operand for NaN), so
            // the value is finite and in i32's range.
            i0[k] = unsafe { fu.max(-1.0).min(last).to_int_unchecked::<i32>() };
            // SAFETY: as above.
            j0[k] = unsafe { fv.max(-1.0).min(last).to_int_unchecked::<i32>() };
        }
        // 2. Per lane: the four taps of a lane that stays on its face, filtered four channels at a
        //    time as the scalar path does; the others (face edges and corners, a few lanes in a
        //    frame) on the scalar path itself. One loop per storage, so no lane asks which.
        use crate::texture::{srgb8_to_linear as srgb, unorm8_to_f32 as unorm};
        match &self.faces {
            // SAFETY (each closure): filter_lanes reads only indices inside the face.
            super::Faces::Eight(faces) if self.format == TextureFormat::Rgba8UnormSrgb => {
                self.filter_lanes(dirs, out, &face, &i0, &j0, &a, &b, |f, idx| {
                    let c = unsafe { *faces[f].get_unchecked(idx) };
                    [srgb(c[0]), srgb(c[1]), srgb(c[2]), unorm(c[3])]
                })
            }
            super::Faces::Eight(faces) => self.filter_lanes(dirs, out, &face, &i0, &j0, &a, &b, |f, idx| {
                let c = unsafe { *faces[f].get_unchecked(idx) };
                [unorm(c[0]), unorm(c[1]), unorm(c[2]), unorm(c[3])]
            }),
            super::Faces::Float(faces) => {
                self.filter_lanes(dirs, out, &face, &i0, &j0, &a, &b, |f, idx| unsafe { *faces[f].get_unchecked(idx) })
            }
        }
    }

    /// Step 2 of the lane kernel over one storage: `tap(face, idx)` reads a texel known to be inside
    /// its face.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn filter_lanes(
        &self,
        dirs: &Lanes3,
        out: &mut [[f32; 4]],
        face: &[u32; MAX_LANES],
        i0: &[i32; MAX_LANES],
        j0: &[i32; MAX_LANES],
        a: &[f32; MAX_LANES],
        b: &[f32; MAX_LANES],
        tap: impl Fn(usize, usize) -> [f32; 4],
    ) {
        let size = self.size as i32;
        for k in 0..dirs.len {
            let (i, j) = (i0[k], j0[k]);
            out[k] = if i >= 0 && j >= 0 && i + 1 < size && j + 1 < size {
                let f = face[k] as usize;
                let row0 = j as usize * self.size as usize + i as usize;
                let row1 = row0 + self.size as usize;
                // 0 <= i, j and i + 1, j + 1 < N: every tap is inside the N x N face.
                let (t00, t10) = (Vec4::from_array(tap(f, row0)), Vec4::from_array(tap(f, row0 + 1)));
                let (t01, t11) = (Vec4::from_array(tap(f, row1)), Vec4::from_array(tap(f, row1 + 1)));
                let lerp = |x: Vec4, y: Vec4, w: f32| x + (y - x) * w;
                lerp(lerp(t00, t10, a[k]), lerp(t01, t11, a[k]), b[k]).to_array()
            } else {
                self.sample_linear(dirs.get(k))
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::target::TextureFormat;

    #[test]
    fn floor_lane_is_floor_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
        ];
        let mut seed = 0x1234_5678u32;
        let more = (0..100_000).map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            f32::from_bits(seed)
        });
        for x in specials.into_iter().chain(more) {
            assert_eq!(floor_lane(x).to_bits(), crate::math::floor(x).to_bits(), "{x:e}");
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
            let mut out = [[0.0; 4]; MAX_LANES];
            // Each width the CPU has (compiled in directly, so other tests' levels do not matter).
            cube.sample_linear_lanes_impl(&lanes, &mut out);
            let mut all = vec![("sse2", out)];
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn avx2(c: &CubeMap, l: &Lanes3, o: &mut [[f32; 4]]) {
                    c.sample_linear_lanes_impl(l, o);
                }
                #[target_feature(enable = "avx512f")]
                unsafe fn avx512(c: &CubeMap, l: &Lanes3, o: &mut [[f32; 4]]) {
                    c.sample_linear_lanes_impl(l, o);
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2.
                    unsafe { avx2(cube, &lanes, &mut out) };
                    all.push(("avx2", out));
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has AVX-512F.
                    unsafe { avx512(cube, &lanes, &mut out) };
                    all.push(("avx512", out));
                }
            }
            for (k, d) in chunk.iter().enumerate() {
                let want = cube.sample_linear(Vec3::from_array(*d));
                for (name, out) in &all {
                    assert_eq!(out[k].map(f32::to_bits), want.map(f32::to_bits), "{name} {}: {d:?}", cube.format());
                }
            }
        }
    }
}
