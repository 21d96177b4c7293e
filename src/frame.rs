//! Rendering a scene: the passes of a frame, in the lecture's order, from a camera or from a point.
//!
//! A frame is: shadow maps of shadowed point lights (depth only), dynamic environment maps of
//! reflective objects that ask for one, then the opaque objects, the sky after them (`order =
//! "last"`, the default) or before them, and last the transparent objects sorted back to front by
//! view depth, blended, testing depth without writing it. Each draw's statistics are kept with its pass.

use std::sync::Arc;

use glam::Vec3;

use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::Result;
use crate::light::{ShadowCube, SHADOW_FAR, SHADOW_NEAR};
use crate::material::{DepthOnlyShader, MaterialShader, ShadedLight};
use crate::raster::{RasterConfig, RenderPass};
use crate::scene::{Object, Scene};
use crate::sky::{draw_sky, SkyOrder, SkyShader};
use crate::state::{CompareFunction, DepthState, FrontFace, PipelineState};
use crate::stats::PipelineStatistics;
use crate::target::{ColorTarget, DepthTarget, TextureFormat};
use crate::view::View;

/// The pass a draw belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Pass {
    /// Depth-only cube shadow maps of point lights.
    Shadow,
    /// Cube maps rendered from reflective objects (`env = "dynamic"`).
    Environment,
    Opaque,
    Sky,
    Transparent,
}

impl Pass {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Pass::Shadow => "shadow",
            Pass::Environment => "environment",
            Pass::Opaque => "opaque",
            Pass::Sky => "sky",
            Pass::Transparent => "transparent",
        }
    }
}

/// One draw's statistics in a frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DrawStats {
    pub pass: Pass,
    /// `sky`, or `object N (mesh)`.
    pub name: String,
    pub stats: PipelineStatistics,
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Frame {
    pub color: ColorTarget,
    pub depth: DepthTarget,
    /// One entry per draw, in the order drawn.
    pub draws: Vec<DrawStats>,
}

impl Frame {
    /// The statistics of the draws whose name starts with `prefix`, summed.
    #[must_use]
    pub fn stats_of(&self, prefix: &str) -> PipelineStatistics {
        sum(self.draws.iter().filter(|d| d.name.starts_with(prefix)))
    }

    /// The statistics of one pass, summed over its draws.
    #[must_use]
    pub fn pass_stats(&self, pass: Pass) -> PipelineStatistics {
        sum(self.draws.iter().filter(|d| d.pass == pass))
    }
}

fn sum<'a>(draws: impl Iterator<Item = &'a DrawStats>) -> PipelineStatistics {
    let mut s = PipelineStatistics::default();
    for d in draws {
        s += d.stats;
    }
    s
}

/// One draw of a frame, in [`Scene::draw_order`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawItem {
    Sky,
    /// An index into `Scene::objects`.
    Object(usize),
}

/// What the passes of one view share: shadow maps per light and dynamic environments per object.
struct Resources {
    lights: Vec<ShadedLight>,
    /// Indexed like `Scene::objects`; `None` where the object uses the sky (or is not reflective).
    envs: Vec<Option<Arc<CubeTexture>>>,
}

/// A pipeline as seen through `view`: mirrored views flip the front face so culling keeps the same
/// surfaces.
pub(crate) fn through(view: &View, p: &PipelineState) -> PipelineState {
    let mut p = *p;
    if view.mirrored {
        p.primitive.front_face = match p.primitive.front_face {
            FrontFace::Ccw => FrontFace::Cw,
            FrontFace::Cw => FrontFace::Ccw,
        };
    }
    p
}

impl Scene {
    /// Renders the frame the camera sees. Runs on rayon's current thread pool.
    pub fn render(&self, config: RasterConfig) -> Result<Frame> {
        let mut draws = Vec::new();
        let resources = self.resources(config, &mut draws)?;
        let view = View::from_camera(&self.camera, self.width, self.height);
        let mut frame = self.render_view(&view, self.width, self.height, self.format, &resources, None, config)?;
        draws.append(&mut frame.draws);
        frame.draws = draws;
        Ok(frame)
    }

    /// Renders the six faces of a cube map seen from `at` (each `size` x `size`, in the scene's
    /// output format), oriented so that sampling it in direction d gives what `at` sees in direction
    /// d. `progress` is called after each face.
    pub fn bake_cube(
        &self,
        at: Vec3,
        size: u32,
        config: RasterConfig,
        mut progress: impl FnMut(CubeFace),
    ) -> Result<(CubeMap, Vec<DrawStats>)> {
        let mut draws = Vec::new();
        let resources = self.resources(config, &mut draws)?;
        let cube = self.render_cube(at, size, self.format, &resources, None, config, &mut draws, &mut progress)?;
        Ok((cube, draws))
    }

    /// The colour passes' draws as `view` sees them, shared by every renderer: opaque objects in file
    /// order, the sky after them (or before, for `order = "first"`), then transparent objects back to
    /// front by view depth (a stable sort: ties keep file order). `exclude` leaves one object out.
    #[must_use]
    pub fn draw_order(&self, view: &View, exclude: Option<usize>) -> Vec<DrawItem> {
        let visible = |i: &usize| Some(*i) != exclude;
        let mut order = Vec::with_capacity(self.objects.len() + 1);
        let sky_order = self.sky.as_ref().map(|s| s.order);
        if sky_order == Some(SkyOrder::First) {
            order.push(DrawItem::Sky);
        }
        order.extend(
            (0..self.objects.len()).filter(|i| visible(i) && self.objects[*i].blend.is_none()).map(DrawItem::Object),
        );
        if sky_order == Some(SkyOrder::Last) {
            order.push(DrawItem::Sky);
        }
        let mut transparent: Vec<(usize, f32)> = (0..self.objects.len())
            .filter(|i| visible(i) && self.objects[*i].blend.is_some())
            .map(|i| (i, view.depth_of(self.objects[i].center)))
            .collect();
        transparent.sort_by(|a, b| b.1.total_cmp(&a.1));
        order.extend(transparent.into_iter().map(|(i, _)| DrawItem::Object(i)));
        order
    }

    /// Shadow maps and dynamic environments.
    fn resources(&self, config: RasterConfig, draws: &mut Vec<DrawStats>) -> Result<Resources> {
        let mut lights = Vec::with_capacity(self.lights.len());
        for light in &self.lights {
            let shadow = match light.kind {
                crate::light::LightKind::Point { position } if light.shadow_map_size > 0 => {
                    Some(Arc::new(self.render_shadow(position, light.shadow_map_size, config, draws)?))
                }
                _ => None,
            };
            lights.push(ShadedLight { light: *light, shadow });
        }
        let mut resources = Resources { lights, envs: vec![None; self.objects.len()] };
        // Environments see the other objects with the sky as their own environment (no recursion).
        let mut envs = vec![None; self.objects.len()];
        for (i, ob) in self.objects.iter().enumerate() {
            if let Some(env) = &ob.dynamic_env {
                let mut env_draws = Vec::new();
                let cube = self.render_cube(
                    ob.center,
                    env.size,
                    TextureFormat::Rgba16Float,
                    &resources,
                    Some(i),
                    config,
                    &mut env_draws,
                    &mut |_| {},
                )?;
                for mut d in env_draws {
                    d.pass = Pass::Environment;
                    d.name = format!("{} for {}", d.name, ob.name);
                    draws.push(d);
                }
                envs[i] = Some(Arc::new(CubeTexture::new(cube, env.mip_levels)));
            }
        }
        resources.envs = envs;
        Ok(resources)
    }

    /// A point light's depth cube: the opaque objects from `at`, depth only.
    fn render_shadow(
        &self,
        at: Vec3,
        size: u32,
        config: RasterConfig,
        draws: &mut Vec<DrawStats>,
    ) -> Result<ShadowCube> {
        let mut faces: [Vec<f32>; 6] = Default::default();
        let mut color = ColorTarget::try_new(size, size, TextureFormat::Rgba8Unorm)?;
        for face in CubeFace::ALL {
            let view = View::cube_face(at, face, SHADOW_NEAR, SHADOW_FAR);
            let mut depth = DepthTarget::try_new(size, size, 1.0)?;
            {
                let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), config)?;
                for ob in self.objects.iter().filter(|o| o.blend.is_none()) {
                    let shader = DepthOnlyShader { world_view_projection: view.view_projection * ob.world };
                    let mut p = through(&view, &ob.pipeline);
                    p.depth = Some(DepthState { depth_compare: CompareFunction::Less, depth_write_enabled: true });
                    let stats = pass.draw(&p, &shader, &ob.vertices, &ob.indices)?;
                    draws.push(DrawStats {
                        pass: Pass::Shadow,
                        name: format!("{} into shadow {}", ob.name, face.short_name()),
                        stats,
                    });
                }
            }
            faces[face.index()] = depth.texels().to_vec();
        }
        Ok(ShadowCube { center: at, size, faces })
    }

    #[allow(clippy::too_many_arguments)]
    fn render_cube(
        &self,
        at: Vec3,
        size: u32,
        format: TextureFormat,
        resources: &Resources,
        exclude: Option<usize>,
        config: RasterConfig,
        draws: &mut Vec<DrawStats>,
        progress: &mut dyn FnMut(CubeFace),
    ) -> Result<CubeMap> {
        let near = self.camera.near;
        let far = self.camera.far;
        let mut faces: Vec<Vec<[f32; 4]>> = Vec::with_capacity(6);
        for face in CubeFace::ALL {
            let view = View::cube_face(at, face, near, far);
            let frame = self.render_view(&view, size, size, format, resources, exclude, config)?;
            for mut d in frame.draws {
                d.name = format!("{} (face {})", d.name, face.short_name());
                draws.push(d);
            }
            faces.push(frame.color.texels().to_vec());
            progress(face);
        }
        Ok(CubeMap::from_face_texels(size, format, faces.try_into().expect("six faces")))
    }

    /// The colour passes of one view.
    #[allow(clippy::too_many_arguments)]
    fn render_view(
        &self,
        view: &View,
        width: u32,
        height: u32,
        format: TextureFormat,
        resources: &Resources,
        exclude: Option<usize>,
        config: RasterConfig,
    ) -> Result<Frame> {
        let mut color = ColorTarget::try_new(width, height, format)?;
        color.clear(self.clear_color);
        let mut depth = DepthTarget::try_new(width, height, self.depth_clear)?;
        let mut draws = Vec::new();
        {
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), config)?;
            let draw_sky_now = |pass: &mut RenderPass<'_>, draws: &mut Vec<DrawStats>| -> Result<()> {
                if let Some(sky) = &self.sky {
                    let shader = SkyShader::from_view(view.sky_view_projection, &sky.cube, sky.sampler);
                    let stats = draw_sky(pass, &through(view, &sky.pipeline), &shader)?;
                    draws.push(DrawStats { pass: Pass::Sky, name: "sky".into(), stats });
                }
                Ok(())
            };
            let draw_object = |pass: &mut RenderPass<'_>, i: usize, ob: &Object| -> Result<DrawStats> {
                let mut shader = MaterialShader::new(ob.world, view.view_projection, view.eye, &ob.material);
                shader.lights = &resources.lights;
                shader.ambient = self.ambient;
                shader.env = match (&resources.envs[i], &ob.dynamic_env, &self.sky) {
                    (Some(env), Some(d), _) => Some((env.as_ref(), d.sampler)),
                    (_, _, Some(sky)) => Some((sky.cube.as_ref(), sky.sampler)),
                    _ => None,
                };
                let stats = pass.draw(&through(view, &ob.pipeline), &shader, &ob.vertices, &ob.indices)?;
                let kind = if ob.blend.is_some() { Pass::Transparent } else { Pass::Opaque };
                Ok(DrawStats { pass: kind, name: ob.name.clone(), stats })
            };
            for item in self.draw_order(view, exclude) {
                match item {
                    DrawItem::Sky => draw_sky_now(&mut pass, &mut draws)?,
                    DrawItem::Object(i) => draws.push(draw_object(&mut pass, i, &self.objects[i])?),
                }
            }
        }
        Ok(Frame { color, depth, draws })
    }
}
