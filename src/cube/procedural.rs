//! Built-in cube maps, computed per texel with only IEEE +, -, *, /, sqrt and floor, so they are the
//! same bytes everywhere: a daylight sky for the default scene, and two test patterns.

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
    /// Renders the pattern into an `size`-texel cube map of `format`, each texel at its centre's
    /// direction.
    pub fn build(self, size: u32, format: TextureFormat) -> Result<CubeMap> {
        let n = size as f32;
        CubeMap::try_from_fn(size, format, |face, x, y| {
            let s = (x as f32 + 0.5) / n;
            let t = (y as f32 + 0.5) / n;
            let d = normalize3(face_to_direction(face, s, t));
            let c = match self {
                ProceduralSky::Daylight => daylight(d),
                ProceduralSky::Debug => debug(face, s, t),
                ProceduralSky::Direction => [d.x * 0.5 + 0.5, d.y * 0.5 + 0.5, d.z * 0.5 + 0.5],
            };
            [c[0], c[1], c[2], 1.0]
        })
    }
}
