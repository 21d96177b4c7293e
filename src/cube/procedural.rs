//! Built-in cube maps, computed per texel with only IEEE +, -, *, /, sqrt and floor, so they are the
//! same bytes everywhere: a daylight sky for the default scene, a night sky and clouds to layer
//! over it, two test patterns, and white noise for benchmarks.

use serde::Deserialize;

use super::face::face_to_direction;
use super::{CubeFace, CubeMap};
use crate::error::Result;
use crate::math::{dot3, floor, normalize3};
use crate::pipeline::target::TextureFormat;

/// A built-in cube map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProceduralSky {
    /// Blue sky fading to a pale horizon, a sun with a glow, a chequered ground below the horizon.
    Daylight,
    /// One colour per face (+X red, -X cyan, +Y green, -Y magenta, +Z blue, -Z yellow), a 4x4 chequer,
    /// and a white mark in each face's t = 0, s = 0 corner: orientation mistakes show at a glance.
    Debug,
    /// The normalised direction as colour (`d * 0.5 + 0.5`): continuous over every edge, so a seam or
    /// a wrong neighbour face shows as a step.
    Direction,
    /// A night sky: deep blue brightening towards the horizon, scattered stars (a layer to cross-fade
    /// a day sky into).
    Night,
    /// White clouds with straight alpha over a clear (alpha 0) sky and ground: a layer to draw over
    /// a backdrop with `mode = "over"`.
    Clouds,
    /// White noise: each texel's four channels (alpha too) from a hash of its face and position, so
    /// neighbouring texels almost never share a code. The worst case for a sampler's shortcuts
    /// (one decode for a flat window, say): `benches/scenes/sky_1080p_noise.toml` times it.
    Noise,
}

type Rgb = [f32; 3];

fn mix(a: Rgb, b: Rgb, k: f32) -> Rgb {
    [a[0] + (b[0] - a[0]) * k, a[1] + (b[1] - a[1]) * k, a[2] + (b[2] - a[2]) * k]
}

fn daylight(d: glam::Vec3) -> Rgb {
    const HORIZON: Rgb = [0.78, 0.86, 0.95];
    const ZENITH: Rgb = [0.12, 0.32, 0.74];
    const GROUND_A: Rgb = [0.26, 0.24, 0.2];
    const GROUND_B: Rgb = [0.34, 0.31, 0.25];
    const GROUND_HAZE: Rgb = [0.55, 0.56, 0.55];
    let y = d.y;
    let mut c = if y >= 0.0 {
        mix(HORIZON, ZENITH, y.sqrt())
    } else {
        // Chequer on the plane y = -1, fading into haze towards the horizon.
        let k = 1.0 / -y;
        let px = (d.x * k).clamp(-1.0e6, 1.0e6);
        let pz = (d.z * k).clamp(-1.0e6, 1.0e6);
        let cell = floor(px) + floor(pz);
        let odd = cell - 2.0 * floor(cell * 0.5) != 0.0;
        let ground = if odd { GROUND_B } else { GROUND_A };
        mix(GROUND_HAZE, ground, (-y * 3.0).min(1.0))
    };
    let sun = normalize3(glam::Vec3::new(0.5, 0.26, -0.83));
    let cos = dot3(d, sun).max(0.0);
    let mut glow = cos;
    for _ in 0..6 {
        glow *= glow; // cos^64
    }
    let disc = if cos > 0.9993 { 1.0 } else { 0.0 };
    for (i, s) in [1.0f32, 0.9, 0.7].iter().enumerate() {
        c[i] = (c[i] + s * (0.5 * glow + disc)).min(1.0);
    }
    c
}

/// A hash of an integer lattice point to [0, 1): integer arithmetic only, the same everywhere.
fn hash(i: i32, j: i32, seed: u32) -> f32 {
    let mut h = (i as u32).wrapping_mul(0x8da6_b343) ^ (j as u32).wrapping_mul(0xd816_3841) ^ seed;
    h ^= h >> 13;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 16;
    (h >> 8) as f32 / 16_777_216.0
}

/// Value noise: the lattice's hashes blended with the smoothstep polynomial.
fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let (fx, fy) = (floor(x), floor(y));
    let (i, j) = (fx as i32, fy as i32);
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let (u, v) = (smooth(x - fx), smooth(y - fy));
    let row = |j: i32| {
        let a = hash(i, j, seed);
        a + (hash(i + 1, j, seed) - a) * u
    };
    let a = row(j);
    a + (row(j + 1) - a) * v
}

fn night(face: CubeFace, x: u32, y: u32, d: glam::Vec3) -> Rgb {
    const HIGH: Rgb = [0.004, 0.006, 0.02];
    const LOW: Rgb = [0.03, 0.045, 0.1];
    let c = mix(LOW, HIGH, d.y.max(0.0).sqrt());
    // A star on about one texel in 400 of the sky, its brightness from a second hash.
    let k = face.index() as u32;
    if d.y > 0.0 && hash(x as i32, y as i32, 0x5eed_0000 + k) > 0.9975 {
        let b = 0.5 + 0.5 * hash(x as i32, y as i32, 0x0b12_0000 + k);
        return [b, b, b * 0.95];
    }
    c
}

/// Clouds on the plane y = 1 seen from the origin: two octaves of value noise above a threshold,
/// thinning towards the horizon.
fn clouds(d: glam::Vec3) -> [f32; 4] {
    if d.y <= 0.02 {
        return [1.0, 1.0, 1.0, 0.0];
    }
    let k = 1.0 / d.y;
    let (px, pz) = ((d.x * k).clamp(-1.0e4, 1.0e4) * 1.5, (d.z * k).clamp(-1.0e4, 1.0e4) * 1.5);
    let n = 0.65 * value_noise(px, pz, 1) + 0.35 * value_noise(px * 2.7 + 11.0, pz * 2.7 + 5.0, 2);
    let a = ((n - 0.48) * 4.0).clamp(0.0, 1.0) * ((d.y - 0.02) * 5.0).min(1.0);
    let shade = 0.82 + 0.18 * n;
    [shade, shade, (shade * 1.02).min(1.0), a]
}

fn noise(face: CubeFace, x: u32, y: u32) -> [f32; 4] {
    let seed = 0x0715_e000 + 4 * face.index() as u32;
    [0, 1, 2, 3].map(|c| hash(x as i32, y as i32, seed + c))
}

fn debug(face: CubeFace, s: f32, t: f32) -> Rgb {
    const BASE: [Rgb; 6] =
        [[0.9, 0.2, 0.2], [0.2, 0.8, 0.8], [0.2, 0.9, 0.2], [0.8, 0.2, 0.8], [0.2, 0.3, 0.95], [0.9, 0.85, 0.2]];
    if s < 0.25 && t < 0.25 {
        return [1.0, 1.0, 1.0];
    }
    let cell = floor(s * 4.0) + floor(t * 4.0);
    let k = if cell - 2.0 * floor(cell * 0.5) != 0.0 { 0.7 } else { 1.0 };
    BASE[face.index()].map(|c| c * k)
}

impl ProceduralSky {
    /// Every pattern, in declaration order.
    pub const ALL: [ProceduralSky; 6] = [
        ProceduralSky::Daylight,
        ProceduralSky::Debug,
        ProceduralSky::Direction,
        ProceduralSky::Night,
        ProceduralSky::Clouds,
        ProceduralSky::Noise,
    ];

    /// Renders the pattern into an `size`-texel cube map of `format`, each texel at its centre's
    /// direction.
    pub fn build(self, size: u32, format: TextureFormat) -> Result<CubeMap> {
        CubeMap::try_from_fn_par(size, format, |face, x, y| self.texel(size, face, x, y))
    }

    /// Texel (x, y) of `face` on faces of `size` texels: the pattern at the texel centre's
    /// direction.
    fn texel(self, size: u32, face: CubeFace, x: u32, y: u32) -> [f32; 4] {
        let n = size as f32;
        let s = (x as f32 + 0.5) / n;
        let t = (y as f32 + 0.5) / n;
        let d = normalize3(face_to_direction(face, s, t));
        let c = match self {
            ProceduralSky::Daylight => daylight(d),
            ProceduralSky::Debug => debug(face, s, t),
            ProceduralSky::Direction => [d.x * 0.5 + 0.5, d.y * 0.5 + 0.5, d.z * 0.5 + 0.5],
            ProceduralSky::Night => night(face, x, y, d),
            ProceduralSky::Clouds => return clouds(d),
            ProceduralSky::Noise => return noise(face, x, y),
        };
        [c[0], c[1], c[2], 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cube::Faces;

    /// `ALL` holds every pattern once: the match fails to compile when a pattern is added, and the
    /// assertion when `ALL` is not extended with it.
    #[test]
    fn all_lists_every_pattern() {
        let index = |s: ProceduralSky| match s {
            ProceduralSky::Daylight => 0,
            ProceduralSky::Debug => 1,
            ProceduralSky::Direction => 2,
            ProceduralSky::Night => 3,
            ProceduralSky::Clouds => 4,
            ProceduralSky::Noise => 5,
        };
        assert_eq!(ProceduralSky::ALL.map(index), [0, 1, 2, 3, 4, 5]);
    }

    /// Built row by row on several threads, every pattern is the serial build's texels: unorm,
    /// sRGB and float storage, faces of 1, 7 and 33 texels.
    #[test]
    fn the_threaded_build_is_the_serial_one() {
        for sky in ProceduralSky::ALL {
            for format in [TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba16Float] {
                for size in [1, 7, 33] {
                    let serial = CubeMap::try_from_fn(size, format, |f, x, y| sky.texel(size, f, x, y)).unwrap();
                    let threaded = sky.build(size, format).unwrap();
                    assert!(threaded.faces == serial.faces, "{sky:?} {format:?} {size}");
                }
            }
        }
    }

    /// The noise sky is what its benchmark needs: each channel of a texel almost never repeats its
    /// neighbour's code (white noise: about 1 in 256), so no flat-window shortcut applies; and it
    /// is the same bytes on every build.
    #[test]
    fn the_noise_sky_has_no_two_neighbours_alike() {
        let cube = ProceduralSky::Noise.build(64, TextureFormat::Rgba8Unorm).unwrap();
        let Faces::Eight(texels) = &cube.faces else { panic!("8-bit storage") };
        let (mut same, mut pairs) = (0usize, 0usize);
        for pair in texels.windows(2) {
            same += pair[0].iter().zip(&pair[1]).filter(|(a, b)| a == b).count();
            pairs += 4;
        }
        assert!(same * 100 < pairs, "{same} of {pairs} neighbouring codes equal");
        let distinct: std::collections::HashSet<u8> = texels.iter().map(|t| t[3]).collect();
        assert!(distinct.len() > 250, "alpha spans the codes: {}", distinct.len());
        assert!(ProceduralSky::Noise.build(64, TextureFormat::Rgba8Unorm).unwrap().faces == cube.faces);
    }
}
