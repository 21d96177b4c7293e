//! Materials over a batch's lanes (docs/DESIGN.md §7), `MaterialShader::shade`'s operations in its
//! order: the lit material's lighting as lane loops (its texture through `Texture2D::sample_lanes`,
//! which takes each quad's derivatives; shadow cubes looked up lane by lane), and a mirror with no texture whose
//! environment has one level and a linear magnification filter (the usual sky as environment),
//! its lookup through the cube map's lane kernel. Every other material, and the reference level,
//! goes quad by quad through `fragment`.

use glam::Vec3;

use super::light::LightKind;
use super::material::{schlick, toward_light, MaterialKind, MaterialShader};
use crate::cube::{ColorLanes, CubeMap, Lanes3, MAX_LANES};
use crate::math::{dot3, normalize3};
use crate::pipeline::shader::{fragment_from_lanes, Quad, VaryingLanes};
use crate::texture::sampler::FilterMode;

impl MaterialShader<'_> {
    /// The cube map a reflective material reads through the lane kernel, when it can.
    fn lane_environment(&self) -> Option<&CubeMap> {
        let (env, sampler) = self.env.as_ref()?;
        let lanes = self.material.kind == MaterialKind::Reflective
            && self.material.texture.is_none()
            && env.level_count() == 1
            && sampler.mag_filter == FilterMode::Linear
            && crate::simd::level() != crate::simd::Level::Reference;
        // One level: the level of detail is 0, which magnifies (`Sampler::select`).
        lanes.then(|| env.base())
    }

    /// `fragment` of every quad, from the varyings as lanes, into colour lanes.
    pub(super) fn shade_lanes(&self, quads: &[Quad<[f32; 8]>], lanes: &VaryingLanes, out: &mut ColorLanes) {
        let n = 4 * quads.len();
        let reference = crate::simd::level() == crate::simd::Level::Reference;
        if self.material.kind == MaterialKind::Lit && !reference {
            self.lit_lanes(quads, lanes, out);
            return;
        }
        let Some(env) = self.lane_environment() else {
            fragment_from_lanes(self, quads, lanes, out);
            return;
        };
        let mut dirs = Lanes3::new();
        let mut cos = [0f32; MAX_LANES];
        crate::simd::dispatch!(self.reflections(lanes, n, &mut dirs, &mut cos));
        env.sample_linear_lanes(&dirs, out);
        crate::simd::dispatch!(self.finish(&cos, n, out));
    }

    /// Each lane's reflected direction (turned into the environment's space) and, for Fresnel,
    /// `max(-dot(incident, n), 0)`.
    #[inline(always)]
    fn reflections(&self, lanes: &VaryingLanes, n: usize, dirs: &mut Lanes3, cos: &mut [f32; MAX_LANES]) {
        for k in 0..n.min(MAX_LANES) {
            let normal = normalize3(Vec3::new(lanes[3][k], lanes[4][k], lanes[5][k]));
            let (incident, r) = self.reflection(lane3(lanes, k), normal);
            (dirs.x[k], dirs.y[k], dirs.z[k]) = (r.x, r.y, r.z);
            cos[k] = (-dot3(incident, normal)).max(0.0);
        }
        dirs.len = n;
    }

    /// Tint, Fresnel over the material's colour, its alpha, and the emissive term, lane by lane.
    #[inline(always)]
    fn finish(&self, cos: &[f32; MAX_LANES], n: usize, out: &mut ColorLanes) {
        let m = self.material;
        let b = m.color;
        let [r, g, bl, a] = out;
        for k in 0..n.min(MAX_LANES) {
            let env = [r[k] * m.tint[0], g[k] * m.tint[1], bl[k] * m.tint[2]];
            let c = match m.fresnel {
                None => env,
                Some(f0) => {
                    let f = schlick(f0, cos[k]);
                    [b[0] + (env[0] - b[0]) * f, b[1] + (env[1] - b[1]) * f, b[2] + (env[2] - b[2]) * f]
                }
            };
            let c = self.emit(c);
            (r[k], g[k], bl[k], a[k]) = (c[0], c[1], c[2], b[3]);
        }
    }
}

/// Lanes of three components.
type Lanes3f = [[f32; MAX_LANES]; 3];

impl MaterialShader<'_> {
    /// The lit material: base colour (the texture's quad by quad), then every light's diffuse and
    /// specular terms as lane loops, as `lit` adds them.
    fn lit_lanes(&self, quads: &[Quad<[f32; 8]>], lanes: &VaryingLanes, out: &mut ColorLanes) {
        let m = self.material;
        let n = 4 * quads.len();
        let mut base: ColorLanes = [[0.0; MAX_LANES]; 4];
        match &m.texture {
            None => (0..4).for_each(|c| base[c][..n].fill(m.color[c])),
            Some((tex, sampler)) => {
                // `base_colours` over the lanes: the texture's sample times the colour.
                tex.sample_lanes(&lanes[6], &lanes[7], n, sampler, &mut base);
                for (b, &c) in base.iter_mut().zip(&m.color) {
                    b[..n].iter_mut().for_each(|b| *b *= c);
                }
            }
        }
        let mut normal: Lanes3f = [[0.0; MAX_LANES]; 3];
        crate::simd::dispatch!(normals(lanes, n, &mut normal));
        let mut diffuse: Lanes3f = [[0.0; MAX_LANES]; 3];
        let mut spec: Lanes3f = [[0.0; MAX_LANES]; 3];
        (0..3).for_each(|c| diffuse[c][..n].fill(self.ambient[c]));
        let mut lit = [false; MAX_LANES];
        let mut to_light: Lanes3f = [[0.0; MAX_LANES]; 3];
        let mut strength = [0f32; MAX_LANES];
        let mut ndl = [0f32; MAX_LANES];
        for sl in self.lights {
            let light = &sl.light;
            crate::simd::dispatch!(light_lanes(
                light.kind,
                light.intensity,
                lanes,
                &normal,
                n,
                &mut to_light,
                &mut strength,
                &mut ndl,
                &mut lit
            ));
            if let Some(shadow) = &sl.shadow {
                for (k, lit) in lit.iter_mut().enumerate().take(n) {
                    *lit = *lit && shadow.is_lit(lane3(lanes, k));
                }
            }
            crate::simd::dispatch!(add_diffuse(light.color, &strength, &ndl, &lit, n, &mut diffuse));
            if m.specular > 0.0 {
                for k in (0..n).filter(|&k| lit[k]) {
                    let nn = Vec3::new(normal[0][k], normal[1][k], normal[2][k]);
                    let l = Vec3::new(to_light[0][k], to_light[1][k], to_light[2][k]);
                    let s = self.specular_at(lane3(lanes, k), nn, l, strength[k]);
                    (0..3).for_each(|c| spec[c][k] += light.color[c] * s);
                }
            }
        }
        let [r, g, b, a] = out;
        for k in 0..n.min(MAX_LANES) {
            let c = self.emit([
                base[0][k] * diffuse[0][k] + spec[0][k],
                base[1][k] * diffuse[1][k] + spec[1][k],
                base[2][k] * diffuse[2][k] + spec[2][k],
            ]);
            (r[k], g[k], b[k], a[k]) = (c[0], c[1], c[2], base[3][k]);
        }
    }
}

/// Lane `k`'s world position.
fn lane3(lanes: &VaryingLanes, k: usize) -> Vec3 {
    Vec3::new(lanes[0][k], lanes[1][k], lanes[2][k])
}

/// Each lane's normalised normal.
#[inline(always)]
fn normals(lanes: &VaryingLanes, n: usize, out: &mut Lanes3f) {
    for k in 0..n.min(MAX_LANES) {
        let v = normalize3(Vec3::new(lanes[3][k], lanes[4][k], lanes[5][k]));
        (out[0][k], out[1][k], out[2][k]) = (v.x, v.y, v.z);
    }
}

/// One light's direction, strength and `max(dot(n, l), 0)` per lane, and whether it lights the lane
/// (before shadows): `lit`'s first half.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn light_lanes(
    kind: LightKind,
    intensity: f32,
    lanes: &VaryingLanes,
    normal: &Lanes3f,
    n: usize,
    to_light: &mut Lanes3f,
    strength: &mut [f32; MAX_LANES],
    ndl: &mut [f32; MAX_LANES],
    lit: &mut [bool; MAX_LANES],
) {
    for k in 0..n.min(MAX_LANES) {
        let (l, s) = toward_light(kind, intensity, lane3(lanes, k));
        let nn = Vec3::new(normal[0][k], normal[1][k], normal[2][k]);
        let d = dot3(nn, l).max(0.0);
        (to_light[0][k], to_light[1][k], to_light[2][k]) = (l.x, l.y, l.z);
        (strength[k], ndl[k]) = (s, d);
        lit[k] = !(d <= 0.0);
    }
}

/// `diffuse += colour * strength * ndl` on the lanes the light reaches.
#[inline(always)]
fn add_diffuse(
    colour: [f32; 3],
    strength: &[f32; MAX_LANES],
    ndl: &[f32; MAX_LANES],
    lit: &[bool; MAX_LANES],
    n: usize,
    diffuse: &mut Lanes3f,
) {
    for (d, lc) in diffuse.iter_mut().zip(colour) {
        for k in 0..n.min(MAX_LANES) {
            let added = d[k] + lc * strength[k] * ndl[k];
            d[k] = if lit[k] { added } else { d[k] };
        }
    }
}
