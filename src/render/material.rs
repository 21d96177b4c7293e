//! Materials of objects: unlit, lit (Lambert plus Blinn-Phong from directional and point lights, with
//! point-light shadows), and reflective (the environment cube map sampled with `reflect(i, n)` in
//! world space, optionally tinted and mixed with the base colour by Schlick's Fresnel term). A base
//! colour may be multiplied by a 2D texture. Normals go through the inverse-transpose of the world
//! matrix. Lights never touch the sky; reflections see the sky's raw colour.

use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use serde::Deserialize;

use crate::cube::CubeTexture;
use crate::math::{dot3, normalize3, reflect, transform3, transform4};
use crate::pipeline::shader::{ColorLanes, Quad, Shader, VaryingLanes};
use crate::render::light::{Light, LightKind, ShadowCube};
use crate::texture::sampler::Sampler;
use crate::texture::Texture2D;

/// The ambient term of scenes that set none.
pub const DEFAULT_AMBIENT: f32 = 0.25;

/// How an object is shaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaterialKind {
    /// The base colour as it is.
    Unlit,
    /// `base * (ambient + sum of diffuse) + sum of specular`.
    #[default]
    Lit,
    /// The environment in the reflected direction.
    Reflective,
}

/// A material's parameters (shared by every kind; each uses what applies).
#[derive(Clone, Debug)]
pub struct Material {
    /// Unlit, lit or reflective.
    pub kind: MaterialKind,
    /// Linear RGBA; alpha is the coverage of transparent objects.
    pub color: [f32; 4],
    /// Multiplies the base colour when present.
    pub texture: Option<(Arc<Texture2D>, Sampler)>,
    /// Blinn-Phong strength (0 = none) and exponent.
    pub specular: f32,
    /// The Blinn-Phong exponent.
    pub shininess: u32,
    /// Reflective: multiplies the environment colour.
    pub tint: [f32; 3],
    /// Reflective: Schlick's F0; `None` shows the tinted environment alone.
    pub fresnel: Option<f32>,
    /// Linear light added after shading, on every kind: the common "ambient + k * reflection" as
    /// one object (`emissive = [r, g, b]`).
    pub emissive: [f32; 3],
}

impl Default for Material {
    fn default() -> Self {
        Self {
            kind: MaterialKind::Lit,
            color: [0.8, 0.8, 0.8, 1.0],
            texture: None,
            specular: 0.0,
            shininess: 32,
            tint: [1.0; 3],
            emissive: [0.0; 3],
            fresnel: None,
        }
    }
}

/// A vertex of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshVertex {
    /// Object-space position.
    pub position: Vec3,
    /// Object-space normal.
    pub normal: Vec3,
    /// Texture coordinates (already scaled).
    pub uv: [f32; 2],
}

/// A light with its shadow map, as the fragment stage uses it.
#[derive(Clone, Debug)]
pub struct ShadedLight {
    /// The light.
    pub light: Light,
    /// Its shadow cube, when it casts shadows.
    pub shadow: Option<Arc<ShadowCube>>,
}

/// The shader of every object: varyings are world position (3), world normal (3) and uv (2).
#[derive(Clone, Debug)]
pub struct MaterialShader<'a> {
    /// Object to world.
    pub world: Mat4,
    /// World to clip.
    pub view_projection: Mat4,
    /// Inverse-transpose of the world matrix's upper 3x3, as a `Mat4` (no translation).
    pub normal_matrix: Mat4,
    /// The eye, for reflections and highlights.
    pub eye: Vec3,
    /// What the surface is.
    pub material: &'a Material,
    /// The lights of lit materials.
    pub lights: &'a [ShadedLight],
    /// Linear RGB ambient light.
    pub ambient: [f32; 3],
    /// The environment of reflective materials and its sampler.
    pub env: Option<(&'a CubeTexture, Sampler)>,
    /// World-to-environment rotation of the reflected direction (the animated sky's inverse);
    /// `None` for an environment in world space.
    pub env_rotation: Option<glam::Mat3>,
}

impl<'a> MaterialShader<'a> {
    /// A shader for `material` seen through `view_projection` from `eye`, with no lights or environment yet.
    #[must_use]
    pub fn new(world: Mat4, view_projection: Mat4, eye: Vec3, material: &'a Material) -> Self {
        Self {
            world,
            view_projection,
            normal_matrix: normal_matrix(world),
            eye,
            material,
            lights: &[],
            ambient: [DEFAULT_AMBIENT; 3],
            env: None,
            env_rotation: None,
        }
    }
}

/// The matrix normals go through: the inverse-transpose of the world matrix's upper 3x3, as a `Mat4`
/// without translation (every renderer uses this one).
#[must_use]
pub fn normal_matrix(world: Mat4) -> Mat4 {
    Mat4::from_mat3(Mat3::from_mat4(world).inverse().transpose())
}

/// `x^n` by repeated squaring (deterministic, no `powf`).
fn powi(mut x: f32, mut n: u32) -> f32 {
    let mut r = 1.0f32;
    while n > 0 {
        if n & 1 == 1 {
            r *= x;
        }
        x *= x;
        n >>= 1;
    }
    r
}

impl MaterialShader<'_> {
    /// Lambert plus Blinn-Phong at world position `p` with unit normal `n`.
    fn lit(&self, base: [f32; 4], p: Vec3, n: Vec3) -> Vec4 {
        let mut diffuse = self.ambient;
        let mut spec = [0.0f32; 3];
        for sl in self.lights {
            let light = &sl.light;
            let (l, strength) = toward_light(light.kind, light.intensity, p);
            let ndl = dot3(n, l).max(0.0);
            if ndl <= 0.0 || sl.shadow.as_ref().is_some_and(|s| !s.is_lit(p)) {
                continue;
            }
            for (d, lc) in diffuse.iter_mut().zip(light.color) {
                *d += lc * strength * ndl;
            }
            if self.material.specular > 0.0 {
                let s = self.specular_at(p, n, l, strength);
                for (sp, lc) in spec.iter_mut().zip(light.color) {
                    *sp += lc * s;
                }
            }
        }
        Vec4::new(
            base[0] * diffuse[0] + spec[0],
            base[1] * diffuse[1] + spec[1],
            base[2] * diffuse[2] + spec[2],
            base[3],
        )
    }
}

/// The unit direction from `p` to a light and the light's strength there (a point light falls off
/// with 1 / distance^2).
#[inline(always)]
pub(super) fn toward_light(kind: LightKind, intensity: f32, p: Vec3) -> (Vec3, f32) {
    match kind {
        LightKind::Directional { direction } => (normalize3(-direction), intensity),
        LightKind::Point { position } => {
            let d = Vec3::new(position.x - p.x, position.y - p.y, position.z - p.z);
            let dist2 = dot3(d, d);
            let inv = 1.0 / dist2.sqrt();
            (Vec3::new(d.x * inv, d.y * inv, d.z * inv), intensity / dist2)
        }
    }
}

/// Schlick's Fresnel weight `F0 + (1 - F0) (1 - cos)^5`.
#[inline(always)]
pub(super) fn schlick(f0: f32, cos: f32) -> f32 {
    let k = 1.0 - cos;
    f0 + (1.0 - f0) * (k * k * k * k * k)
}

impl MaterialShader<'_> {
    /// The Blinn-Phong term at `p` (unit normal `n`, unit direction `l` to a light of `strength`),
    /// before the light's colour.
    #[inline(always)]
    pub(super) fn specular_at(&self, p: Vec3, n: Vec3, l: Vec3, strength: f32) -> f32 {
        let v = normalize3(Vec3::new(self.eye.x - p.x, self.eye.y - p.y, self.eye.z - p.z));
        let h = normalize3(Vec3::new(l.x + v.x, l.y + v.y, l.z + v.z));
        powi(dot3(n, h).max(0.0), self.material.shininess) * self.material.specular * strength
    }

    /// From the eye to the surface at `p`, and that direction reflected about the unit normal `n`
    /// in world space, then turned into the sky's own space when it turns (a fixed order, no FMA).
    #[inline(always)]
    pub(super) fn reflection(&self, p: Vec3, n: Vec3) -> (Vec3, Vec3) {
        let incident = normalize3(Vec3::new(p.x - self.eye.x, p.y - self.eye.y, p.z - self.eye.z));
        let r = reflect(incident, n);
        let r = match &self.env_rotation {
            None => r,
            Some(m) => crate::math::rotate3(m, r),
        };
        (incident, r)
    }

    /// The material's colour at each lane of a quad: times its texture's sample, if it has one.
    pub(super) fn base_colours(&self, vs: &[[f32; 8]; 4]) -> [[f32; 4]; 4] {
        let m = self.material;
        let mut base = [m.color; 4];
        if let Some((tex, sampler)) = &m.texture {
            let lod = tex.lod_quad(vs.map(|v| v[6]), vs.map(|v| v[7]));
            for i in 0..4 {
                let t = tex.sample([vs[i][6], vs[i][7]], lod[i], sampler);
                base[i] = std::array::from_fn(|c| m.color[c] * t[c]);
            }
        }
        base
    }

    /// `rgb` plus the material's emission (nothing added when it emits nothing).
    #[inline(always)]
    pub(super) fn emit(&self, rgb: [f32; 3]) -> [f32; 3] {
        let e = self.material.emissive;
        if e == [0.0; 3] {
            rgb
        } else {
            [rgb[0] + e[0], rgb[1] + e[1], rgb[2] + e[2]]
        }
    }
}

impl Shader for MaterialShader<'_> {
    type Vertex = MeshVertex;
    type Varyings = [f32; 8];

    fn vertex(&self, v: &MeshVertex) -> (Vec4, [f32; 8]) {
        let world = transform4(&self.world, v.position.extend(1.0));
        let clip = transform4(&self.view_projection, world);
        let n = transform3(&self.normal_matrix, v.normal);
        (clip, [world.x, world.y, world.z, n.x, n.y, n.z, v.uv[0], v.uv[1]])
    }

    const READS_LANES: bool = true;

    fn fragment_lanes(&self, quads: &[Quad<[f32; 8]>], lanes: &VaryingLanes, out: &mut ColorLanes) {
        self.shade_lanes(quads, lanes, out);
    }

    fn fragment(&self, quad: &Quad<[f32; 8]>) -> [Vec4; 4] {
        self.shade(quad).map(|c| {
            let [r, g, b] = self.emit([c.x, c.y, c.z]);
            Vec4::new(r, g, b, c.w)
        })
    }
}

impl MaterialShader<'_> {
    /// The material's colour before emission.
    fn shade(&self, quad: &Quad<[f32; 8]>) -> [Vec4; 4] {
        let m = self.material;
        let vs = &quad.varyings;
        let base = self.base_colours(vs);
        let p = vs.map(|v| Vec3::new(v[0], v[1], v[2]));
        let n = vs.map(|v| normalize3(Vec3::new(v[3], v[4], v[5])));
        match m.kind {
            MaterialKind::Unlit => base.map(Vec4::from_array),
            MaterialKind::Lit => std::array::from_fn(|i| self.lit(base[i], p[i], n[i])),
            MaterialKind::Reflective => {
                let Some((env, sampler)) = &self.env else { return base.map(Vec4::from_array) };
                let reflected: [(Vec3, Vec3); 4] = std::array::from_fn(|i| self.reflection(p[i], n[i]));
                let (incident, r) = (reflected.map(|(i, _)| i), reflected.map(|(_, r)| r));
                let lod = if env.level_count() > 1 { env.lod_quad(r) } else { [0.0; 4] };
                std::array::from_fn(|i| {
                    let e = env.sample(r[i], lod[i], sampler);
                    let e = [e[0] * m.tint[0], e[1] * m.tint[1], e[2] * m.tint[2]];
                    let b = base[i];
                    match m.fresnel {
                        None => Vec4::new(e[0], e[1], e[2], b[3]),
                        Some(f0) => {
                            // Schlick, cos = dot(-i, n).
                            let f = schlick(f0, (-dot3(incident[i], n[i])).max(0.0));
                            Vec4::new(
                                b[0] + (e[0] - b[0]) * f,
                                b[1] + (e[1] - b[1]) * f,
                                b[2] + (e[2] - b[2]) * f,
                                b[3],
                            )
                        }
                    }
                })
            }
        }
    }
}

/// A depth-only shader for shadow maps: position only, no colour.
#[derive(Clone, Copy, Debug)]
pub struct DepthOnlyShader {
    /// Object to clip.
    pub world_view_projection: Mat4,
}

impl Shader for DepthOnlyShader {
    type Vertex = MeshVertex;
    type Varyings = [f32; 1];

    fn vertex(&self, v: &MeshVertex) -> (Vec4, [f32; 1]) {
        (transform4(&self.world_view_projection, v.position.extend(1.0)), [0.0])
    }

    fn fragment(&self, _: &Quad<[f32; 1]>) -> [Vec4; 4] {
        [Vec4::ZERO; 4]
    }
}
