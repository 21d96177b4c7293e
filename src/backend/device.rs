//! The device (docs/DESIGN.md §13.2): creation of every object, each validated as wgpu-core
//! validates it. A failed creation reports its error through the device's error channel and gives an
//! invalid object; using one is an error too, never a panic.

use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use wgpu::custom::*;

use crate::backend::binding::{check_layout_entries, make_bind_group};
use crate::backend::buffer::{Buffer, BufferInner, MapState};
use crate::backend::error::{lock, out_of_memory, validation};
use crate::backend::pipeline::make_render_pipeline;
use crate::backend::resource::*;
use crate::backend::shader::{self, SamplerState};
use crate::backend::shared::try_zeroed;
use crate::backend::texture::TextureData;
// ---------------------------------------------------------------------------------------------
// The device

#[derive(Debug)]
pub(crate) struct Device {
    pub shared: Arc<DeviceShared>,
}

impl Device {
    fn report(&self, call: &str, e: impl std::fmt::Display) {
        self.shared.errors.report(validation(call, e));
    }

    fn unsupported(&self, call: &str, what: &str) {
        self.report(call, format!("{what} is not supported by the skyrast adapter"));
    }
}

impl DeviceInterface for Device {
    fn features(&self) -> wgpu::Features {
        self.shared.features
    }

    fn limits(&self) -> wgpu::Limits {
        self.shared.limits.clone()
    }

    fn adapter_info(&self) -> wgpu::AdapterInfo {
        crate::backend::caps::info()
    }

    fn create_shader_module(
        &self,
        desc: wgpu::ShaderModuleDescriptor<'_>,
        _checks: wgpu::ShaderRuntimeChecks,
    ) -> DispatchShaderModule {
        let label = desc.label.unwrap_or("shader");
        let module = match desc.source {
            wgpu::ShaderSource::Wgsl(source) => shader::Module::from_wgsl(&source, label).map(Arc::new),
            #[allow(unreachable_patterns)]
            _ => Err("only WGSL shader sources are supported by the skyrast adapter".to_string()),
        };
        if let Err(e) = &module {
            self.report("Device::create_shader_module", e);
        }
        DispatchShaderModule::custom(ShaderModule(Arc::new(module)))
    }

    unsafe fn create_shader_module_passthrough(
        &self,
        _desc: &wgpu::ShaderModuleDescriptorPassthrough<'_>,
    ) -> DispatchShaderModule {
        self.unsupported("Device::create_shader_module_passthrough", "passthrough shaders");
        DispatchShaderModule::custom(ShaderModule(Arc::new(Err("passthrough shaders are not supported".into()))))
    }

    fn create_bind_group_layout(&self, desc: &wgpu::BindGroupLayoutDescriptor<'_>) -> DispatchBindGroupLayout {
        let invalid = match check_layout_entries(desc.entries) {
            Ok(()) => false,
            Err(e) => {
                self.report("Device::create_bind_group_layout", e);
                true
            }
        };
        DispatchBindGroupLayout::custom(BindGroupLayout(Arc::new(BindGroupLayoutInner {
            entries: desc.entries.to_vec(),
            invalid,
        })))
    }

    fn create_bind_group(&self, desc: &wgpu::BindGroupDescriptor<'_>) -> DispatchBindGroup {
        let layout = desc.layout.as_custom::<BindGroupLayout>().cloned();
        let made = match &layout {
            Some(l) => make_bind_group(l, desc.entries, &self.shared.limits, self.shared.features),
            None => Err("the layout is not a skyrast object".to_string()),
        };
        let (entries, invalid) = match made {
            Ok(e) => (e, false),
            Err(e) => {
                self.report("Device::create_bind_group", e);
                (Vec::new(), true)
            }
        };
        let layout = layout
            .unwrap_or_else(|| BindGroupLayout(Arc::new(BindGroupLayoutInner { entries: Vec::new(), invalid: true })));
        DispatchBindGroup::custom(BindGroup(Arc::new(BindGroupInner { layout, entries, invalid })))
    }

    fn create_pipeline_layout(&self, desc: &wgpu::PipelineLayoutDescriptor<'_>) -> DispatchPipelineLayout {
        let groups: Vec<Option<BindGroupLayout>> =
            desc.bind_group_layouts.iter().map(|l| l.and_then(|l| l.as_custom::<BindGroupLayout>().cloned())).collect();
        let mut invalid = false;
        if groups.len() > self.shared.limits.max_bind_groups as usize {
            self.report(
                "Device::create_pipeline_layout",
                format!("{} bind groups exceed max_bind_groups", groups.len()),
            );
            invalid = true;
        }
        if desc.immediate_size != 0 {
            self.unsupported("Device::create_pipeline_layout", "immediates (push constants)");
            invalid = true;
        }
        let groups = groups
            .into_iter()
            .map(|g| {
                g.unwrap_or_else(|| {
                    BindGroupLayout(Arc::new(BindGroupLayoutInner { entries: Vec::new(), invalid: false }))
                })
            })
            .collect::<Vec<_>>();
        if groups.iter().any(|g| g.0.invalid) {
            self.report("Device::create_pipeline_layout", "a bind group layout is invalid");
            invalid = true;
        }
        DispatchPipelineLayout::custom(PipelineLayout(Arc::new(PipelineLayoutInner { groups, invalid })))
    }

    fn create_render_pipeline(&self, desc: &wgpu::RenderPipelineDescriptor<'_>) -> DispatchRenderPipeline {
        let inner = match make_render_pipeline(desc, &self.shared) {
            Ok(p) => Some(Arc::new(p)),
            Err(e) => {
                self.report("Device::create_render_pipeline", e);
                None
            }
        };
        DispatchRenderPipeline::custom(RenderPipeline { inner, shared: self.shared.clone() })
    }

    fn create_mesh_pipeline(&self, _desc: &wgpu::MeshPipelineDescriptor<'_>) -> DispatchRenderPipeline {
        self.unsupported("Device::create_mesh_pipeline", "mesh shading");
        DispatchRenderPipeline::custom(RenderPipeline { inner: None, shared: self.shared.clone() })
    }

    fn create_compute_pipeline(&self, _desc: &wgpu::ComputePipelineDescriptor<'_>) -> DispatchComputePipeline {
        self.unsupported("Device::create_compute_pipeline", "compute (DownlevelFlags::COMPUTE_SHADERS)");
        DispatchComputePipeline::custom(Unsupported)
    }

    unsafe fn create_pipeline_cache(&self, _desc: &wgpu::PipelineCacheDescriptor<'_>) -> DispatchPipelineCache {
        self.unsupported("Device::create_pipeline_cache", "pipeline caches");
        DispatchPipelineCache::custom(Unsupported)
    }

    fn create_buffer(&self, desc: &wgpu::BufferDescriptor<'_>) -> DispatchBuffer {
        let call = "Device::create_buffer";
        let mut invalid = false;
        let check = || -> Result<(), String> {
            let u = desc.usage;
            if u.is_empty() {
                return Err("usage is empty".into());
            }
            if u.contains(wgpu::BufferUsages::MAP_READ)
                && !(u - wgpu::BufferUsages::MAP_READ - wgpu::BufferUsages::COPY_DST).is_empty()
            {
                return Err(format!("MAP_READ may only be combined with COPY_DST ({u:?})"));
            }
            if u.contains(wgpu::BufferUsages::MAP_WRITE)
                && !(u - wgpu::BufferUsages::MAP_WRITE - wgpu::BufferUsages::COPY_SRC).is_empty()
            {
                return Err(format!("MAP_WRITE may only be combined with COPY_SRC ({u:?})"));
            }
            let unsupported = wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::QUERY_RESOLVE
                | wgpu::BufferUsages::BLAS_INPUT
                | wgpu::BufferUsages::TLAS_INPUT;
            if u.intersects(unsupported) {
                return Err(format!("usage {:?} is not supported by the skyrast adapter", u & unsupported));
            }
            if desc.mapped_at_creation && !desc.size.is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT) {
                return Err(format!("a buffer mapped at creation must have a size multiple of 4 ({})", desc.size));
            }
            if desc.size > self.shared.limits.max_buffer_size {
                return Err(format!(
                    "size {} exceeds max_buffer_size {}",
                    desc.size, self.shared.limits.max_buffer_size
                ));
            }
            Ok(())
        };
        if let Err(e) = check() {
            self.report(call, e);
            invalid = true;
        }
        let size = if invalid { 0 } else { desc.size };
        let charged = match self.shared.charge(size) {
            Ok(c) => Some(c),
            Err(e) => {
                self.shared.errors.report(out_of_memory(call, e));
                invalid = true;
                None
            }
        };
        let data = match try_zeroed(if invalid { 0 } else { size }) {
            Ok(d) => d,
            Err(e) => {
                self.shared.errors.report(out_of_memory(call, e));
                invalid = true;
                Vec::new()
            }
        };
        let map = if desc.mapped_at_creation && !invalid {
            MapState::Mapped(wgpu::MapMode::Write, 0..size)
        } else {
            MapState::Unmapped
        };
        DispatchBuffer::custom(Buffer(Arc::new(BufferInner {
            size,
            usage: desc.usage,
            data: Arc::new(parking_lot::RwLock::new(data)),
            map: Mutex::new(map),
            destroyed: AtomicBool::new(false),
            shared: self.shared.clone(),
            _charge: charged,
            invalid,
        })))
    }

    fn create_texture(&self, desc: &wgpu::TextureDescriptor<'_>) -> DispatchTexture {
        let call = "Device::create_texture";
        let owned = wgpu::wgt::TextureDescriptor {
            label: None,
            size: desc.size,
            mip_level_count: desc.mip_level_count,
            sample_count: desc.sample_count,
            dimension: desc.dimension,
            format: desc.format,
            usage: desc.usage,
            view_formats: desc.view_formats.to_vec(),
        };
        let made = (|| -> Result<(TextureData, Charge), wgpu::Error> {
            crate::backend::formats::check_texture(desc, &self.shared.limits, self.shared.features)
                .map_err(|e| validation(call, e))?;
            let mut bytes =
                TextureData::byte_size(desc).ok_or_else(|| validation(call, "the texture's size overflows"))?;
            // A texture that can be sampled may hold a decoded copy of each plane as well (16 bytes a
            // texel, built on first sample): charged with it, so sampling can never exceed the budget.
            if desc.usage.contains(wgpu::TextureUsages::TEXTURE_BINDING) {
                let decoded = TextureData::decoded_byte_size(desc)
                    .ok_or_else(|| validation(call, "the texture's size overflows"))?;
                bytes = bytes.saturating_add(decoded);
            }
            let charge = self.shared.charge(bytes).map_err(|e| out_of_memory(call, e))?;
            let data = TextureData::new(desc).map_err(|e| validation(call, e))?;
            Ok((data, charge))
        })();
        let (data, charge, invalid) = match made {
            Ok((d, c)) => (Some(d), Some(c), false),
            Err(e) => {
                self.shared.errors.report(e);
                (None, None, true)
            }
        };
        DispatchTexture::custom(Texture(Arc::new(TextureInner {
            id: next_id(),
            desc: owned,
            data: RwLock::new(data),
            destroyed: AtomicBool::new(false),
            shared: self.shared.clone(),
            _charge: charge,
            invalid,
        })))
    }

    fn create_external_texture(
        &self,
        _desc: &wgpu::ExternalTextureDescriptor<'_>,
        _planes: &[&wgpu::TextureView],
    ) -> DispatchExternalTexture {
        self.unsupported("Device::create_external_texture", "external textures");
        DispatchExternalTexture::custom(Unsupported)
    }

    fn create_blas(
        &self,
        _desc: &wgpu::CreateBlasDescriptor<'_>,
        _sizes: wgpu::BlasGeometrySizeDescriptors,
    ) -> (Option<u64>, DispatchBlas) {
        self.unsupported("Device::create_blas", "ray tracing");
        (None, DispatchBlas::custom(Unsupported))
    }

    fn create_tlas(&self, _desc: &wgpu::CreateTlasDescriptor<'_>) -> DispatchTlas {
        self.unsupported("Device::create_tlas", "ray tracing");
        DispatchTlas::custom(Unsupported)
    }

    fn create_sampler(&self, desc: &wgpu::SamplerDescriptor<'_>) -> DispatchSampler {
        let mut invalid = false;
        if !(desc.lod_min_clamp >= 0.0 && desc.lod_max_clamp >= desc.lod_min_clamp) {
            self.report(
                "Device::create_sampler",
                format!("lod clamps {}..{} must satisfy 0 <= min <= max", desc.lod_min_clamp, desc.lod_max_clamp),
            );
            invalid = true;
        }
        if desc.anisotropy_clamp == 0
            || desc.anisotropy_clamp > 1
                && !(desc.mag_filter == wgpu::FilterMode::Linear
                    && desc.min_filter == wgpu::FilterMode::Linear
                    && desc.mipmap_filter == wgpu::MipmapFilterMode::Linear)
        {
            self.report(
                "Device::create_sampler",
                "anisotropy_clamp > 1 needs linear mag, min and mipmap filters (and 0 is invalid)",
            );
            invalid = true;
        }
        let border =
            [desc.address_mode_u, desc.address_mode_v, desc.address_mode_w].contains(&wgpu::AddressMode::ClampToBorder);
        let needed = match desc.border_color {
            Some(wgpu::SamplerBorderColor::Zero) => wgpu::Features::ADDRESS_MODE_CLAMP_TO_ZERO,
            _ => wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER,
        };
        if border && !self.shared.features.contains(needed) {
            self.report("Device::create_sampler", format!("AddressMode::ClampToBorder needs {needed:?}"));
            invalid = true;
        }
        let state = SamplerState {
            address_modes: [desc.address_mode_u, desc.address_mode_v, desc.address_mode_w],
            mag_filter: desc.mag_filter,
            min_filter: desc.min_filter,
            mipmap_filter: desc.mipmap_filter,
            lod_min_clamp: desc.lod_min_clamp,
            lod_max_clamp: desc.lod_max_clamp,
            compare: desc.compare,
            border_color: desc.border_color,
        };
        let filtering = desc.mag_filter == wgpu::FilterMode::Linear
            || desc.min_filter == wgpu::FilterMode::Linear
            || desc.mipmap_filter == wgpu::MipmapFilterMode::Linear;
        DispatchSampler::custom(Sampler { state, comparison: desc.compare.is_some(), filtering, invalid })
    }

    fn create_query_set(&self, _desc: &wgpu::QuerySetDescriptor<'_>) -> DispatchQuerySet {
        self.unsupported("Device::create_query_set", "queries (occlusion, timestamps, statistics)");
        DispatchQuerySet::custom(Unsupported)
    }

    fn create_command_encoder(&self, _desc: &wgpu::CommandEncoderDescriptor<'_>) -> DispatchCommandEncoder {
        DispatchCommandEncoder::custom(crate::backend::command::CommandEncoder::new(self.shared.clone()))
    }

    fn create_render_bundle_encoder(
        &self,
        _desc: &wgpu::RenderBundleEncoderDescriptor<'_>,
    ) -> DispatchRenderBundleEncoder {
        self.unsupported("Device::create_render_bundle_encoder", "render bundles");
        DispatchRenderBundleEncoder::custom(Unsupported)
    }

    fn set_device_lost_callback(&self, device_lost_callback: BoxDeviceLostCallback) {
        *lock(&self.shared.lost) = Some(device_lost_callback);
    }

    fn on_uncaptured_error(&self, handler: Arc<dyn wgpu::UncapturedErrorHandler>) {
        self.shared.errors.set_handler(handler);
    }

    fn push_error_scope(&self, filter: wgpu::ErrorFilter) -> u32 {
        self.shared.errors.push(filter)
    }

    fn pop_error_scope(&self, index: u32) -> Pin<Box<dyn PopErrorScopeFuture>> {
        Box::pin(std::future::ready(self.shared.errors.pop(index)))
    }

    unsafe fn start_graphics_debugger_capture(&self) {}

    unsafe fn stop_graphics_debugger_capture(&self) {}

    fn poll(&self, _poll_type: wgpu::wgt::PollType<u64>) -> Result<wgpu::PollStatus, wgpu::PollError> {
        // Work runs at submit, so there is never anything to wait for: only callbacks to fire.
        self.shared.maintain();
        Ok(wgpu::PollStatus::QueueEmpty)
    }

    fn get_internal_counters(&self) -> wgpu::InternalCounters {
        wgpu::InternalCounters::default()
    }

    fn generate_allocator_report(&self) -> Option<wgpu::AllocatorReport> {
        None
    }

    fn destroy(&self) {
        if !self.shared.destroyed.swap(true, Ordering::Relaxed) {
            if let Some(cb) = lock(&self.shared.lost).take() {
                cb(wgpu::DeviceLostReason::Destroyed, "the device was destroyed".into());
            }
        }
    }
}
