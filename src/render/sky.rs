//! The sky pass, as the lecture teaches it.
//!
//! A unit box around the camera whose vertices are the sampling directions. The vertex shader uses the
//! view matrix without translation and no world matrix, and returns `clip.xyww`, so after the divide
//! every sky fragment has depth exactly 1.0 (z / w with z == w is exactly 1 in IEEE division, and the
//! clipper and the depth plane both keep it exact). The box is seen from inside, so front faces are
//! culled; with depth compare less-equal the sky fills exactly the pixels nothing nearer covered. The
//! fragment shader returns the raw cube sample: lights never touch the sky.

use glam::{Mat3, Mat4, Vec3, Vec4};
use serde::Deserialize;

use crate::cube::{ColorLanes, CubeTexture, Lanes3, MAX_LANES};
use crate::error::Result;
use crate::math::{rotate3, transform4};
use crate::pipeline::raster::RenderPass;
use crate::pipeline::shader::{fragment_from_lanes, store_quad, Quad, Shader, VaryingLanes};
use crate::pipeline::state::PipelineState;
use crate::pipeline::stats::PipelineStatistics;
use crate::render::camera::Camera;
use crate::render::mesh::Mesh;
use crate::texture::sampler::{FilterMode, Sampler};

/// When the sky is drawn relative to the opaque objects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyOrder {
    /// Before the opaque objects: every pixel is shaded, most of them then overdrawn.
    First,
    /// After the opaque objects (the lecture's advice): only visible sky pixels are shaded.
    #[default]
    Last,
}

/// How a sky layer combines with the sky below it, per channel, in linear values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LayerBlend {
    /// `below * (1 - factor) + layer * factor`, alpha included (day to night): 0 leaves the sky
    /// below exactly, 1 gives the layer exactly.
    CrossFade {
        /// In [0, 1].
        factor: f32,
    },
    /// Straight alpha, as wgpu's `BlendState::ALPHA_BLENDING`: colour `layer * a + below * (1 - a)`,
    /// alpha `a + below * (1 - a)`, `a` the layer's alpha (clouds over a backdrop).
    Over,
}

impl LayerBlend {
    /// `below` with `layer` over it, in a fixed order of operations (no FMA).
    #[inline]
    #[must_use]
    pub fn apply(self, below: [f32; 4], layer: [f32; 4]) -> [f32; 4] {
        match self {
            LayerBlend::CrossFade { factor } => {
                let k = 1.0 - factor;
                std::array::from_fn(|c| below[c] * k + layer[c] * factor)
            }
            LayerBlend::Over => {
                let (a, k) = (layer[3], 1.0 - layer[3]);
                let rgb = |c: usize| below[c] * k + layer[c] * a;
                [rgb(0), rgb(1), rgb(2), below[3] * k + a]
            }
        }
    }
}

/// One cube map the sky shader samples: the sky itself or a layer over it.
#[derive(Clone, Copy, Debug)]
pub struct SkySample<'a> {
    /// The cube map and its mip chain.
    pub cube: &'a CubeTexture,
    /// How it is sampled.
    pub sampler: Sampler,
    /// World-to-sky rotation of the direction (the animated sky's inverse); `None` for a sky in
    /// world space, which then keeps the bytes of an unturned sky.
    pub rotation: Option<Mat3>,
    /// How it combines with the skies before it (ignored for the first).
    pub blend: LayerBlend,
}

impl SkySample<'_> {
    /// The linear RGBA of a quad of world directions.
    fn shade(&self, world: &[Vec3; 4]) -> [[f32; 4]; 4] {
        let dirs = match &self.rotation {
            None => *world,
            Some(m) => world.map(|d| rotate3(m, d)),
        };
        // With one level and one filter the level of detail cannot matter: skip the derivatives and
        // the level selection (which would pick level 0 with that filter).
        if self.cube.level_count() == 1 && self.sampler.mag_filter == self.sampler.min_filter {
            let (base, filter) = (self.cube.base(), self.sampler.mag_filter);
            return dirs.map(|d| base.sample(d, filter));
        }
        let lod = self.cube.lod_quad(dirs);
        std::array::from_fn(|i| self.cube.sample(dirs[i], lod[i], &self.sampler))
    }

    /// [`shade`](Self::shade) of the first `n` lanes of `world` (four lanes a quad, components
    /// as arrays), into `out`.
    fn shade_lanes(&self, n: usize, world: [&[f32; MAX_LANES]; 3], out: &mut ColorLanes) {
        let single = self.cube.level_count() == 1 && self.sampler.mag_filter == self.sampler.min_filter;
        let linear = single && self.sampler.mag_filter == FilterMode::Linear;
        if linear && self.rotation.is_none() {
            // The varyings read in place.
            self.cube.base().sample_linear_components(crate::simd::level(), n, world, out);
            return;
        }
        let world = Lanes3::from_slices(n, world[0], world[1], world[2]);
        let turned;
        let dirs = match &self.rotation {
            None => &world,
            Some(m) => {
                turned = world.rotated(m);
                &turned
            }
        };
        if linear {
            self.cube.base().sample_linear_lanes(dirs, out);
            return;
        }
        for q in 0..dirs.len / 4 {
            // Already turned: shade the quad unrotated.
            let quad: [Vec3; 4] = std::array::from_fn(|i| dirs.get(4 * q + i));
            store_quad(out, q, SkySample { rotation: None, ..*self }.shade(&quad));
        }
    }
}

/// The sky's shader: one cube map, or several drawn over each other in the same pass (the lecture's
/// layered sky, docs/DESIGN.md §6).
pub struct SkyShader<'a> {
    /// `projection * view_without_translation`: no world matrix.
    pub view_projection: Mat4,
    /// The sky's cube map first, then its layers in order.
    pub samples: Vec<SkySample<'a>>,
}

impl<'a> SkyShader<'a> {
    /// The sky shader for `camera` on a target of aspect ratio `aspect`.
    #[must_use]
    pub fn new(camera: &Camera, aspect: f32, cube: &'a CubeTexture, sampler: Sampler) -> Self {
        Self::from_view(camera.projection(aspect) * camera.view_without_translation(), cube, sampler)
    }

    /// The sky shader for a direction-to-clip matrix (a view without translation).
    #[must_use]
    pub fn from_view(view_projection: Mat4, cube: &'a CubeTexture, sampler: Sampler) -> Self {
        let base = SkySample { cube, sampler, rotation: None, blend: LayerBlend::CrossFade { factor: 1.0 } };
        Self { view_projection, samples: vec![base] }
    }
}

impl Shader for SkyShader<'_> {
    type Vertex = Vec3;
    type Varyings = [f32; 3];

    fn vertex(&self, p: &Vec3) -> (Vec4, [f32; 3]) {
        let clip = transform4(&self.view_projection, p.extend(1.0));
        // .xyww: depth z / w == 1.0 exactly.
        (Vec4::new(clip.x, clip.y, clip.w, clip.w), p.to_array())
    }

    fn fragment(&self, quad: &Quad<[f32; 3]>) -> [Vec4; 4] {
        let dirs = quad.varyings.map(Vec3::from_array);
        let (first, layers) = self.samples.split_first().expect("a sky shader samples at least one cube map");
        let mut colour = first.shade(&dirs);
        for layer in layers {
            let over = layer.shade(&dirs);
            for i in 0..4 {
                colour[i] = layer.blend.apply(colour[i], over[i]);
            }
        }
        colour.map(Vec4::from_array)
    }

    const READS_LANES: bool = true;

    fn fragment_lanes(&self, quads: &[Quad<[f32; 3]>], lanes: &VaryingLanes, out: &mut ColorLanes) {
        if crate::simd::level() == crate::simd::Level::Reference {
            // The reference path, quad by quad, on the same interpolated values.
            fragment_from_lanes(self, quads, lanes, out);
            return;
        }
        let n = 4 * quads.len();
        let dirs = [&lanes[0], &lanes[1], &lanes[2]];
        let (first, layers) = self.samples.split_first().expect("a sky shader samples at least one cube map");
        first.shade_lanes(n, dirs, out);
        if !layers.is_empty() {
            let mut over = [[0f32; MAX_LANES]; 4];
            for layer in layers {
                layer.shade_lanes(n, dirs, &mut over);
                crate::simd::dispatch!(blend_lanes(layer.blend, out, &over, n));
            }
        }
    }
}

/// [`LayerBlend::apply`] of every lane of `over` onto `below`, its operations in its order.
#[inline(always)]
fn blend_lanes(blend: LayerBlend, below: &mut ColorLanes, over: &ColorLanes, n: usize) {
    let n = n.min(MAX_LANES);
    match blend {
        LayerBlend::CrossFade { factor } => {
            let k = 1.0 - factor;
            for (below, layer) in below.iter_mut().zip(over) {
                for i in 0..n {
                    below[i] = below[i] * k + layer[i] * factor;
                }
            }
        }
        LayerBlend::Over => {
            let [r, g, b, alpha] = below;
            for i in 0..n {
                let (a, k) = (over[3][i], 1.0 - over[3][i]);
                r[i] = r[i] * k + over[0][i] * a;
                g[i] = g[i] * k + over[1][i] * a;
                b[i] = b[i] * k + over[2][i] * a;
                alpha[i] = alpha[i] * k + a;
            }
        }
    }
}

/// Draws the sky box with `pipeline` (normally [`PipelineState::SKY`]).
pub fn draw_sky(
    pass: &mut RenderPass<'_>,
    pipeline: &PipelineState,
    shader: &SkyShader<'_>,
) -> Result<PipelineStatistics> {
    let mesh = Mesh::sky_box();
    pass.draw(pipeline, shader, &mesh.positions, &mesh.indices)
}
