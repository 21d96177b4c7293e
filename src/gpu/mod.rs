//! The wgpu renderer (feature `gpu`): the same [`Scene`]s on a GPU, so a driver can be diffed against
//! the CPU oracle. One scene model: the GPU executes the oracle's [`crate::FramePlan`], the pipeline
//! state converts into wgpu's one to one (`convert.rs`), and the WGSL beside this file mirrors the
//! CPU shaders term for term (`sky.wgsl`, `object.wgsl`, `mip.wgsl`).
//!
//! A frame has the plan's passes in the plan's order (`plan.rs`): cube shadow maps of shadowed point
//! lights (depth only, into one atlas), dynamic environments (six faces into a cube texture, then its
//! mip chain by the CPU's box rule), the opaque objects, the sky, and the transparent objects.
//!
//! One concept a file: `bench.rs` (timing frames for `skyrast bench`), `device.rs` (opening a device, layouts, the GL seamless fix), `encode.rs`
//! (executing a plan), `mips.rs` (cube mip chains), `upload.rs` (meshes, textures, buffers),
//! `pipelines.rs` (the pipeline cache), `uniforms.rs` (the `#[repr(C)]` mirror of `object.wgsl`'s
//! block), `readback.rs`, `queries.rs` (pipeline statistics) and `probe.rs` (WGSL functions run on
//! chosen inputs).
//!
//! Headless: no window or surface. The adapter comes from `WGPU_BACKEND` (e.g. `vulkan`, `gl`) when
//! set, any otherwise; `WGPU_ADAPTER_NAME` picks one by name. Readback removes wgpu's row padding
//! for any width. Where the adapter has pipeline-statistics queries, each draw's counts are read back.

mod bench;
mod convert;
mod device;
mod encode;
mod mips;
mod pipelines;
mod probe;
mod queries;
mod readback;
mod uniforms;
mod upload;

use device::Layouts;
use encode::shadow_atlas_layout;
use glam::Vec3;
use pipelines::PipelineKey;
use queries::Recorder;

use crate::cube::{CubeFace, CubeMap};
use crate::error::{Error, Result};
use crate::frame::plan::{DrawId, FramePlan};
use crate::pipeline::target::{ColorTarget, TextureFormat};
use crate::scene::Scene;

/// The most lights `object.wgsl` takes.
pub const MAX_GPU_LIGHTS: usize = 8;

fn gpu_error(message: impl Into<String>) -> Error {
    Error::Gpu(message.into())
}

/// What a GPU's pipeline-statistics query counts for one draw (wgpu's `PipelineStatisticsTypes`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuPipelineStatistics {
    /// Vertex shader invocations.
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
    /// The draw, as the oracle and the frame plan name it.
    pub id: DrawId,
    /// The GPU's counts for it.
    pub stats: GpuPipelineStatistics,
}

/// A frame rendered on the GPU.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    /// The frame, read back.
    pub color: ColorTarget,
    /// Every draw's counts, in the order drawn; `None` where the adapter has no pipeline-statistics
    /// queries or they were not asked for.
    pub draws: Option<Vec<GpuDrawStats>>,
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
        self.render_plan(scene, &scene.plan(), stats)
    }

    /// Executes `plan`, a camera plan of `scene` (the GPU's [`Scene::render_plan`]), and reads its
    /// first view back.
    pub fn render_plan(&self, scene: &Scene, plan: &FramePlan, stats: bool) -> Result<GpuFrame> {
        self.check_supported(scene, plan)?;
        self.scoped(|| {
            let mut rec = Recorder::new(stats && self.has_pipeline_statistics());
            let mut encoder = self.encoder("frame");
            let res = self.resources(&mut encoder, scene, plan, &mut rec)?;
            let view = &plan.views[0];
            let (w, h, format) = (view.width, view.height, view.color_format());
            let color = self.target("colour target", w, h, format.into(), wgpu::TextureUsages::COPY_SRC);
            let target = color.create_view(&Default::default());
            self.encode_view(&mut encoder, scene, view, &target, &res, &mut rec);
            let bytes = self.read_back(encoder, &[&color], w, h, format)?;
            let draws = self.read_stats(rec)?;
            Ok(GpuFrame { color: ColorTarget::try_from_bytes(w, h, format, &bytes[0])?, draws })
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
            let format = plan.views[0].color_format();
            let faces: Vec<wgpu::Texture> = CubeFace::ALL
                .iter()
                .map(|f| {
                    self.target(
                        &format!("face {}", f.short_name()),
                        size,
                        size,
                        format.into(),
                        wgpu::TextureUsages::COPY_SRC,
                    )
                })
                .collect();
            for (view, texture) in plan.views.iter().zip(&faces) {
                let target = texture.create_view(&Default::default());
                self.encode_view(&mut encoder, scene, view, &target, &res, &mut rec);
            }
            let refs: Vec<&wgpu::Texture> = faces.iter().collect();
            let bytes = self.read_back(encoder, &refs, size, size, format)?;
            let mut texels = Vec::with_capacity(6);
            for b in &bytes {
                texels.push(ColorTarget::try_from_bytes(size, size, format, b)?.into_texels());
            }
            let cube = CubeMap::from_face_texels(size, format, texels.try_into().expect("six faces"));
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
        let sampled_float32 =
            scene.sky.as_ref().is_some_and(|s| {
                float32(s.cube.base().format()) || s.layers.iter().any(|l| float32(l.cube.base().format()))
            }) || scene.objects.iter().any(|o| o.material.texture.as_ref().is_some_and(|(t, _)| float32(t.format())));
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
}
