//! The reflective material over a batch's lanes (docs/DESIGN.md §7): a mirror with no texture whose
//! environment has one level and a linear magnification filter (the usual sky as environment) is
//! shaded as lane loops, `MaterialShader::shade`'s operations in its order, the lookup through the
//! cube map's lane kernel; every other material goes quad by quad through `fragment`.

use glam::Vec3;

use super::material::{MaterialKind, MaterialShader};
use crate::cube::{ColorLanes, CubeMap, Lanes3, MAX_LANES};
use crate::math::{dot3, normalize3, reflect, rotate3};
use crate::pipeline::shader::{Quad, Shader, VaryingLanes, Varyings};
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
        let Some(env) = self.lane_environment() else {
            for (k, quad) in quads.iter().enumerate() {
                let varyings = std::array::from_fn(|i| <[f32; 8]>::from_components(|j| lanes[j][4 * k + i]));
                for (i, colour) in self.fragment(&Quad { varyings, ..*quad }).iter().enumerate() {
                    (0..4).for_each(|c| out[c][4 * k + i] = colour[c]);
                }
            }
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
        let eye = self.eye;
        for k in 0..n.min(MAX_LANES) {
            let p = Vec3::new(lanes[0][k], lanes[1][k], lanes[2][k]);
            let normal = normalize3(Vec3::new(lanes[3][k], lanes[4][k], lanes[5][k]));
            let incident = normalize3(Vec3::new(p.x - eye.x, p.y - eye.y, p.z - eye.z));
            let r = reflect(incident, normal);
            let r = match &self.env_rotation {
                None => r,
                Some(m) => rotate3(m, r),
            };
            (dirs.x[k], dirs.y[k], dirs.z[k]) = (r.x, r.y, r.z);
            cos[k] = (-dot3(incident, normal)).max(0.0);
        }
        dirs.len = n;
    }

    /// Tint, Fresnel over the material's colour, its alpha, and the emissive term, lane by lane.
    #[inline(always)]
    fn finish(&self, cos: &[f32; MAX_LANES], n: usize, out: &mut ColorLanes) {
        let m = self.material;
        let (b, e) = (m.color, m.emissive);
        let [r, g, bl, a] = out;
        for k in 0..n.min(MAX_LANES) {
            let env = [r[k] * m.tint[0], g[k] * m.tint[1], bl[k] * m.tint[2]];
            let mut c = match m.fresnel {
                None => env,
                Some(f0) => {
                    let k5 = 1.0 - cos[k];
                    let f = f0 + (1.0 - f0) * (k5 * k5 * k5 * k5 * k5);
                    [b[0] + (env[0] - b[0]) * f, b[1] + (env[1] - b[1]) * f, b[2] + (env[2] - b[2]) * f]
                }
            };
            if e != [0.0; 3] {
                c = [c[0] + e[0], c[1] + e[1], c[2] + e[2]];
            }
            (r[k], g[k], bl[k], a[k]) = (c[0], c[1], c[2], b[3]);
        }
    }
}
