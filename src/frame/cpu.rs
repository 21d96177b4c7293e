//! The CPU executor of a [`FramePlan`]: shadow cubes, dynamic environments, then the planned views,
//! each view's draws in the plan's order with the plan's pipeline state (docs/DESIGN.md §6).

use std::sync::Arc;

use glam::Vec3;

use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::Result;
use crate::frame::plan::{DrawId, DrawInputs, DrawItem, Environment, FramePlan, LoadOp, Pass, ViewPlan, ViewTarget};
use crate::pipeline::raster::{RasterConfig, RenderPass};
use crate::pipeline::stats::PipelineStatistics;
use crate::pipeline::target::{ColorTarget, DepthTarget, TextureFormat};
use crate::render::light::ShadowCube;
use crate::render::material::{DepthOnlyShader, MaterialShader, ShadedLight};
use crate::render::sky::draw_sky;
use crate::scene::Scene;

/// One draw's statistics in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrawStats {
    /// Which draw, in the frame plan's terms.
    pub id: DrawId,
    /// What the oracle counted for it.
    pub stats: PipelineStatistics,
}

/// A rendered frame.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The camera's colour target.
    pub color: ColorTarget,
    /// Its depth buffer.
    pub depth: DepthTarget,
    /// One entry per draw, in the order drawn (shadows, environments, then the camera's view).
    pub draws: Vec<DrawStats>,
}

impl Frame {
    /// The statistics of one draw, by id.
    #[must_use]
    pub fn stats(&self, id: DrawId) -> Option<PipelineStatistics> {
        self.draws.iter().find(|d| d.id == id).map(|d| d.stats)
    }

    /// The statistics of the sky's or an object's draw in the camera's view (not in shadow or
    /// environment faces); zero when it was not drawn there.
    #[must_use]
    pub fn stats_of(&self, item: DrawItem) -> PipelineStatistics {
        sum(self.draws.iter().filter(|d| d.id.target == ViewTarget::Camera && d.id.item == item))
    }

    /// The statistics of one pass, summed over its draws in every view.
    #[must_use]
    pub fn pass_stats(&self, pass: Pass) -> PipelineStatistics {
        sum(self.draws.iter().filter(|d| d.id.pass == pass))
    }
}

fn sum<'a>(draws: impl Iterator<Item = &'a DrawStats>) -> PipelineStatistics {
    let mut s = PipelineStatistics::default();
    for d in draws {
        s += d.stats;
    }
    s
}

/// What the passes of one view share: shadow maps per light and dynamic environments per object.
struct CpuResources {
    lights: Vec<ShadedLight>,
    /// Indexed like `Scene::objects`; `None` where the object uses the sky (or is not reflective).
    envs: Vec<Option<Arc<CubeTexture>>>,
}

impl Scene {
    /// Renders the frame the camera sees, on `config.threads` threads (0: rayon's current pool):
    /// [`render_plan`](Self::render_plan) of [`plan`](Self::plan).
    pub fn render(&self, config: RasterConfig) -> Result<Frame> {
        self.render_plan(&self.plan(), config)
    }

    /// Executes `plan`, a plan of this scene (its shadows, environments, then its first view, the
    /// frame returned): attachments, environments and rotations as the plan says, meshes,
    /// materials and lights from the scene.
    pub fn render_plan(&self, plan: &FramePlan, config: RasterConfig) -> Result<Frame> {
        self.check_plan_memory(plan, config)?;
        config.install(|| {
            let mut draws = Vec::new();
            let resources = self.resources(plan, config, &mut draws)?;
            let (color, depth) = self.render_view(&plan.views[0], &resources, config, &mut draws)?;
            Ok(Frame { color, depth, draws })
        })
    }

    /// [`render`](Self::render) into `frame`'s targets, reused (cleared, not reallocated): what a
    /// benchmark or an animation renders frame after frame. `frame` must be a frame of this scene
    /// (its size and format); its statistics are replaced.
    pub fn render_into(&self, frame: &mut Frame, config: RasterConfig) -> Result<()> {
        let plan = self.plan();
        // The frame's own targets exist already; the plan's resources are allocated anew.
        self.check_plan_memory(&plan, config)?;
        let view = &plan.views[0];
        let (color_format, depth_format) = (view.color_format(), view.attachments.depth.format);
        if (frame.color.width(), frame.color.height(), frame.color.format()) != (view.width, view.height, color_format)
            || (frame.depth.width(), frame.depth.height(), frame.depth.format())
                != (view.width, view.height, depth_format)
        {
            return Err(crate::error::Error::InvalidArgument(format!(
                "render_into: the frame is {}x{} {}, the scene renders {}x{} {}",
                frame.color.width(),
                frame.color.height(),
                frame.color.format(),
                view.width,
                view.height,
                color_format
            )));
        }
        config.install(|| {
            frame.draws.clear();
            let resources = self.resources(&plan, config, &mut frame.draws)?;
            // `Load` keeps what the reused frame holds, as a reused texture would.
            if let LoadOp::Clear(c) = view.attachments.color.expect("the camera's view has colour").ops.load {
                frame.color.clear(c);
            }
            if let LoadOp::Clear(d) = view.attachments.depth.ops.load {
                frame.depth.clear_deferred(d);
            }
            // A sky alone leaves the clear deferred; reading the frame's depth writes it out.
            self.draw_view(view, &resources, config, &mut frame.draws, &mut frame.color, &mut frame.depth)
        })
    }

    /// Renders the six faces of a cube map seen from `at` (each `size` x `size`, in the scene's
    /// output format), oriented so that sampling it in direction d gives what `at` sees in direction
    /// d. `progress` is called after each face.
    pub fn bake_cube(
        &self,
        at: Vec3,
        size: u32,
        config: RasterConfig,
        mut progress: impl FnMut(CubeFace) + Send,
    ) -> Result<(CubeMap, Vec<DrawStats>)> {
        self.bake_memory_estimate(at, size).check(config.max_memory, self.path())?;
        config.install(|| {
            let plan = self.plan_bake(at, size);
            let mut draws = Vec::new();
            let resources = self.resources(&plan, config, &mut draws)?;
            let cube = self.render_cube(&plan.views, size, &resources, config, &mut draws, &mut progress)?;
            Ok((cube, draws))
        })
    }

    /// Refuses a frame whose estimate ([`Scene::memory_estimate`] of `plan`) is over the budget.
    fn check_plan_memory(&self, plan: &FramePlan, config: RasterConfig) -> Result<()> {
        let mut need = self.resident_memory();
        need.extend(self.plan_memory(plan));
        need.check(config.max_memory, self.path())
    }

    /// Shadow maps and dynamic environments.
    fn resources(&self, plan: &FramePlan, config: RasterConfig, draws: &mut Vec<DrawStats>) -> Result<CpuResources> {
        let mut lights: Vec<ShadedLight> =
            self.lights.iter().map(|l| ShadedLight { light: *l, shadow: None }).collect();
        for shadow in &plan.shadows {
            let mut faces: [Vec<f32>; 6] = Default::default();
            for (face, view) in CubeFace::ALL.into_iter().zip(&shadow.faces) {
                faces[face.index()] = self.render_depth(view, config, draws)?;
            }
            lights[shadow.light].shadow = Some(Arc::new(ShadowCube { center: shadow.at, size: shadow.size, faces }));
        }
        let mut resources = CpuResources { lights, envs: vec![None; self.objects.len()] };
        // Every environment sees the others' objects with the sky as their environment (the plan
        // leaves the object itself out), so they are rendered against `resources` without any.
        let mut envs = vec![None; self.objects.len()];
        for env in &plan.environments {
            let cube = self.render_cube(&env.faces, env.size, &resources, config, draws, &mut |_| {})?;
            envs[env.object] = Some(Arc::new(CubeTexture::try_new(cube, env.mip_levels)?));
        }
        resources.envs = envs;
        Ok(resources)
    }

    /// One shadow face: its draws, depth only. Returns the depth texels.
    fn render_depth(&self, view: &ViewPlan, config: RasterConfig, draws: &mut Vec<DrawStats>) -> Result<Vec<f32>> {
        // The pass writes colour somewhere: a scratch target nobody reads (the view has none).
        let mut color = ColorTarget::try_new(view.width, view.height, TextureFormat::Rgba8Unorm)?;
        let mut depth = new_depth(view)?;
        {
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), config)?;
            for d in &view.draws {
                let DrawItem::Object(i) = d.id.item else { continue };
                let ob = &self.objects[i];
                let shader = DepthOnlyShader { world_view_projection: view.view.view_projection * ob.world };
                let stats = pass.draw(&d.pipeline, &shader, &ob.vertices, &ob.indices)?;
                draws.push(DrawStats { id: d.id, stats });
            }
        }
        Ok(depth.into_texels())
    }

    /// Six colour views, +X -X +Y -Y +Z -Z, into one cube map.
    #[allow(clippy::too_many_arguments)]
    fn render_cube(
        &self,
        views: &[ViewPlan],
        size: u32,
        resources: &CpuResources,
        config: RasterConfig,
        draws: &mut Vec<DrawStats>,
        progress: &mut dyn FnMut(CubeFace),
    ) -> Result<CubeMap> {
        let mut faces: Vec<Vec<[f32; 4]>> = Vec::with_capacity(6);
        for (face, view) in CubeFace::ALL.into_iter().zip(views) {
            let (color, _) = self.render_view(view, resources, config, draws)?;
            faces.push(color.into_texels());
            progress(face);
        }
        let format = views[0].color_format();
        Ok(CubeMap::from_face_texels(size, format, faces.try_into().expect("six faces")))
    }

    /// The colour passes of one view.
    fn render_view(
        &self,
        plan: &ViewPlan,
        resources: &CpuResources,
        config: RasterConfig,
        draws: &mut Vec<DrawStats>,
    ) -> Result<(ColorTarget, DepthTarget)> {
        let attachment = plan.attachments.color.expect("colour passes draw only into colour views");
        // A new target holds zeros, which is what `Load` of a texture nothing wrote gives.
        let mut color = ColorTarget::try_new(plan.width, plan.height, attachment.format)?;
        if let LoadOp::Clear(c) = attachment.ops.load {
            color.clear(c);
        }
        let mut depth = new_depth(plan)?;
        self.draw_view(plan, resources, config, draws, &mut color, &mut depth)?;
        Ok((color, depth))
    }

    /// The colour passes of one view into targets already cleared.
    fn draw_view(
        &self,
        plan: &ViewPlan,
        resources: &CpuResources,
        config: RasterConfig,
        draws: &mut Vec<DrawStats>,
        color: &mut ColorTarget,
        depth: &mut DepthTarget,
    ) -> Result<()> {
        let view = &plan.view;
        {
            let mut pass = RenderPass::try_new(color, Some(depth), config)?;
            for d in &plan.draws {
                let stats = match d.id.item {
                    DrawItem::Sky => {
                        let sky = self.sky.as_ref().expect("the plan draws a sky only when the scene has one");
                        let DrawInputs::Sky { rotations } = &d.inputs else {
                            unreachable!("a sky draw has sky inputs")
                        };
                        let shader = sky.shader(view.sky_view_projection, rotations);
                        draw_sky(&mut pass, &d.pipeline, &shader)?
                    }
                    DrawItem::Object(i) => {
                        let ob = &self.objects[i];
                        let mut shader = MaterialShader::new(ob.world, view.view_projection, view.eye, &ob.material);
                        shader.lights = &resources.lights;
                        shader.ambient = self.ambient;
                        let DrawInputs::Object { env } = &d.inputs else {
                            unreachable!("an object draw has object inputs")
                        };
                        shader.env = match *env {
                            Environment::Dynamic { object, sampler } => {
                                let cube =
                                    resources.envs[object].as_ref().expect("environments render before their views");
                                Some((cube.as_ref(), sampler))
                            }
                            Environment::Sky { rotation, sampler } => {
                                let sky = self.sky.as_ref().expect("the plan reflects a sky only when there is one");
                                shader.env_rotation = rotation;
                                Some((sky.cube.as_ref(), sampler))
                            }
                            Environment::None => None,
                        };
                        pass.draw(&d.pipeline, &shader, &ob.vertices, &ob.indices)?
                    }
                };
                draws.push(DrawStats { id: d.id, stats });
            }
        }
        Ok(())
    }
}

/// A view's depth target, as its depth attachment says (a clear; `Load` of a new one: zeros).
fn new_depth(view: &ViewPlan) -> Result<DepthTarget> {
    let a = view.attachments.depth;
    let clear = match a.ops.load {
        LoadOp::Clear(d) => d,
        LoadOp::Load => 0.0,
    };
    DepthTarget::try_new_with_format(view.width, view.height, clear, a.format)
}
