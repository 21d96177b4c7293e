//! The device's objects (docs/DESIGN.md §13.2): what a device's objects share, textures and views,
//! samplers, bind group layouts and bind groups, pipeline layouts, shader modules and render
//! pipelines. Each is a handle on shared state, so a bind group keeps what it binds alive.

use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};

use wgpu::custom::*;

use crate::backend::buffer::Buffer;
use crate::backend::draw::{AttributeFetch, BufferLayout, Linkage};
use crate::backend::error::validation;
use crate::backend::shader::{self, Program, SamplerState};
pub(crate) use crate::backend::shared::{next_id, Charge, DeviceShared};
use crate::backend::texture::{TextureData, ViewDesc};
// ---------------------------------------------------------------------------------------------
// Textures and views

#[derive(Debug)]
pub(crate) struct TextureInner {
    pub id: u64,
    pub desc: wgpu::wgt::TextureDescriptor<Option<&'static str>, Vec<wgpu::TextureFormat>>,
    /// `None` for a texture whose creation failed.
    pub data: RwLock<Option<TextureData>>,
    pub destroyed: AtomicBool,
    pub shared: Arc<DeviceShared>,
    pub _charge: Option<Charge>,
    pub invalid: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct Texture(pub Arc<TextureInner>);

impl Texture {
    pub(crate) fn usable(&self, call: &str) -> Result<(), String> {
        if self.0.invalid {
            return Err(format!("{call}: the texture is invalid (its creation failed)"));
        }
        if self.0.destroyed.load(Ordering::Relaxed) {
            return Err(format!("{call}: the texture was destroyed"));
        }
        Ok(())
    }
}

impl TextureInterface for Texture {
    fn create_view(&self, desc: &wgpu::TextureViewDescriptor<'_>) -> DispatchTextureView {
        let t = &self.0;
        let made = match &*t.data.read().unwrap_or_else(std::sync::PoisonError::into_inner) {
            Some(data) if !t.invalid => ViewDesc::new(data, desc),
            _ => Err("the texture is invalid".to_string()),
        };
        let view = match made {
            Ok(view) => Some(view),
            Err(e) => {
                t.shared.errors.report(validation("Texture::create_view", e));
                None
            }
        };
        DispatchTextureView::custom(TextureView(Arc::new(TextureViewInner { texture: self.clone(), view })))
    }

    fn destroy(&self) {
        self.0.destroyed.store(true, Ordering::Relaxed);
    }
}

#[derive(Debug)]
pub(crate) struct TextureViewInner {
    pub texture: Texture,
    /// `None`: invalid.
    pub view: Option<ViewDesc>,
}

#[derive(Debug, Clone)]
pub(crate) struct TextureView(pub Arc<TextureViewInner>);

impl TextureViewInterface for TextureView {}

#[derive(Debug, Clone)]
pub(crate) struct Sampler {
    pub state: SamplerState,
    pub comparison: bool,
    pub filtering: bool,
    pub invalid: bool,
}

impl SamplerInterface for Sampler {}

// ---------------------------------------------------------------------------------------------
// Bind groups and layouts

#[derive(Debug)]
pub(crate) struct BindGroupLayoutInner {
    pub entries: Vec<wgpu::BindGroupLayoutEntry>,
    pub invalid: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct BindGroupLayout(pub Arc<BindGroupLayoutInner>);

impl BindGroupLayoutInterface for BindGroupLayout {}

impl BindGroupLayout {
    /// Two layouts are compatible when their entries are equal (wgpu's rule for bind groups made from
    /// another layout object).
    pub(crate) fn compatible(&self, other: &BindGroupLayout) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || sorted(&self.0.entries) == sorted(&other.0.entries)
    }
}

fn sorted(e: &[wgpu::BindGroupLayoutEntry]) -> Vec<wgpu::BindGroupLayoutEntry> {
    let mut v = e.to_vec();
    v.sort_by_key(|e| e.binding);
    v
}

/// A resource bound at one binding.
#[derive(Debug, Clone)]
pub(crate) enum Bound {
    Buffer { buffer: Buffer, offset: u64, size: u64, dynamic: bool },
    Texture(TextureView),
    Sampler(Sampler),
}

#[derive(Debug)]
pub(crate) struct BindGroupInner {
    pub layout: BindGroupLayout,
    pub entries: Vec<(u32, Bound)>,
    pub invalid: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct BindGroup(pub Arc<BindGroupInner>);

impl BindGroupInterface for BindGroup {}

impl BindGroup {
    /// The dynamic buffer bindings in binding order (the order dynamic offsets are given in).
    pub(crate) fn dynamic_count(&self) -> usize {
        self.0.entries.iter().filter(|(_, b)| matches!(b, Bound::Buffer { dynamic: true, .. })).count()
    }
}

#[derive(Debug)]
pub(crate) struct PipelineLayoutInner {
    pub groups: Vec<BindGroupLayout>,
    pub invalid: bool,
}

#[derive(Debug, Clone)]
pub(crate) struct PipelineLayout(pub Arc<PipelineLayoutInner>);

impl PipelineLayoutInterface for PipelineLayout {}

// ---------------------------------------------------------------------------------------------
// Shader modules and pipelines

#[derive(Debug, Clone)]
pub(crate) struct ShaderModule(pub Arc<Result<Arc<shader::Module>, String>>);

impl ShaderModuleInterface for ShaderModule {
    fn get_compilation_info(&self) -> Pin<Box<dyn ShaderCompilationInfoFuture>> {
        let messages = match &*self.0 {
            Ok(_) => Vec::new(),
            Err(e) => vec![wgpu::CompilationMessage {
                message: e.clone(),
                message_type: wgpu::CompilationMessageType::Error,
                location: None,
            }],
        };
        Box::pin(std::future::ready(wgpu::CompilationInfo { messages }))
    }
}

/// A render pipeline: its programs, their linkage and the fixed-function state.
pub(crate) struct RenderPipelineInner {
    pub layout: Vec<BindGroupLayout>,
    pub vertex: Program,
    pub fragment: Option<Program>,
    pub linkage: Linkage,
    pub attributes: Vec<AttributeFetch>,
    pub buffers: Vec<BufferLayout>,
    pub desc_primitive: wgpu::PrimitiveState,
    pub depth: Option<wgpu::DepthStencilState>,
    pub targets: Vec<Option<wgpu::ColorTargetState>>,
}

impl std::fmt::Debug for RenderPipelineInner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderPipeline").field("targets", &self.targets).finish_non_exhaustive()
    }
}

#[derive(Debug, Clone)]
pub(crate) struct RenderPipeline {
    /// `None`: invalid.
    pub inner: Option<Arc<RenderPipelineInner>>,
    pub shared: Arc<DeviceShared>,
}

impl RenderPipelineInterface for RenderPipeline {
    fn get_bind_group_layout(&self, index: u32) -> DispatchBindGroupLayout {
        let layout = self.inner.as_ref().and_then(|p| p.layout.get(index as usize).cloned());
        match layout {
            Some(l) => DispatchBindGroupLayout::custom(l),
            None => {
                self.shared.errors.report(validation(
                    "RenderPipeline::get_bind_group_layout",
                    format!("the pipeline has no bind group {index}"),
                ));
                DispatchBindGroupLayout::custom(BindGroupLayout(Arc::new(BindGroupLayoutInner {
                    entries: Vec::new(),
                    invalid: true,
                })))
            }
        }
    }
}

/// Whatever the adapter does not implement (compute, queries, ray tracing, bundles, external
/// textures): an invalid object whose creation reported the error.
#[derive(Debug)]
pub(crate) struct Unsupported;

impl ComputePipelineInterface for Unsupported {
    fn get_bind_group_layout(&self, _index: u32) -> DispatchBindGroupLayout {
        DispatchBindGroupLayout::custom(BindGroupLayout(Arc::new(BindGroupLayoutInner {
            entries: Vec::new(),
            invalid: true,
        })))
    }
}
impl PipelineCacheInterface for Unsupported {
    fn get_data(&self) -> Option<Vec<u8>> {
        None
    }
}
impl QuerySetInterface for Unsupported {
    fn destroy(&self) {}
}
impl BlasInterface for Unsupported {
    fn prepare_compact_async(&self, callback: BlasCompactCallback) {
        callback(Err(wgpu::BlasAsyncError));
    }
    fn ready_for_compaction(&self) -> bool {
        false
    }
}
impl TlasInterface for Unsupported {}
impl ExternalTextureInterface for Unsupported {
    fn destroy(&self) {}
}
impl RenderBundleInterface for Unsupported {}
impl RenderBundleEncoderInterface for Unsupported {
    fn set_pipeline(&mut self, _: &DispatchRenderPipeline) {}
    fn set_bind_group(&mut self, _: u32, _: Option<&DispatchBindGroup>, _: &[wgpu::DynamicOffset]) {}
    fn set_index_buffer(&mut self, _: &DispatchBuffer, _: wgpu::IndexFormat, _: u64, _: Option<wgpu::BufferSize>) {}
    fn set_vertex_buffer(&mut self, _: u32, _: Option<&DispatchBuffer>, _: u64, _: Option<wgpu::BufferSize>) {}
    fn set_immediates(&mut self, _: u32, _: &[u8]) {}
    fn draw(&mut self, _: std::ops::Range<u32>, _: std::ops::Range<u32>) {}
    fn draw_indexed(&mut self, _: std::ops::Range<u32>, _: i32, _: std::ops::Range<u32>) {}
    fn draw_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn finish(self, _: &wgpu::RenderBundleDescriptor<'_>) -> DispatchRenderBundle
    where
        Self: Sized,
    {
        DispatchRenderBundle::custom(Unsupported)
    }
    fn finish_boxed(self: Box<Self>, _: &wgpu::RenderBundleDescriptor<'_>) -> DispatchRenderBundle {
        DispatchRenderBundle::custom(Unsupported)
    }
}
