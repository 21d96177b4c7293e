//! The wgpu renderer (feature `gpu`): the same [`Scene`]s on a GPU, so a driver can be diffed against
//! the CPU oracle. One scene model: the GPU executes the oracle's [`crate::FramePlan`], the pipeline
//! state converts into wgpu's one to one (`convert.rs`), and the WGSL beside this file mirrors the
//! CPU shaders term for term (`sky.wgsl`, `object.wgsl`, `mip.wgsl`).
//!
//! A frame has the plan's passes in the plan's order (`plan.rs`): cube shadow maps of shadowed point
//! lights (depth only, into one atlas), dynamic environments (six faces into a cube texture, then its
//! mip chain by the CPU's box rule), the opaque objects, the sky, and the transparent objects.
//!
//! Headless: no window or surface. The adapter comes from `WGPU_BACKEND` (e.g. `vulkan`, `gl`) when
//! set, any otherwise; `WGPU_ADAPTER_NAME` picks one by name. Readback removes wgpu's row padding
//! for any width. Where the adapter has pipeline-statistics queries, each draw's counts are read back.

mod convert;
mod probe;

use std::borrow::Cow;

use glam::Vec3;
use wgpu::util::DeviceExt;

use crate::cube::{CubeFace, CubeMap, CubeTexture, FilterMode};
use crate::error::{Error, Result};
use crate::light::{LightKind, SHADOW_FAR, SHADOW_NEAR};
use crate::material::MaterialKind;
use crate::mesh::Mesh;
use crate::plan::{DrawId, DrawItem, EnvironmentPlan, FramePlan, ViewPlan};
use crate::sampler::Sampler;
use crate::scene::{Object, Scene};
use crate::state::{BlendState, DepthState, PipelineState, PrimitiveState};
use crate::target::{ColorTarget, TextureFormat};
use crate::texture::{mip_count, Texture2D};
use crate::view::View;

use convert::bytes_per_texel;

/// The most lights `object.wgsl` takes.
pub const MAX_GPU_LIGHTS: usize = 8;

fn gpu_error(message: impl Into<String>) -> Error {
    Error::Gpu(message.into())
}

/// What a GPU's pipeline-statistics query counts for one draw (wgpu's `PipelineStatisticsTypes`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuPipelineStatistics {
    pub vertex_shader_invocations: u64,
    /// Triangles assembled (the oracle's `primitives_in`).
    pub clipper_invocations: u64,
    /// Triangles that left the clipper to be rasterized.
    pub clipper_primitives_out: u64,
    /// Fragment shader invocations, helper lanes included where the driver counts them.
    pub fragment_shader_invocations: u64,
}

impl std::fmt::Display for GpuPipelineStatistics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "vertices {}, primitives in {}, primitives out {}, fragment invocations {}",
            self.vertex_shader_invocations,
            self.clipper_invocations,
            self.clipper_primitives_out,
            self.fragment_shader_invocations
        )
    }
}

/// One GPU draw's statistics, under the same id as the oracle's [`crate::DrawStats`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpuDrawStats {
    pub id: DrawId,
    pub stats: GpuPipelineStatistics,
}

/// A frame rendered on the GPU.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    pub color: ColorTarget,
    /// Every draw's counts, in the order drawn; `None` where the adapter has no pipeline-statistics
    /// queries or they were not asked for.
    pub draws: Option<Vec<GpuDrawStats>>,
}

/// Bind group and pipeline layouts, made once per device.
struct Layouts {
    sky: wgpu::BindGroupLayout,
    object: wgpu::BindGroupLayout,
    depth: wgpu::BindGroupLayout,
    mip: wgpu::BindGroupLayout,
    sky_pipeline: wgpu::PipelineLayout,
    object_pipeline: wgpu::PipelineLayout,
    depth_pipeline: wgpu::PipelineLayout,
    mip_pipeline: wgpu::PipelineLayout,
}

/// A headless wgpu device.
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    sky_module: wgpu::ShaderModule,
    object_module: wgpu::ShaderModule,
    mip_module: wgpu::ShaderModule,
    layouts: Layouts,
    pipelines: std::sync::Mutex<std::collections::HashMap<PipelineKey, wgpu::RenderPipeline>>,
}

/// A mesh's vertex and index buffers, uploaded once per frame.
struct MeshBuffers {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl MeshBuffers {
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, query: Option<(&wgpu::QuerySet, u32)>) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        if let Some((set, index)) = query {
            pass.begin_pipeline_statistics_query(set, index);
        }
        pass.draw_indexed(0..self.count, 0, 0..1);
        if query.is_some() {
            pass.end_pipeline_statistics_query();
        }
    }
}

/// Render pipelines by what makes them differ: lavapipe compiles each one, so a frame drawing the
/// same state many times (six faces of each shadow and environment) builds it once.
type PipelineKey = (PipelineKind, TextureFormat, PrimitiveState, Option<DepthState>, Option<BlendState>);

/// What the passes of one frame share (mirrors `frame.rs`'s `Resources`).
struct Resources {
    /// Per object, and the sky box.
    meshes: Vec<MeshBuffers>,
    sky_box: MeshBuffers,
    /// The sky's cube (the environment of reflective objects) or a 1x1 stand-in, with its sampler.
    sky_env: (wgpu::TextureView, wgpu::Sampler),
    has_sky: bool,
    /// Per object: its dynamic environment, when it has one and it has been rendered.
    envs: Vec<Option<(wgpu::TextureView, wgpu::Sampler)>>,
    /// Per object: its base-colour texture, or a white 1x1 stand-in.
    textures: Vec<(wgpu::TextureView, wgpu::Sampler, bool)>,
    /// The shadow atlas (1x1 cleared to 1.0 without shadowed lights) and each light's `shadow` vec4.
    shadow_atlas: wgpu::TextureView,
    light_shadows: Vec<[f32; 4]>,
}

/// Pipeline-statistics queries of a frame: one query set per render pass, resolved after it.
struct Recorder {
    enabled: bool,
    passes: Vec<(wgpu::Buffer, Vec<DrawId>)>,
}

impl Recorder {
    fn new(enabled: bool) -> Self {
        Self { enabled, passes: Vec::new() }
    }
}

/// A texture copy on its way back: the buffer, the tight and padded row sizes in bytes, the rows.
struct Readback {
    buffer: wgpu::Buffer,
    row: u32,
    padded: u32,
    height: u32,
}

/// One render pass's pipeline-statistics queries and the buffer their results are copied to.
struct Queries {
    set: wgpu::QuerySet,
    count: u32,
    readback: wgpu::Buffer,
}

const STAT_BYTES: u64 = 4 * 8;

impl GpuRenderer {
    /// Opens the adapter `WGPU_BACKEND` / `WGPU_ADAPTER_NAME` select (any, without them).
    pub fn new() -> Result<Self> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None))
            .map_err(|e| gpu_error(format!("no GPU adapter: {e}")))?;
        Self::open(adapter)
    }

    /// Opens the first adapter of `backends` (e.g. `wgpu::Backends::GL`).
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| gpu_error(format!("no {backends:?} adapter: {e}")))?;
        Self::open(adapter)
    }

    fn open(adapter: wgpu::Adapter) -> Result<Self> {
        let info = adapter.get_info();
        let features =
            adapter.features() & (wgpu::Features::FLOAT32_FILTERABLE | wgpu::Features::PIPELINE_STATISTICS_QUERY);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("skyrast"),
            required_features: features,
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| gpu_error(format!("{} ({:?}): cannot open a device: {e}", info.name, info.backend)))?;
        if info.backend == wgpu::Backend::Gl {
            enable_seamless_cube_maps(&device);
        }
        let module = |label: &'static str, source: &'static str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(source)),
            })
        };
        let sky_module = module("sky.wgsl", include_str!("sky.wgsl"));
        let object_module = module("object.wgsl", include_str!("object.wgsl"));
        let mip_module = module("mip.wgsl", include_str!("mip.wgsl"));
        let layouts = Layouts::new(&device);
        let pipelines = Default::default();
        Ok(Self { device, queue, info, sky_module, object_module, mip_module, layouts, pipelines })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    #[must_use]
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// The backend in lower case, e.g. `vulkan` or `gl`.
    #[must_use]
    pub fn backend_name(&self) -> String {
        format!("{:?}", self.info.backend).to_lowercase()
    }

    /// Whether [`GpuRenderer::render_frame`] can read back pipeline statistics on this adapter.
    #[must_use]
    pub fn has_pipeline_statistics(&self) -> bool {
        self.device.features().contains(wgpu::Features::PIPELINE_STATISTICS_QUERY)
    }

    /// Renders the frame the scene's camera sees, and reads it back.
    pub fn render(&self, scene: &Scene) -> Result<ColorTarget> {
        Ok(self.render_frame(scene, false)?.color)
    }

    /// [`GpuRenderer::render`], with each draw's pipeline statistics when `stats` is set and the
    /// adapter has the queries.
    pub fn render_frame(&self, scene: &Scene, stats: bool) -> Result<GpuFrame> {
        let plan = scene.plan();
        self.check_supported(scene, &plan)?;
        self.scoped(|| {
            let mut rec = Recorder::new(stats && self.has_pipeline_statistics());
            let mut encoder = self.encoder("frame");
            let res = self.resources(&mut encoder, scene, &plan, &mut rec)?;
            let (w, h) = (scene.width, scene.height);
            let color = self.target("colour target", w, h, scene.format.into(), wgpu::TextureUsages::COPY_SRC);
            let target = color.create_view(&Default::default());
            self.encode_view(&mut encoder, scene, &plan.views[0], &target, scene.format, &res, &mut rec);
            let bytes = self.read_back(encoder, &[&color], w, h, scene.format)?;
            let draws = self.read_stats(rec)?;
            Ok(GpuFrame { color: ColorTarget::try_from_bytes(w, h, scene.format, &bytes[0])?, draws })
        })
    }

    /// The GPU's [`Scene::bake_cube`]: six `size` x `size` faces seen from `at`, in the scene's format.
    pub fn bake_cube(&self, scene: &Scene, at: Vec3, size: u32) -> Result<(CubeMap, Option<Vec<GpuDrawStats>>)> {
        let plan = scene.plan_bake(at, size);
        self.check_supported(scene, &plan)?;
        self.scoped(|| {
            let mut rec = Recorder::new(self.has_pipeline_statistics());
            let mut encoder = self.encoder("bake");
            let res = self.resources(&mut encoder, scene, &plan, &mut rec)?;
            let faces: Vec<wgpu::Texture> = CubeFace::ALL
                .iter()
                .map(|f| {
                    self.target(
                        &format!("face {}", f.short_name()),
                        size,
                        size,
                        scene.format.into(),
                        wgpu::TextureUsages::COPY_SRC,
                    )
                })
                .collect();
            for (view, texture) in plan.views.iter().zip(&faces) {
                let target = texture.create_view(&Default::default());
                self.encode_view(&mut encoder, scene, view, &target, scene.format, &res, &mut rec);
            }
            let refs: Vec<&wgpu::Texture> = faces.iter().collect();
            let bytes = self.read_back(encoder, &refs, size, size, scene.format)?;
            let mut texels = Vec::with_capacity(6);
            for b in &bytes {
                texels.push(ColorTarget::try_from_bytes(size, size, scene.format, b)?.texels().to_vec());
            }
            let cube = CubeMap::from_face_texels(size, scene.format, texels.try_into().expect("six faces"));
            Ok((cube, self.read_stats(rec)?))
        })
    }

    /// Runs `f` under a validation error scope, so a wgpu validation error is an error, not a panic.
    fn scoped<T>(&self, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = f();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_error(format!("{}: {e}", self.adapter_name())));
        }
        result
    }

    fn encoder(&self, label: &str) -> wgpu::CommandEncoder {
        self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Refuses, naming it, what this adapter or the GPU path cannot render.
    fn check_supported(&self, scene: &Scene, plan: &FramePlan) -> Result<()> {
        if scene.lights.len() > MAX_GPU_LIGHTS {
            return Err(Error::GpuUnsupported(format!(
                "{} lights: the GPU path takes at most {MAX_GPU_LIGHTS}",
                scene.lights.len()
            )));
        }
        let float32 = |f: TextureFormat| f == TextureFormat::Rgba32Float;
        let sampled_float32 = scene.sky.as_ref().is_some_and(|s| float32(s.cube.base().format()))
            || scene.objects.iter().any(|o| o.material.texture.as_ref().is_some_and(|(t, _)| float32(t.format())));
        if sampled_float32 && !self.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
            return Err(Error::GpuUnsupported(format!(
                "{}: filtering rgba32float textures needs FLOAT32_FILTERABLE, which this adapter lacks",
                self.adapter_name()
            )));
        }
        let max = self.device.limits().max_texture_dimension_2d;
        let (rows, tile) = shadow_atlas_layout(plan);
        if 6 * tile > max || rows * tile > max {
            return Err(Error::GpuUnsupported(format!(
                "{}: a shadow atlas of {}x{} exceeds the adapter's {max}",
                self.adapter_name(),
                6 * tile,
                rows * tile
            )));
        }
        Ok(())
    }

    /// Shadow maps, textures and dynamic environments, encoded into `encoder` in the CPU's order.
    fn resources(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &FramePlan,
        rec: &mut Recorder,
    ) -> Result<Resources> {
        let sky_env = match &scene.sky {
            Some(sky) => (self.upload_cube(&sky.cube), self.sampler(&sky.sampler)),
            None => {
                let one = CubeTexture::new(CubeMap::try_from_fn(1, TextureFormat::Rgba8Unorm, |_, _, _| [0.0; 4])?, 1);
                (self.upload_cube(&one), self.sampler(&Sampler::new(FilterMode::Nearest, Default::default())))
            }
        };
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
        let sky_vertices: Vec<crate::material::MeshVertex> = sky
            .positions
            .iter()
            .map(|&position| crate::material::MeshVertex { position, normal: Vec3::ZERO, uv: [0.0; 2] })
            .collect();
        let sky_box = self.upload_mesh(&sky_vertices, &sky.indices);
        let (shadow_atlas, light_shadows) = self.encode_shadows(encoder, scene, plan, &meshes, rec);
        let mut res = Resources {
            meshes,
            sky_box,
            sky_env,
            has_sky: scene.sky.is_some(),
            envs: vec![None; scene.objects.len()],
            textures,
            shadow_atlas,
            light_shadows,
        };
        // Environments see the other objects with the sky as their own environment (no recursion).
        let mut envs = vec![None; scene.objects.len()];
        for env in &plan.environments {
            let dynamic = scene.objects[env.object].dynamic_env.as_ref().expect("planned for an object that has one");
            let sampler = self.sampler(&dynamic.sampler);
            envs[env.object] = Some((self.encode_environment(encoder, scene, env, &res, rec), sampler));
        }
        res.envs = envs;
        Ok(res)
    }

    /// Every shadowed point light's depth cube, into one atlas: the plan's shadow k, face f at
    /// (f * tile, k * tile). Returns the atlas and each light's `shadow` uniform.
    fn encode_shadows(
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
        let depth =
            self.target("shadow depth", aw, ah, wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::empty());
        let depth_view = depth.create_view(&Default::default());
        let mut light_shadows = vec![[0.0; 4]; scene.lights.len()];
        // Cleared once to the far plane; each face then draws into its own tile.
        {
            let _clear = self.depth_pass(encoder, &atlas_view, &depth_view, true);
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
                        let uniforms = self.uniforms(&object_uniforms(scene, &view.view, ob, [0.0; 4], &[]));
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
                    let mut pass = self.depth_pass(encoder, &atlas_view, &depth_view, false);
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

    /// A pass over the shadow atlas (its r32uint copy of depth and its depth buffer), cleared to
    /// the far plane when `clear` is set.
    fn depth_pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        atlas: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        clear: bool,
    ) -> wgpu::RenderPass<'e> {
        let (color_load, depth_load) = if clear {
            // 1.0's bits: the far plane.
            let far = f64::from(1.0f32.to_bits());
            (wgpu::LoadOp::Clear(wgpu::Color { r: far, g: 0.0, b: 0.0, a: 0.0 }), wgpu::LoadOp::Clear(1.0))
        } else {
            (wgpu::LoadOp::Load, wgpu::LoadOp::Load)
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
    fn encode_environment(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        env: &EnvironmentPlan,
        res: &Resources,
        rec: &mut Recorder,
    ) -> wgpu::TextureView {
        let format = TextureFormat::Rgba16Float;
        let levels = mip_count(env.mip_levels, env.size, env.size);
        let texture =
            self.renderable_cube("dynamic environment", env.size, levels, format, wgpu::TextureUsages::empty());
        for (face, view) in CubeFace::ALL.into_iter().zip(&env.faces) {
            let target = face_view(&texture, face, 0);
            self.encode_view(encoder, scene, view, &target, format, res, rec);
        }
        self.encode_mips(encoder, &texture, levels, format);
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    }

    /// A cube texture of `levels` levels that can be rendered into, face by face and level by level.
    fn renderable_cube(
        &self,
        label: &str,
        size: u32,
        levels: u32,
        format: TextureFormat,
        extra: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: format.into(),
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | extra,
            view_formats: &[],
        })
    }

    /// Levels 1..`levels` of every face from the level above, by `mip.wgsl` (the CPU's box rule).
    fn encode_mips(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        levels: u32,
        format: TextureFormat,
    ) {
        let pipeline = self.mip_pipeline(format);
        let nearest = self.sampler(&Sampler::new(FilterMode::Nearest, Default::default()));
        for level in 1..levels {
            // The level above as a cube of its own: no overlap with the level being written.
            let source = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("mip source"),
                dimension: Some(wgpu::TextureViewDimension::Cube),
                base_mip_level: level - 1,
                mip_level_count: Some(1),
                ..Default::default()
            });
            for face in CubeFace::ALL {
                let uniforms =
                    self.buffer(&u32s_to_bytes(&[face.index() as u32, 0, 0, 0]), wgpu::BufferUsages::UNIFORM);
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("mip source"),
                    layout: &self.layouts.mip,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&source) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&nearest) },
                        wgpu::BindGroupEntry { binding: 2, resource: uniforms.as_entire_binding() },
                    ],
                });
                let target = face_view(texture, face, level);
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("mip level"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &target,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
    }

    /// The mip chain the GPU builds for a cube map (as dynamic environments get theirs): `base`
    /// uploaded, levels 1.. rendered by `mip.wgsl`, every level read back. `levels` counts as in
    /// [`CubeTexture::new`] (0 = the full chain), whose CPU chain this must equal. `base` must be in a
    /// renderable format (`rgba8unorm`, `rgba8unorm-srgb` or `rgba16float`).
    ///
    /// Not on wgpu's GL backend, which cannot copy out of a cube texture (wgpu-hal 30 logs "Not
    /// implemented yet: cubemap texture copy to buffer" and copies nothing); there the chains are
    /// checked through the frames that sample them.
    pub fn cube_mips(&self, base: &CubeMap, levels: u32) -> Result<CubeTexture> {
        let format = base.format();
        if format == TextureFormat::Rgba32Float {
            return Err(Error::GpuUnsupported("rgba32float cube maps cannot be rendered into here".into()));
        }
        if self.info.backend == wgpu::Backend::Gl {
            return Err(Error::GpuUnsupported(format!(
                "{}: wgpu's GL backend cannot copy out of cube textures",
                self.adapter_name()
            )));
        }
        self.scoped(|| {
            let size = base.size();
            let levels = mip_count(levels, size, size);
            let usage = wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC;
            let texture = self.renderable_cube("mip chain", size, levels, format, usage);
            for face in CubeFace::ALL {
                self.write_level(&texture, (0, face.index() as u32), (size, size), format, base.face_texels(face));
            }
            let mut encoder = self.encoder("mip chain");
            self.encode_mips(&mut encoder, &texture, levels, format);
            let copies: Vec<Vec<Readback>> = (0..levels)
                .map(|level| {
                    let n = (size >> level).max(1);
                    (0..6).map(|face| self.copy_out(&mut encoder, &texture, (level, face), (n, n), format)).collect()
                })
                .collect();
            self.queue.submit([encoder.finish()]);
            let mut maps = Vec::with_capacity(copies.len());
            for faces in &copies {
                let n = faces[0].height;
                let texels: Vec<Vec<[f32; 4]>> = faces
                    .iter()
                    .map(|c| ColorTarget::try_from_bytes(n, n, format, &self.take(c)?).map(|t| t.texels().to_vec()))
                    .collect::<Result<_>>()?;
                maps.push(CubeMap::from_face_texels(n, format, texels.try_into().expect("six faces")));
            }
            CubeTexture::from_levels(maps)
        })
    }

    /// The colour passes of one planned view into `target` (of `format`), as the CPU's `render_view`.
    #[allow(clippy::too_many_arguments)]
    fn encode_view(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &ViewPlan,
        target: &wgpu::TextureView,
        format: TextureFormat,
        res: &Resources,
        rec: &mut Recorder,
    ) {
        let (w, h, view) = (plan.width, plan.height, &plan.view);
        let depth = self.target("depth", w, h, wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::empty());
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
                    let pipeline = self.pipeline(PipelineKind::Sky, &d.pipeline, format);
                    let uniforms = self.uniforms(&view.sky_view_projection.to_cols_array());
                    let (env, sampler) = &res.sky_env;
                    let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("sky"),
                        layout: &self.layouts.sky,
                        entries: &[
                            wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(env) },
                            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
                        ],
                    });
                    draws.push(Draw { pipeline, bind_group, mesh: &res.sky_box, blend_constant: [0.0; 4] });
                }
                DrawItem::Object(i) => {
                    let ob = &scene.objects[i];
                    let pipeline = self.pipeline(PipelineKind::Object, &d.pipeline, format);
                    let (env, env_sampler, has_env) = match &res.envs[i] {
                        Some((v, s)) => (v, s, true),
                        _ => (&res.sky_env.0, &res.sky_env.1, res.has_sky),
                    };
                    let (texture, texture_sampler, textured) = &res.textures[i];
                    let (a, b) = crate::view::cube_face_depth(SHADOW_NEAR, SHADOW_FAR);
                    let extra = [f32::from(u8::from(*textured)), a, b, f32::from(u8::from(has_env))];
                    let uniforms = self.uniforms(&object_uniforms(scene, view, ob, extra, &res.light_shadows));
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
            let c = scene.clear_color;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("colour passes"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: c[0] as f64,
                            g: c[1] as f64,
                            b: c[2] as f64,
                            a: c[3] as f64,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(scene.depth_clear),
                        store: wgpu::StoreOp::Store,
                    }),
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

    /// A mesh as `object.wgsl` reads it (position, normal, uv; 32 bytes a vertex). The sky's shader
    /// reads the first 12 bytes only, through its own stride.
    fn upload_mesh(&self, vertices: &[crate::material::MeshVertex], indices: &[u32]) -> MeshBuffers {
        let floats: Vec<f32> = vertices
            .iter()
            .flat_map(|v| {
                let (p, n) = (v.position, v.normal);
                [p.x, p.y, p.z, n.x, n.y, n.z, v.uv[0], v.uv[1]]
            })
            .collect();
        MeshBuffers {
            vertices: self.buffer(&floats_to_bytes(&floats), wgpu::BufferUsages::VERTEX),
            indices: self.buffer(&u32s_to_bytes(indices), wgpu::BufferUsages::INDEX),
            count: indices.len() as u32,
        }
    }

    /// A query set for a pass of `ids.len()` draws, when statistics are recorded.
    fn query_set(&self, rec: &mut Recorder, ids: Vec<DrawId>) -> Option<Queries> {
        if !rec.enabled || ids.is_empty() {
            return None;
        }
        let count = ids.len() as u32;
        let set = self.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pipeline statistics"),
            ty: wgpu::QueryType::PipelineStatistics(
                wgpu::PipelineStatisticsTypes::VERTEX_SHADER_INVOCATIONS
                    | wgpu::PipelineStatisticsTypes::CLIPPER_INVOCATIONS
                    | wgpu::PipelineStatisticsTypes::CLIPPER_PRIMITIVES_OUT
                    | wgpu::PipelineStatisticsTypes::FRAGMENT_SHADER_INVOCATIONS,
            ),
            count,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("statistics readback"),
            size: STAT_BYTES * u64::from(count),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        rec.passes.push((readback.clone(), ids));
        Some(Queries { set, count, readback })
    }

    /// Resolves a pass's queries into their readback buffer, which `read_stats` maps.
    fn resolve(&self, encoder: &mut wgpu::CommandEncoder, queries: Option<Queries>) {
        let Some(Queries { set, count, readback }) = queries else { return };
        let size = STAT_BYTES * u64::from(count);
        let resolved = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("statistics"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        encoder.resolve_query_set(&set, 0..count, &resolved, 0);
        encoder.copy_buffer_to_buffer(&resolved, 0, &readback, 0, size);
    }

    /// Maps every pass's statistics (after the frame's submission and wait).
    fn read_stats(&self, rec: Recorder) -> Result<Option<Vec<GpuDrawStats>>> {
        if !rec.enabled {
            return Ok(None);
        }
        let mut out = Vec::new();
        for (buffer, ids) in rec.passes {
            let bytes = self.map(&buffer)?;
            for (k, id) in ids.into_iter().enumerate() {
                let v = |i: usize| {
                    let at = k * STAT_BYTES as usize + i * 8;
                    u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
                };
                let stats = GpuPipelineStatistics {
                    vertex_shader_invocations: v(0),
                    clipper_invocations: v(1),
                    clipper_primitives_out: v(2),
                    fragment_shader_invocations: v(3),
                };
                out.push(GpuDrawStats { id, stats });
            }
        }
        Ok(Some(out))
    }

    /// A `w` x `h` render attachment with `extra` usages.
    fn target(
        &self,
        label: &str,
        w: u32,
        h: u32,
        format: wgpu::TextureFormat,
        extra: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | extra,
            view_formats: &[],
        })
    }

    fn buffer(&self, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    }

    fn uniforms(&self, floats: &[f32]) -> wgpu::Buffer {
        self.buffer(&floats_to_bytes(floats), wgpu::BufferUsages::UNIFORM)
    }

    fn sampler(&self, s: &Sampler) -> wgpu::Sampler {
        self.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sampler"),
            address_mode_u: s.address_mode_u.into(),
            address_mode_v: s.address_mode_v.into(),
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: s.mag_filter.into(),
            min_filter: s.min_filter.into(),
            mipmap_filter: s.mipmap_filter.into(),
            lod_min_clamp: s.lod_min_clamp,
            lod_max_clamp: s.lod_max_clamp,
            ..Default::default()
        })
    }

    /// Uploads mip level `level` of array layer `layer` (`w` x `h` texels, as `format` stores them).
    fn write_level(
        &self,
        texture: &wgpu::Texture,
        (level, layer): (usize, u32),
        (w, h): (u32, u32),
        format: TextureFormat,
        texels: &[[f32; 4]],
    ) {
        let bytes = crate::target::texels_to_bytes(format, texels);
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * bytes_per_texel(format)),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    }

    fn sampled_texture(
        &self,
        label: &str,
        w: u32,
        h: u32,
        layers: u32,
        levels: u32,
        format: TextureFormat,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: layers },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: format.into(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    }

    /// A cube texture with every mip level, uploaded as the format stores it.
    fn upload_cube(&self, cube: &CubeTexture) -> wgpu::TextureView {
        let base = cube.base();
        let format = base.format();
        let texture = self.sampled_texture("cube", base.size(), base.size(), 6, cube.level_count() as u32, format);
        for level in 0..cube.level_count() {
            let map = cube.level(level);
            let n = map.size();
            for face in CubeFace::ALL {
                self.write_level(&texture, (level, face.index() as u32), (n, n), format, map.face_texels(face));
            }
        }
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    }

    /// A 2D texture with every mip level.
    fn upload_texture(&self, t: &Texture2D) -> wgpu::TextureView {
        let texture = self.sampled_texture("texture", t.width(), t.height(), 1, t.level_count() as u32, t.format());
        for level in 0..t.level_count() {
            let (w, h, texels) = t.level_texels(level);
            self.write_level(&texture, (level, 0), (w, h), t.format(), texels);
        }
        texture.create_view(&Default::default())
    }

    /// The pipeline of `key`, built by `make` the first time it is asked for.
    fn cached(&self, key: PipelineKey, make: impl FnOnce() -> wgpu::RenderPipeline) -> wgpu::RenderPipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        cache.entry(key).or_insert_with(make).clone()
    }

    fn pipeline(&self, kind: PipelineKind, state: &PipelineState, format: TextureFormat) -> wgpu::RenderPipeline {
        let key = (kind, format, state.primitive, state.depth, state.blend);
        self.cached(key, || self.make_pipeline(kind, state, format))
    }

    fn make_pipeline(&self, kind: PipelineKind, state: &PipelineState, format: TextureFormat) -> wgpu::RenderPipeline {
        let (module, layout, stride, attributes) = match kind {
            PipelineKind::Sky => (&self.sky_module, &self.layouts.sky_pipeline, 32, SKY_ATTRIBUTES),
            PipelineKind::Object => (&self.object_module, &self.layouts.object_pipeline, 32, OBJECT_ATTRIBUTES),
            PipelineKind::DepthOnly | PipelineKind::Mip => unreachable!("built by their own functions"),
        };
        let buffers = [vertex_layout(stride, attributes)];
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pipeline"),
            layout: Some(layout),
            vertex: vertex_state(module, &buffers),
            primitive: primitive_state(state),
            depth_stencil: Some(depth_stencil_state(state)),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: format.into(),
                    blend: state.blend.map(Into::into),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Shadow maps: `object.wgsl`'s vertex stage, and a fragment stage writing depth's bits into r32uint.
    fn depth_only_pipeline(&self, state: &PipelineState) -> wgpu::RenderPipeline {
        let key = (PipelineKind::DepthOnly, TextureFormat::Depth32Float, state.primitive, state.depth, state.blend);
        self.cached(key, || self.make_depth_only_pipeline(state))
    }

    fn make_depth_only_pipeline(&self, state: &PipelineState) -> wgpu::RenderPipeline {
        let buffers = [vertex_layout(32, OBJECT_ATTRIBUTES)];
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("depth only"),
            layout: Some(&self.layouts.depth_pipeline),
            vertex: vertex_state(&self.object_module, &buffers),
            primitive: primitive_state(state),
            depth_stencil: Some(depth_stencil_state(state)),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &self.object_module,
                entry_point: Some("fs_depth"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::R32Uint,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    fn mip_pipeline(&self, format: TextureFormat) -> wgpu::RenderPipeline {
        let key = (PipelineKind::Mip, format, PrimitiveState::default(), None, None);
        self.cached(key, || self.make_mip_pipeline(format))
    }

    fn make_mip_pipeline(&self, format: TextureFormat) -> wgpu::RenderPipeline {
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("mip level"),
            layout: Some(&self.layouts.mip_pipeline),
            vertex: wgpu::VertexState {
                module: &self.mip_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &self.mip_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: format.into(),
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Copies mip level 0 of each texture out, submits the encoder, waits, and returns each
    /// texture's texels without wgpu's row padding.
    fn read_back(
        &self,
        mut encoder: wgpu::CommandEncoder,
        textures: &[&wgpu::Texture],
        w: u32,
        h: u32,
        format: TextureFormat,
    ) -> Result<Vec<Vec<u8>>> {
        let copies: Vec<Readback> =
            textures.iter().map(|t| self.copy_out(&mut encoder, t, (0, 0), (w, h), format)).collect();
        self.queue.submit([encoder.finish()]);
        copies.iter().map(|c| self.take(c)).collect()
    }

    /// Encodes a copy of `(level, layer)` of `texture` (`w` x `h` texels) into a buffer whose rows
    /// are padded to wgpu's 256-byte alignment.
    fn copy_out(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        (level, layer): (u32, u32),
        (w, h): (u32, u32),
        format: TextureFormat,
    ) -> Readback {
        let row = w * bytes_per_texel(format);
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: level,
                origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        Readback { buffer, row, padded, height: h }
    }

    /// A copy's texels without the row padding, once the work writing it was submitted.
    fn take(&self, c: &Readback) -> Result<Vec<u8>> {
        let mapped = self.map(&c.buffer)?;
        let mut texels = Vec::with_capacity((c.row * c.height) as usize);
        for y in 0..c.height as usize {
            let start = y * c.padded as usize;
            texels.extend_from_slice(&mapped[start..start + c.row as usize]);
        }
        Ok(texels)
    }

    /// Maps a MAP_READ buffer after the work writing it was submitted, and copies its bytes out.
    fn map(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_error(format!("{}: {e}", self.adapter_name())))?;
        rx.recv()
            .map_err(|e| gpu_error(e.to_string()))?
            .map_err(|e| gpu_error(format!("{}: cannot map a readback buffer: {e}", self.adapter_name())))?;
        let bytes = buffer.get_mapped_range(..).map_err(|e| gpu_error(format!("{e:?}")))?.to_vec();
        buffer.unmap();
        Ok(bytes)
    }
}

/// A 2D view of one face at one mip level.
fn face_view(texture: &wgpu::Texture, face: CubeFace, level: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("cube face"),
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_mip_level: level,
        mip_level_count: Some(1),
        base_array_layer: face.index() as u32,
        array_layer_count: Some(1),
        ..Default::default()
    })
}

/// The shadowed lights (indices into `Scene::lights`, one atlas row each) and the atlas tile: the
/// largest shadow map, so every face fits its tile (1 without shadowed lights).
fn shadow_atlas_layout(plan: &FramePlan) -> (u32, u32) {
    let tile = plan.shadows.iter().map(|s| s.size).max().unwrap_or(1);
    (plan.shadows.len() as u32, tile)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum PipelineKind {
    Sky,
    Object,
    DepthOnly,
    Mip,
}

fn vertex_state<'a>(
    module: &'a wgpu::ShaderModule,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
) -> wgpu::VertexState<'a> {
    wgpu::VertexState { module, entry_point: Some("vs_main"), compilation_options: Default::default(), buffers }
}

fn vertex_layout(stride: u64, attributes: &[wgpu::VertexAttribute]) -> Option<wgpu::VertexBufferLayout<'_>> {
    Some(wgpu::VertexBufferLayout { array_stride: stride, step_mode: wgpu::VertexStepMode::Vertex, attributes })
}

fn primitive_state(state: &PipelineState) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        front_face: state.primitive.front_face.into(),
        cull_mode: state.primitive.cull_mode.into(),
        unclipped_depth: state.primitive.unclipped_depth,
        ..Default::default()
    }
}

fn depth_stencil_state(state: &PipelineState) -> wgpu::DepthStencilState {
    // No depth state: no test and no write, as on the CPU.
    let (write, compare) = match state.depth {
        Some(d) => (d.depth_write_enabled, d.depth_compare.into()),
        None => (false, wgpu::CompareFunction::Always),
    };
    wgpu::DepthStencilState {
        format: wgpu::TextureFormat::Depth32Float,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

impl Layouts {
    fn new(device: &wgpu::Device) -> Self {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let uniform = |binding, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let texture = |binding, view_dimension, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: fragment,
            ty: wgpu::BindingType::Texture { sample_type, view_dimension, multisampled: false },
            count: None,
        };
        let filterable = wgpu::TextureSampleType::Float { filterable: true };
        let sampler = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: fragment,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
        };
        let sky = layout(
            "sky",
            &[
                uniform(0, wgpu::ShaderStages::VERTEX),
                texture(1, wgpu::TextureViewDimension::Cube, filterable),
                sampler(2),
            ],
        );
        let object = layout(
            "object",
            &[
                uniform(0, wgpu::ShaderStages::VERTEX_FRAGMENT),
                texture(1, wgpu::TextureViewDimension::Cube, filterable),
                sampler(2),
                texture(3, wgpu::TextureViewDimension::D2, filterable),
                sampler(4),
                texture(5, wgpu::TextureViewDimension::D2, wgpu::TextureSampleType::Uint),
            ],
        );
        let depth = layout("depth only", &[uniform(0, wgpu::ShaderStages::VERTEX)]);
        let mip = layout(
            "mip",
            &[texture(0, wgpu::TextureViewDimension::Cube, filterable), sampler(1), uniform(2, fragment)],
        );
        let pipeline_layout = |label, bgl: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(bgl)],
                immediate_size: 0,
            })
        };
        Self {
            sky_pipeline: pipeline_layout("sky", &sky),
            object_pipeline: pipeline_layout("object", &object),
            depth_pipeline: pipeline_layout("depth only", &depth),
            mip_pipeline: pipeline_layout("mip", &mip),
            sky,
            object,
            depth,
            mip,
        }
    }
}

/// wgpu 30's GL backend never enables `GL_TEXTURE_CUBE_MAP_SEAMLESS` on desktop GL, so drivers such
/// as llvmpipe filter each cube face clamped to its own edge: seams of up to ~90 levels at face edges
/// that the oracle (and Vulkan, where seamless filtering is the only behaviour) does not have. Found
/// by diffing against the oracle; turned on here through wgpu-hal's GL context.
#[cfg(all(unix, not(target_vendor = "apple")))]
fn enable_seamless_cube_maps(device: &wgpu::Device) {
    use glow::HasContext;
    // SAFETY: the hal device is used only to reach its GL context, under the context's lock, to set
    // one piece of global sampling state wgpu does not track; no wgpu object is touched.
    unsafe {
        if let Some(hal) = device.as_hal::<wgpu::hal::api::Gles>() {
            let gl = hal.context().lock();
            gl.enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
        }
    }
}

#[cfg(not(all(unix, not(target_vendor = "apple"))))]
fn enable_seamless_cube_maps(_: &wgpu::Device) {}

const SKY_ATTRIBUTES: &[wgpu::VertexAttribute] = &wgpu::vertex_attr_array![0 => Float32x3];
const OBJECT_ATTRIBUTES: &[wgpu::VertexAttribute] =
    &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];

/// Where `lights` starts in the block, in floats (three mat4 and seven vec4 before it).
const LIGHTS_OFFSET: usize = 3 * 16 + 7 * 4;

/// `object.wgsl`'s `Object` uniform block, as floats in declaration order; `light_shadows` holds
/// each light's `shadow` vec4 (none for the depth-only shadow passes, which read only matrices).
fn object_uniforms(scene: &Scene, view: &View, ob: &Object, extra: [f32; 4], light_shadows: &[[f32; 4]]) -> Vec<f32> {
    let m = &ob.material;
    let normal_matrix = crate::material::normal_matrix(ob.world);
    let mut u = Vec::with_capacity(LIGHTS_OFFSET + MAX_GPU_LIGHTS * 16);
    u.extend(ob.world.to_cols_array());
    u.extend(view.view_projection.to_cols_array());
    u.extend(normal_matrix.to_cols_array());
    u.extend(m.color);
    u.extend([view.eye.x, view.eye.y, view.eye.z, 1.0]);
    u.extend([scene.ambient[0], scene.ambient[1], scene.ambient[2], 0.0]);
    u.extend([m.tint[0], m.tint[1], m.tint[2], 1.0]);
    let kind = match m.kind {
        MaterialKind::Unlit => 0.0,
        MaterialKind::Lit => 1.0,
        MaterialKind::Reflective => 2.0,
    };
    u.extend([kind, m.specular, m.shininess as f32, m.fresnel.unwrap_or(-1.0)]);
    u.extend([scene.lights.len() as f32, 0.0, 0.0, 0.0]);
    u.extend(extra);
    debug_assert_eq!(u.len(), LIGHTS_OFFSET);
    for k in 0..MAX_GPU_LIGHTS {
        match scene.lights.get(k) {
            Some(l) => {
                let (kind, v) = match l.kind {
                    LightKind::Directional { direction } => (0.0, direction),
                    LightKind::Point { position } => (1.0, position),
                };
                u.extend([kind, 0.0, 0.0, 0.0]);
                u.extend([v.x, v.y, v.z, 0.0]);
                u.extend([l.color[0], l.color[1], l.color[2], l.intensity]);
                u.extend(light_shadows.get(k).copied().unwrap_or([0.0; 4]));
            }
            None => u.extend([0.0; 16]),
        }
    }
    u
}

fn floats_to_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn u32s_to_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}
