//! Encoding a [`FramePlan`](crate::FramePlan): the frame's shared resources, shadow cubes into one
//! atlas, dynamic environments, and each planned view's draws, in the plan's order.

use glam::Vec3;

use super::mips::face_view;
use super::pipelines::PipelineKind;
use super::queries::Recorder;
use super::uniforms::object_uniforms;
use super::upload::MeshBuffers;
use super::GpuRenderer;
use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::Result;
use crate::frame::plan::{
    DrawInputs, DrawItem, Environment, EnvironmentPlan, FramePlan, LoadOp, Operations, StoreOp, ViewPlan,
};
use crate::pipeline::target::TextureFormat;
use crate::render::light::{SHADOW_FAR, SHADOW_NEAR};
use crate::render::mesh::Mesh;
use crate::scene::{Scene, MAX_SKY_LAYERS};
use crate::texture::sampler::FilterMode;
use crate::texture::sampler::Sampler;
use crate::texture::{mip_count, Texture2D};

/// What the passes of one frame share (the CPU executor's `CpuResources`, `frame/cpu.rs`).
pub(super) struct GpuResources {
    /// Per object, and the sky box.
    pub(super) meshes: Vec<MeshBuffers>,
    pub(super) sky_box: MeshBuffers,
    /// The sky's cube (the environment of reflective objects) or a 1x1 stand-in, with its sampler.
    pub(super) sky_env: (wgpu::TextureView, wgpu::Sampler),
    /// A sampler for draws that bind the stand-in and sample nothing.
    pub(super) unused_sampler: wgpu::Sampler,
    /// The samplers the plan's environments name, made once a frame (not once a draw).
    pub(super) env_samplers: Vec<(Sampler, wgpu::Sampler)>,
    /// The sky's layers' cubes and samplers, in order.
    pub(super) sky_layers: Vec<(wgpu::TextureView, wgpu::Sampler)>,
    /// Per object: its dynamic environment, when it has one and it has been rendered.
    pub(super) envs: Vec<Option<wgpu::TextureView>>,
    /// Per object: its base-colour texture, or a white 1x1 stand-in.
    pub(super) textures: Vec<(wgpu::TextureView, wgpu::Sampler, bool)>,
    /// The shadow atlas (1x1 cleared to 1.0 without shadowed lights) and each light's `shadow` vec4.
    pub(super) shadow_atlas: wgpu::TextureView,
    pub(super) light_shadows: Vec<[f32; 4]>,
}

/// What [`GpuRenderer::uploads`] puts on the device for a scene: handles, cheap to clone.
#[derive(Clone)]
pub(super) struct Uploads {
    meshes: Vec<MeshBuffers>,
    sky_box: MeshBuffers,
    sky_env: (wgpu::TextureView, wgpu::Sampler),
    sky_layers: Vec<(wgpu::TextureView, wgpu::Sampler)>,
    textures: Vec<(wgpu::TextureView, wgpu::Sampler, bool)>,
}

/// The shadowed lights (indices into `Scene::lights`, one atlas row each) and the atlas tile: the
/// largest shadow map, so every face fits its tile (1 without shadowed lights).
pub(super) fn shadow_atlas_layout(plan: &FramePlan) -> (u32, u32) {
    let tile = plan.shadows.iter().map(|s| s.size).max().unwrap_or(1);
    (plan.shadows.len() as u32, tile)
}

impl GpuResources {
    /// The sampler made for `s` ([`GpuRenderer::env_samplers`] made one for every environment of
    /// the plan).
    fn env_sampler(&self, s: &Sampler) -> &wgpu::Sampler {
        &self.env_samplers.iter().find(|(k, _)| k == s).expect("a sampler for every planned environment").1
    }
}

impl GpuRenderer {
    /// One sampler for each distinct sampler the plan's environments name.
    fn env_samplers(&self, plan: &FramePlan) -> Vec<(Sampler, wgpu::Sampler)> {
        let mut out: Vec<(Sampler, wgpu::Sampler)> = Vec::new();
        let views = plan.shadows.iter().flat_map(|s| &s.faces).chain(plan.environments.iter().flat_map(|e| &e.faces));
        for d in views.chain(&plan.views).flat_map(|v| &v.draws) {
            if let DrawInputs::Object { env: Environment::Sky { sampler, .. } | Environment::Dynamic { sampler, .. } } =
                d.inputs
            {
                if !out.iter().any(|(k, _)| *k == sampler) {
                    out.push((sampler, self.sampler(&sampler)));
                }
            }
        }
        out
    }

    /// Shadow maps, textures and dynamic environments, encoded into `encoder` in the CPU's order.
    pub(super) fn resources(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &FramePlan,
        rec: &mut Recorder,
    ) -> Result<GpuResources> {
        let uploads = self.uploads(scene)?;
        self.resources_from(encoder, scene, plan, uploads, rec)
    }

    /// What a frame of `scene` reads and does not draw: the sky's cube, textures, meshes and the sky
    /// box, uploaded (once for many frames, when a benchmark times only the drawing).
    pub(super) fn uploads(&self, scene: &Scene) -> Result<Uploads> {
        let sky_env = match &scene.sky {
            Some(sky) => (self.upload_cube(&sky.cube), self.sampler(&sky.sampler)),
            None => {
                let one = CubeTexture::new(CubeMap::try_from_fn(1, TextureFormat::Rgba8Unorm, |_, _, _| [0.0; 4])?, 1);
                (self.upload_cube(&one), self.sampler(&Sampler::new(FilterMode::Nearest, Default::default())))
            }
        };
        let sky_layers = scene
            .sky
            .iter()
            .flat_map(|s| &s.layers)
            .map(|l| (self.upload_cube(&l.cube), self.sampler(&l.sampler)))
            .collect();
        let white = Texture2D::try_from_fn(1, 1, TextureFormat::Rgba8Unorm, |_, _| [1.0; 4])?;
        let white_view = self.upload_texture(&white);
        let textures = scene
            .objects
            .iter()
            .map(|o| match &o.material.texture {
                Some((t, s)) => (self.upload_texture(t), self.sampler(s), true),
                None => {
                    (white_view.clone(), self.sampler(&Sampler::new(FilterMode::Nearest, Default::default())), false)
                }
            })
            .collect();
        let meshes: Vec<MeshBuffers> =
            scene.objects.iter().map(|o| self.upload_mesh(&o.vertices, &o.indices)).collect();
        let sky = Mesh::sky_box();
        let sky_vertices: Vec<crate::render::material::MeshVertex> = sky
            .positions
            .iter()
            .map(|&position| crate::render::material::MeshVertex { position, normal: Vec3::ZERO, uv: [0.0; 2] })
            .collect();
        let sky_box = self.upload_mesh(&sky_vertices, &sky.indices);
        Ok(Uploads { meshes, sky_box, sky_env, sky_layers, textures })
    }

    /// The frame's own passes over `uploads`: shadow maps and dynamic environments.
    pub(super) fn resources_from(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &FramePlan,
        uploads: Uploads,
        rec: &mut Recorder,
    ) -> Result<GpuResources> {
        let Uploads { meshes, sky_box, sky_env, sky_layers, textures } = uploads;
        let (shadow_atlas, light_shadows) = self.encode_shadows(encoder, scene, plan, &meshes, rec);
        let mut res = GpuResources {
            meshes,
            sky_box,
            sky_env,
            unused_sampler: self.sampler(&Sampler::new(FilterMode::Nearest, Default::default())),
            env_samplers: self.env_samplers(plan),
            sky_layers,
            envs: vec![None; scene.objects.len()],
            textures,
            shadow_atlas,
            light_shadows,
        };
        // Environments see the other objects with the sky as their own environment (no recursion).
        let mut envs = vec![None; scene.objects.len()];
        for env in &plan.environments {
            envs[env.object] = Some(self.encode_environment(encoder, scene, env, &res, rec));
        }
        res.envs = envs;
        Ok(res)
    }

    /// Every shadowed point light's depth cube, into one atlas: the plan's shadow k, face f at
    /// (f * tile, k * tile). Returns the atlas and each light's `shadow` uniform.
    pub(super) fn encode_shadows(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &FramePlan,
        meshes: &[MeshBuffers],
        rec: &mut Recorder,
    ) -> (wgpu::TextureView, Vec<[f32; 4]>) {
        let (rows, tile) = shadow_atlas_layout(plan);
        let (aw, ah) = if rows == 0 { (1, 1) } else { (6 * tile, rows * tile) };
        let atlas =
            self.target("shadow atlas", aw, ah, wgpu::TextureFormat::R32Uint, wgpu::TextureUsages::TEXTURE_BINDING);
        let atlas_view = atlas.create_view(&Default::default());
        // Every shadow face of a plan has the same depth attachment (depth32float, cleared to the
        // far plane): one atlas holds them all, cleared once; each face then draws into its tile.
        let faces = plan.shadows.iter().flat_map(|s| &s.faces);
        let attachment = faces.clone().next().map(|f| f.attachments.depth);
        debug_assert!(faces.clone().all(|f| Some(f.attachments.depth) == attachment), "one shadow attachment");
        let (format, clear) = match attachment.map(|a| (a.format, a.ops.load)) {
            Some((format, LoadOp::Clear(d))) => (format, d),
            Some((format, LoadOp::Load)) => (format, 0.0),
            None => (crate::pipeline::target::DepthFormat::Depth32Float, 1.0),
        };
        let depth_format = super::pipelines::wgpu_depth_format(format);
        let depth = self.target("shadow depth", aw, ah, depth_format, wgpu::TextureUsages::empty());
        let depth_view = depth.create_view(&Default::default());
        let mut light_shadows = vec![[0.0; 4]; scene.lights.len()];
        {
            let _clear = self.depth_pass(encoder, &atlas_view, &depth_view, Some(clear));
        }
        for (row, shadow) in plan.shadows.iter().enumerate() {
            let size = shadow.size;
            light_shadows[shadow.light] = [1.0, size as f32, (row as u32 * tile) as f32, tile as f32];
            for (face, view) in CubeFace::ALL.into_iter().zip(&shadow.faces) {
                let draws: Vec<(wgpu::RenderPipeline, wgpu::BindGroup, &MeshBuffers)> = view
                    .draws
                    .iter()
                    .filter_map(|d| match d.id.item {
                        DrawItem::Object(i) => Some((d, i)),
                        DrawItem::Sky => None,
                    })
                    .map(|(d, i)| {
                        let ob = &scene.objects[i];
                        let pipeline = self.depth_only_pipeline(&d.pipeline);
                        let uniforms =
                            self.uniforms(&object_uniforms(scene, &view.view, ob, [0.0; 4], &[], glam::Mat3::IDENTITY));
                        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some("depth only"),
                            layout: &self.layouts.depth,
                            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
                        });
                        (pipeline, bind_group, &meshes[i])
                    })
                    .collect();
                let queries = self.query_set(rec, view.draws.iter().map(|d| d.id).collect());
                {
                    let mut pass = self.depth_pass(encoder, &atlas_view, &depth_view, None);
                    let (x, y) = (face.index() as u32 * tile, row as u32 * tile);
                    pass.set_viewport(x as f32, y as f32, size as f32, size as f32, 0.0, 1.0);
                    pass.set_scissor_rect(x, y, size, size);
                    for (q, (pipeline, bind_group, mesh)) in draws.iter().enumerate() {
                        pass.set_pipeline(pipeline);
                        pass.set_bind_group(0, bind_group, &[]);
                        mesh.draw(&mut pass, queries.as_ref().map(|qs| (&qs.set, q as u32)));
                    }
                }
                self.resolve(encoder, queries);
            }
        }
        (atlas_view, light_shadows)
    }

    /// A pass over the shadow atlas (its r32uint copy of depth and its depth buffer), both cleared
    /// to `clear` when it is given.
    pub(super) fn depth_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        atlas: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        clear: Option<f32>,
    ) -> wgpu::RenderPass<'e> {
        let (color_load, depth_load) = match clear {
            // The depth's bits, as the atlas keeps them.
            Some(d) => {
                let bits = f64::from(d.to_bits());
                (wgpu::LoadOp::Clear(wgpu::Color { r: bits, g: 0.0, b: 0.0, a: 0.0 }), wgpu::LoadOp::Clear(d))
            }
            None => (wgpu::LoadOp::Load, wgpu::LoadOp::Load),
        };
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow face"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: atlas,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: color_load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: depth_load, store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            ..Default::default()
        })
    }

    /// A dynamic environment as the plan has it: six faces into an rgba16float cube texture, then
    /// the mip chain.
    pub(super) fn encode_environment(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        env: &EnvironmentPlan,
        res: &GpuResources,
        rec: &mut Recorder,
    ) -> wgpu::TextureView {
        let format = env.faces[0].color_format();
        let levels = mip_count(env.mip_levels, env.size, env.size);
        let texture =
            self.renderable_cube("dynamic environment", env.size, levels, format, wgpu::TextureUsages::empty());
        for (face, view) in CubeFace::ALL.into_iter().zip(&env.faces) {
            let target = face_view(&texture, face, 0);
            self.encode_view(encoder, scene, view, &target, res, rec);
        }
        self.encode_mips(encoder, &texture, levels, format);
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    }

    /// The colour passes of one planned view into `target` (of `format`), as the CPU's `render_view`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn encode_view(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &ViewPlan,
        target: &wgpu::TextureView,
        res: &GpuResources,
        rec: &mut Recorder,
    ) {
        let color = plan.attachments.color.expect("colour passes draw only into colour views");
        let (format, depth_attachment) = (color.format, plan.attachments.depth);
        let (w, h, view) = (plan.width, plan.height, &plan.view);
        let depth_format = super::pipelines::wgpu_depth_format(depth_attachment.format);
        let depth = self.target("depth", w, h, depth_format, wgpu::TextureUsages::empty());
        let depth_view = depth.create_view(&Default::default());

        // Everything a draw needs, created before the pass borrows it.
        struct Draw<'a> {
            pipeline: wgpu::RenderPipeline,
            bind_group: wgpu::BindGroup,
            mesh: &'a MeshBuffers,
            blend_constant: [f32; 4],
        }
        let mut draws = Vec::new();
        for d in &plan.draws {
            match d.id.item {
                DrawItem::Sky => {
                    let sky = scene.sky.as_ref().expect("a sky draw only when the scene has a sky");
                    let DrawInputs::Sky { rotations } = &d.inputs else { unreachable!("a sky draw has sky inputs") };
                    let kind = super::uniforms::sky_variant(sky, rotations);
                    let pipeline = self.pipeline(kind, &d.pipeline, format, depth_attachment.format);
                    let uniforms =
                        self.uniforms(&super::uniforms::sky_uniforms(view.sky_view_projection, sky, rotations));
                    // The sky's cube map, its layers, and the sky's again in the slots no layer uses.
                    let cubes: Vec<&(wgpu::TextureView, wgpu::Sampler)> = std::iter::once(&res.sky_env)
                        .chain(&res.sky_layers)
                        .chain(std::iter::repeat(&res.sky_env))
                        .take(1 + MAX_SKY_LAYERS)
                        .collect();
                    let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }];
                    for (k, (view, sampler)) in cubes.into_iter().enumerate() {
                        let binding = 1 + 2 * k as u32;
                        entries
                            .push(wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) });
                        entries.push(wgpu::BindGroupEntry {
                            binding: binding + 1,
                            resource: wgpu::BindingResource::Sampler(sampler),
                        });
                    }
                    let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("sky"),
                        layout: &self.layouts.sky,
                        entries: &entries,
                    });
                    draws.push(Draw { pipeline, bind_group, mesh: &res.sky_box, blend_constant: [0.0; 4] });
                }
                DrawItem::Object(i) => {
                    let ob = &scene.objects[i];
                    let pipeline = self.pipeline(PipelineKind::Object, &d.pipeline, format, depth_attachment.format);
                    let DrawInputs::Object { env } = &d.inputs else {
                        unreachable!("an object draw has object inputs")
                    };
                    // The stand-in cube where nothing is reflected: bound, never sampled.
                    let (env, env_sampler, has_env, env_rotation) = match *env {
                        Environment::Dynamic { object, sampler } => {
                            let v = res.envs[object].as_ref().expect("environments are encoded before their views");
                            (v, res.env_sampler(&sampler), true, glam::Mat3::IDENTITY)
                        }
                        Environment::Sky { rotation, sampler } => {
                            (&res.sky_env.0, res.env_sampler(&sampler), true, rotation.unwrap_or(glam::Mat3::IDENTITY))
                        }
                        Environment::None => (&res.sky_env.0, &res.unused_sampler, false, glam::Mat3::IDENTITY),
                    };
                    let (texture, texture_sampler, textured) = &res.textures[i];
                    let (a, b) = crate::render::view::cube_face_depth(SHADOW_NEAR, SHADOW_FAR);
                    let extra = [f32::from(u8::from(*textured)), a, b, f32::from(u8::from(has_env))];
                    let uniforms =
                        self.uniforms(&object_uniforms(scene, view, ob, extra, &res.light_shadows, env_rotation));
                    let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("object"),
                        layout: &self.layouts.object,
                        entries: &[
                            wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(env) },
                            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(env_sampler) },
                            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(texture) },
                            wgpu::BindGroupEntry {
                                binding: 4,
                                resource: wgpu::BindingResource::Sampler(texture_sampler),
                            },
                            wgpu::BindGroupEntry {
                                binding: 5,
                                resource: wgpu::BindingResource::TextureView(&res.shadow_atlas),
                            },
                        ],
                    });
                    draws.push(Draw {
                        pipeline,
                        bind_group,
                        mesh: &res.meshes[i],
                        blend_constant: d.pipeline.blend_constant,
                    });
                }
            }
        }
        let queries = self.query_set(rec, plan.draws.iter().map(|d| d.id).collect());
        {
            let color_ops = wgpu_ops(color.ops, |c| wgpu::Color {
                r: f64::from(c[0]),
                g: f64::from(c[1]),
                b: f64::from(c[2]),
                a: f64::from(c[3]),
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("colour passes"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: color_ops,
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu_ops(depth_attachment.ops, |d| d)),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            for (q, d) in draws.iter().enumerate() {
                pass.set_pipeline(&d.pipeline);
                pass.set_bind_group(0, &d.bind_group, &[]);
                let k = d.blend_constant;
                pass.set_blend_constant(wgpu::Color { r: k[0] as f64, g: k[1] as f64, b: k[2] as f64, a: k[3] as f64 });
                d.mesh.draw(&mut pass, queries.as_ref().map(|qs| (&qs.set, q as u32)));
            }
        }
        self.resolve(encoder, queries);
    }
}

/// The plan's load and store as wgpu's, the clear value converted by `value`.
fn wgpu_ops<V: Copy, W>(ops: Operations<V>, value: impl Fn(V) -> W) -> wgpu::Operations<W> {
    wgpu::Operations {
        load: match ops.load {
            LoadOp::Clear(v) => wgpu::LoadOp::Clear(value(v)),
            LoadOp::Load => wgpu::LoadOp::Load,
        },
        store: match ops.store {
            StoreOp::Store => wgpu::StoreOp::Store,
            StoreOp::Discard => wgpu::StoreOp::Discard,
        },
    }
}
