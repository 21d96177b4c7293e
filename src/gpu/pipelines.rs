//! Render pipelines from skyrast's pipeline state (converted one to one, `convert.rs`), cached by
//! what makes them differ.

use super::GpuRenderer;
use crate::pipeline::state::{BlendState, DepthState, PipelineState, PrimitiveState};
use crate::pipeline::target::{DepthFormat, TextureFormat};

/// Render pipelines by what makes them differ: lavapipe compiles each one, so a frame drawing the
/// same state many times (six faces of each shadow and environment) builds it once.
/// The colour format is `None` for depth-only pipelines (shadow faces).
pub(super) type PipelineKey =
    (PipelineKind, Option<(TextureFormat, DepthFormat)>, PrimitiveState, Option<DepthState>, Option<BlendState>);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum PipelineKind {
    /// `sky.wgsl` with its override constants: the number of layers and the mask of turning cube maps.
    Sky {
        layers: u32,
        rotated: u32,
    },
    Object,
    DepthOnly,
    Mip,
}

pub(super) fn vertex_state<'a>(
    module: &'a wgpu::ShaderModule,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
) -> wgpu::VertexState<'a> {
    wgpu::VertexState { module, entry_point: Some("vs_main"), compilation_options: Default::default(), buffers }
}

pub(super) fn vertex_layout(stride: u64, attributes: &[wgpu::VertexAttribute]) -> Option<wgpu::VertexBufferLayout<'_>> {
    Some(wgpu::VertexBufferLayout { array_stride: stride, step_mode: wgpu::VertexStepMode::Vertex, attributes })
}

pub(super) fn primitive_state(state: &PipelineState) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        front_face: state.primitive.front_face.into(),
        cull_mode: state.primitive.cull_mode.into(),
        unclipped_depth: state.primitive.unclipped_depth,
        ..Default::default()
    }
}

/// wgpu's depth format for a colour view's depth buffer.
pub(super) fn wgpu_depth_format(f: DepthFormat) -> wgpu::TextureFormat {
    match f {
        DepthFormat::Depth32Float => wgpu::TextureFormat::Depth32Float,
        DepthFormat::Depth24Plus => wgpu::TextureFormat::Depth24Plus,
        DepthFormat::Depth16Unorm => wgpu::TextureFormat::Depth16Unorm,
    }
}

pub(super) fn depth_stencil_state(state: &PipelineState, depth: DepthFormat) -> wgpu::DepthStencilState {
    // No depth state: no test and no write, as on the CPU.
    let (write, compare) = match state.depth {
        Some(d) => (d.depth_write_enabled, d.depth_compare.into()),
        None => (false, wgpu::CompareFunction::Always),
    };
    wgpu::DepthStencilState {
        format: wgpu_depth_format(depth),
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

pub(super) const SKY_ATTRIBUTES: &[wgpu::VertexAttribute] = &wgpu::vertex_attr_array![0 => Float32x3];

pub(super) const OBJECT_ATTRIBUTES: &[wgpu::VertexAttribute] =
    &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];

impl GpuRenderer {
    /// The pipeline of `key`, built by `make` the first time it is asked for.
    pub(super) fn cached(&self, key: PipelineKey, make: impl FnOnce() -> wgpu::RenderPipeline) -> wgpu::RenderPipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        cache.entry(key).or_insert_with(make).clone()
    }

    pub(super) fn pipeline(
        &self,
        kind: PipelineKind,
        state: &PipelineState,
        format: TextureFormat,
        depth: DepthFormat,
    ) -> wgpu::RenderPipeline {
        let key = (kind, Some((format, depth)), state.primitive, state.depth, state.blend);
        self.cached(key, || self.make_pipeline(kind, state, format, depth))
    }

    pub(super) fn make_pipeline(
        &self,
        kind: PipelineKind,
        state: &PipelineState,
        format: TextureFormat,
        depth: DepthFormat,
    ) -> wgpu::RenderPipeline {
        let constants: Vec<(&str, f64)> = match kind {
            PipelineKind::Sky { layers, rotated } => {
                vec![("LAYERS", f64::from(layers)), ("ROTATED", f64::from(rotated))]
            }
            _ => Vec::new(),
        };
        let (module, layout, stride, attributes) = match kind {
            PipelineKind::Sky { .. } => (&self.sky_module, &self.layouts.sky_pipeline, 32, SKY_ATTRIBUTES),
            PipelineKind::Object => (&self.object_module, &self.layouts.object_pipeline, 32, OBJECT_ATTRIBUTES),
            PipelineKind::DepthOnly | PipelineKind::Mip => unreachable!("built by their own functions"),
        };
        let buffers = [vertex_layout(stride, attributes)];
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pipeline"),
            layout: Some(layout),
            vertex: vertex_state(module, &buffers),
            primitive: primitive_state(state),
            depth_stencil: Some(depth_stencil_state(state, depth)),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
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
    pub(super) fn depth_only_pipeline(&self, state: &PipelineState) -> wgpu::RenderPipeline {
        let key = (PipelineKind::DepthOnly, None, state.primitive, state.depth, state.blend);
        self.cached(key, || self.make_depth_only_pipeline(state))
    }

    pub(super) fn make_depth_only_pipeline(&self, state: &PipelineState) -> wgpu::RenderPipeline {
        let buffers = [vertex_layout(32, OBJECT_ATTRIBUTES)];
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("depth only"),
            layout: Some(&self.layouts.depth_pipeline),
            vertex: vertex_state(&self.object_module, &buffers),
            primitive: primitive_state(state),
            depth_stencil: Some(depth_stencil_state(state, DepthFormat::Depth32Float)),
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

    pub(super) fn mip_pipeline(&self, format: TextureFormat) -> wgpu::RenderPipeline {
        let key = (PipelineKind::Mip, Some((format, DepthFormat::Depth32Float)), PrimitiveState::default(), None, None);
        self.cached(key, || self.make_mip_pipeline(format))
    }

    pub(super) fn make_mip_pipeline(&self, format: TextureFormat) -> wgpu::RenderPipeline {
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
}
