//! Lights for `lit` materials, and the depth-only cube shadow maps of point lights.
//!
//! Shadow test (documented bias): a point p is lit by a shadowed point light when its distance along
//! the shadow face's axis, `|ma|`, is at most `stored + 0.05 + 0.01 * |ma|`, where `stored` is the
//! linear depth recovered from the face's depth32float texel nearest to p's direction
//! (`w = b / (z - a)` for the face's `z = a + b / w`). The constant term covers depth quantization
//! near the light, the proportional one the texel footprint growing with distance (acne).

use glam::Vec3;

use crate::cube::{nearest_texel, CubeFace};

/// What kind of light, with its placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Parallel light travelling along `direction` (so surfaces facing `-direction` are lit).
    Directional {
        /// The way the light travels.
        direction: Vec3,
    },
    /// Light from `position`, falling off with the inverse square of the distance.
    Point {
        /// Where the light is.
        position: Vec3,
    },
}

/// Towards the default light: from above, in front and to the right.
pub const DEFAULT_LIGHT_DIR: Vec3 = Vec3::new(0.4, 0.8, 0.45);

/// A light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Directional or point, and where it points or stands.
    pub kind: LightKind,
    /// Linear RGB.
    pub color: [f32; 3],
    /// Strength; point lights fall off with 1 / distance^2.
    pub intensity: f32,
    /// Point lights only: cast shadows through a cube shadow map of this size (0 = none).
    pub shadow_map_size: u32,
}

impl Light {
    /// A white point light at `position`, `intensity` strong, without shadows.
    #[must_use]
    pub fn point(position: Vec3, intensity: f32) -> Self {
        Self { kind: LightKind::Point { position }, color: [1.0; 3], intensity, shadow_map_size: 0 }
    }

    /// A white directional light travelling along `direction`, `intensity` strong.
    #[must_use]
    pub fn directional(direction: Vec3, intensity: f32) -> Self {
        Self { kind: LightKind::Directional { direction }, color: [1.0; 3], intensity, shadow_map_size: 0 }
    }

    /// The same light in linear RGB `color`.
    #[must_use]
    pub fn with_color(self, color: [f32; 3]) -> Self {
        Self { color, ..self }
    }

    /// The same light casting shadows through a cube shadow map of `size` texels a face (point
    /// lights only; a scene with a shadowed directional light does not build).
    #[must_use]
    pub fn with_shadows(self, size: u32) -> Self {
        Self { shadow_map_size: size, ..self }
    }

    /// The light of scenes that define none: from above, in front and to the right, 0.75 strong
    /// (with the default ambient of 0.25 a surface facing it gets exactly its base colour).
    #[must_use]
    pub fn default_directional() -> Self {
        Self {
            kind: LightKind::Directional { direction: -DEFAULT_LIGHT_DIR },
            color: [1.0; 3],
            intensity: 0.75,
            shadow_map_size: 0,
        }
    }
}

/// The shadow test's constant bias: a point is lit unless `|ma| > stored + SHADOW_BIAS_CONSTANT +
/// SHADOW_BIAS_SLOPE * |ma|` (module docs). One place for the CPU, the WGSL (which gets both as
/// `const`s from [`shadow_bias_wgsl`]) and the verdict.
pub const SHADOW_BIAS_CONSTANT: f32 = 0.05;
/// The shadow test's bias per unit of distance along the face's axis.
pub const SHADOW_BIAS_SLOPE: f32 = 0.01;

/// The WGSL declarations of the shadow bias, prepended to `object.wgsl`: each constant's shortest
/// decimal form, which parses back to the same f32.
#[cfg(any(feature = "gpu", test))]
#[must_use]
pub fn shadow_bias_wgsl() -> String {
    format!(
        "const SHADOW_BIAS_CONSTANT: f32 = {SHADOW_BIAS_CONSTANT:?};\nconst SHADOW_BIAS_SLOPE: f32 = {SHADOW_BIAS_SLOPE:?};\n"
    )
}

/// Near and far planes of shadow-map faces.
pub const SHADOW_NEAR: f32 = 0.05;
/// The far plane of shadow cube faces.
pub const SHADOW_FAR: f32 = 100.0;

/// A point light's depth cube: six depth32float faces rendered from the light.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowCube {
    /// The light's position.
    pub center: Vec3,
    /// Face size in texels.
    pub size: u32,
    /// Depth (z / w, 0 at [`SHADOW_NEAR`], 1 at [`SHADOW_FAR`]) per face, row-major.
    pub faces: [Vec<f32>; 6],
}

impl ShadowCube {
    /// Whether `p` receives light from the cube's centre (see the module docs for the bias).
    #[must_use]
    pub fn is_lit(&self, p: Vec3) -> bool {
        let d = Vec3::new(p.x - self.center.x, p.y - self.center.y, p.z - self.center.z);
        // One face selection: the texel's face names the major axis, and |ma| is that component.
        let (f, x, y) = nearest_texel(d, self.size);
        let ma = [d.x, d.x, d.y, d.y, d.z, d.z][f.index()].abs();
        if !(ma > 0.0) {
            return true;
        }
        let z = self.faces[CubeFace::index(f)][(y * self.size + x) as usize];
        let (a, b) = crate::render::view::cube_face_depth(SHADOW_NEAR, SHADOW_FAR);
        // Cleared texels (1.0) are the far plane: lit.
        let stored = b / (z - a);
        !(ma > stored + SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * ma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The WGSL's bias constants are the CPU's to the bit: each declaration parses back to its f32.
    #[test]
    fn the_wgsl_bias_is_the_cpus() {
        let wgsl = shadow_bias_wgsl();
        for (name, value) in [("SHADOW_BIAS_CONSTANT", SHADOW_BIAS_CONSTANT), ("SHADOW_BIAS_SLOPE", SHADOW_BIAS_SLOPE)]
        {
            let line = wgsl.lines().find(|l| l.starts_with(&format!("const {name}: f32 = "))).expect(name);
            let written = line.rsplit("= ").next().unwrap().trim_end_matches(';');
            assert_eq!(written.parse::<f32>().unwrap().to_bits(), value.to_bits(), "{line}");
        }
        assert!(include_str!("../gpu/object.wgsl").contains("SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * t.ma"));
    }
}
