//! Opening a device: features and limits, the shader modules, the bind-group and pipeline layouts
//! made once per device, and the GL backend's seamless cube-map fix.

use std::borrow::Cow;

use super::{gpu_error, GpuRenderer};
use crate::error::Result;

/// Bind group and pipeline layouts, made once per device.
pub(super) struct Layouts {
    pub(super) sky: wgpu::BindGroupLayout,
    pub(super) object: wgpu::BindGroupLayout,
    pub(super) depth: wgpu::BindGroupLayout,
    pub(super) mip: wgpu::BindGroupLayout,
    pub(super) sky_pipeline: wgpu::PipelineLayout,
    pub(super) object_pipeline: wgpu::PipelineLayout,
    pub(super) depth_pipeline: wgpu::PipelineLayout,
    pub(super) mip_pipeline: wgpu::PipelineLayout,
}

impl Layouts {
    pub(super) fn new(device: &wgpu::Device) -> Self {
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
                uniform(0, wgpu::ShaderStages::VERTEX_FRAGMENT),
                texture(1, wgpu::TextureViewDimension::Cube, filterable),
                sampler(2),
                texture(3, wgpu::TextureViewDimension::Cube, filterable),
                sampler(4),
                texture(5, wgpu::TextureViewDimension::Cube, filterable),
                sampler(6),
                texture(7, wgpu::TextureViewDimension::Cube, filterable),
                sampler(8),
                texture(9, wgpu::TextureViewDimension::Cube, filterable),
                sampler(10),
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
pub(super) fn enable_seamless_cube_maps(device: &wgpu::Device) {
    set_seamless_cube_maps(device, true);
}

/// Sets `GL_TEXTURE_CUBE_MAP_SEAMLESS` on a GL device; false when the device is not GL.
#[cfg(all(unix, not(target_vendor = "apple")))]
fn set_seamless_cube_maps(device: &wgpu::Device, enabled: bool) -> bool {
    use glow::HasContext;
    // SAFETY: the hal device is used only to reach its GL context, under the context's lock, to set
    // one piece of global sampling state wgpu does not track; no wgpu object is touched.
    unsafe {
        let Some(hal) = device.as_hal::<wgpu::hal::api::Gles>() else { return false };
        let gl = hal.context().lock();
        if enabled {
            gl.enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
        } else {
            gl.disable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
        }
        true
    }
}

#[cfg(not(all(unix, not(target_vendor = "apple"))))]
fn set_seamless_cube_maps(_: &wgpu::Device, _: bool) -> bool {
    false
}

impl GpuRenderer {
    /// Turns wgpu's GL backend's seamless cube-map fix off (or back on): off reproduces the finding
    /// the fix is for (face-edge seams on llvmpipe), as the README's pictures and the tests show it.
    /// Returns false, changing nothing, on other backends, where seamless filtering is all there is.
    pub fn set_gl_seamless_cube_maps(&self, enabled: bool) -> bool {
        self.info.backend == wgpu::Backend::Gl && set_seamless_cube_maps(&self.device, enabled)
    }

    pub(super) fn open(adapter: wgpu::Adapter) -> Result<Self> {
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
        Ok(Self::from_device(device, queue))
    }

    /// A renderer on a device the caller already has, such as their own application's, so its
    /// frames and the oracle's can be diffed on it ([`GpuRenderer::read_texture`] reads any of its
    /// textures back). Uses the features the device was created with: rgba32float skies need
    /// `FLOAT32_FILTERABLE`, statistics need `PIPELINE_STATISTICS_QUERY`. On wgpu's GL backend this
    /// turns on `GL_TEXTURE_CUBE_MAP_SEAMLESS`, which wgpu leaves off (see `enable_seamless_cube_maps`).
    #[must_use]
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue) -> Self {
        let info = device.adapter_info();
        if info.backend == wgpu::Backend::Gl {
            enable_seamless_cube_maps(&device);
        }
        let module = |label: &'static str, source: Cow<'static, str>| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source),
            })
        };
        let sky_module = module("sky.wgsl", Cow::Borrowed(include_str!("sky.wgsl")));
        let object_module = module("object.wgsl", Cow::Owned(object_wgsl()));
        let mip_module = module("mip.wgsl", Cow::Borrowed(include_str!("mip.wgsl")));
        let layouts = Layouts::new(&device);
        let pipelines = Default::default();
        Self { device, queue, info, sky_module, object_module, mip_module, layouts, pipelines }
    }
}

/// `object.wgsl` with the shadow bias from the CPU's constants (render/light.rs) declared ahead of
/// it.
pub(super) fn object_wgsl() -> String {
    crate::render::light::shadow_bias_wgsl() + include_str!("object.wgsl")
}
