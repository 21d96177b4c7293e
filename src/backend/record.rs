//! Recorded commands (docs/DESIGN.md §13.3): what an encoder and its passes record, with the resources
//! they name, for the queue to run.

use std::sync::Mutex;

use wgpu::custom::DispatchBuffer;

use wgpu::custom::CommandBufferInterface;

use crate::backend::buffer::Buffer;
use crate::backend::draw::DrawCall;
use crate::backend::resource::*;
#[derive(Debug)]
pub(crate) enum Command {
    CopyBufferToBuffer { src: Buffer, src_offset: u64, dst: Buffer, dst_offset: u64, size: u64 },
    CopyBufferToTexture { src: Buffer, layout: wgpu::TexelCopyBufferLayout, dst: TexelTarget, size: wgpu::Extent3d },
    CopyTextureToBuffer { src: TexelTarget, dst: Buffer, layout: wgpu::TexelCopyBufferLayout, size: wgpu::Extent3d },
    CopyTextureToTexture { src: TexelTarget, dst: TexelTarget, size: wgpu::Extent3d },
    ClearBuffer { buffer: Buffer, offset: u64, size: u64 },
    ClearTexture { texture: Texture, range: wgpu::ImageSubresourceRange },
    RenderPass(Box<PassRecord>),
}

/// A texture subresource region of a copy.
#[derive(Debug, Clone)]
pub(crate) struct TexelTarget {
    pub texture: Texture,
    pub mip_level: u32,
    pub origin: wgpu::Origin3d,
    pub aspect: wgpu::TextureAspect,
}

impl TexelTarget {
    pub(crate) fn of(info: &wgpu::TexelCopyTextureInfo<'_>) -> Result<Self, String> {
        let texture = info.texture.as_custom::<Texture>().ok_or("not a skyrast texture")?.clone();
        Ok(TexelTarget { texture, mip_level: info.mip_level, origin: info.origin, aspect: info.aspect })
    }
}

/// A colour attachment of a pass.
#[derive(Debug, Clone)]
pub(crate) struct ColorRecord {
    pub view: TextureView,
    pub layer: u32,
    pub load: Option<wgpu::Color>,
    pub store: bool,
}

/// The depth attachment of a pass.
#[derive(Debug, Clone)]
pub(crate) struct DepthRecord {
    pub view: TextureView,
    pub load: Option<f32>,
    pub store: bool,
    pub read_only: bool,
}

/// A draw with the state it was recorded under.
#[derive(Debug, Clone)]
pub(crate) struct DrawRecord {
    pub pipeline: RenderPipeline,
    pub bind_groups: Vec<Option<(BindGroup, Vec<u32>)>>,
    pub vertex_buffers: Vec<Option<(Buffer, u64, u64)>>,
    pub index: Option<(Buffer, wgpu::IndexFormat, u64, u64)>,
    pub viewport: (f32, f32, f32, f32, f32, f32),
    pub scissor: (u32, u32, u32, u32),
    pub blend_constant: [f32; 4],
    pub call: DrawCall,
}

/// A recorded render pass.
#[derive(Debug)]
pub(crate) struct PassRecord {
    pub width: u32,
    pub height: u32,
    pub colors: Vec<Option<ColorRecord>>,
    pub depth: Option<DepthRecord>,
    pub draws: Vec<DrawRecord>,
}

#[derive(Debug)]
pub(crate) struct CommandBuffer {
    pub commands: Mutex<Option<Vec<Command>>>,
}

impl CommandBufferInterface for CommandBuffer {}

#[derive(Debug, Default)]
pub(crate) struct Recording {
    pub commands: Vec<Command>,
    pub error: Option<String>,
}

impl Recording {
    pub(crate) fn fail(&mut self, e: String) {
        if self.error.is_none() {
            self.error = Some(e);
        }
    }
}

pub(crate) fn buffer(b: &DispatchBuffer) -> Result<Buffer, String> {
    b.as_custom::<Buffer>().cloned().ok_or_else(|| "not a skyrast buffer".into())
}

pub(crate) fn needs(b: &Buffer, usage: wgpu::BufferUsages, call: &str) -> Result<(), String> {
    if b.0.invalid {
        return Err(format!("{call}: the buffer is invalid"));
    }
    if !b.0.usage.contains(usage) {
        return Err(format!("{call}: the buffer lacks usage {usage:?} ({:?})", b.0.usage));
    }
    Ok(())
}
