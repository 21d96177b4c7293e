//! Command encoders (docs/DESIGN.md §13.3): copies and clears checked when recorded as wgpu-core
//! checks them, render passes begun; an encoder that recorded an error reports it at `finish` and its
//! command buffer runs nothing.

use std::sync::{Arc, Mutex};

use wgpu::custom::*;

use crate::backend::buffer::Buffer;
use crate::backend::error::{lock, validation};
use crate::backend::pass::{ComputePass, PassState, RenderPass};
use crate::backend::record::*;
use crate::backend::resource::*;
#[derive(Debug)]
pub(crate) struct CommandEncoder {
    shared: Arc<DeviceShared>,
    rec: Arc<Mutex<Recording>>,
}

impl CommandEncoder {
    pub(crate) fn new(shared: Arc<DeviceShared>) -> Self {
        CommandEncoder { shared, rec: Arc::new(Mutex::new(Recording::default())) }
    }

    fn record(&self, call: &str, f: impl FnOnce() -> Result<Command, String>) {
        let mut rec = lock(&self.rec);
        match f() {
            Ok(c) => rec.commands.push(c),
            Err(e) => rec.fail(format!("{call}: {e}")),
        }
    }
}

impl CommandEncoderInterface for CommandEncoder {
    fn copy_buffer_to_buffer(
        &self,
        source: &DispatchBuffer,
        source_offset: u64,
        destination: &DispatchBuffer,
        destination_offset: u64,
        copy_size: Option<u64>,
    ) {
        self.record("CommandEncoder::copy_buffer_to_buffer", || {
            let (src, dst) = (buffer(source)?, buffer(destination)?);
            needs(&src, wgpu::BufferUsages::COPY_SRC, "source")?;
            needs(&dst, wgpu::BufferUsages::COPY_DST, "destination")?;
            let size = copy_size.unwrap_or(src.0.size.saturating_sub(source_offset));
            if !source_offset.is_multiple_of(4) || !destination_offset.is_multiple_of(4) || !size.is_multiple_of(4) {
                return Err("offsets and size must be multiples of 4".into());
            }
            if source_offset.checked_add(size).is_none_or(|e| e > src.0.size)
                || destination_offset.checked_add(size).is_none_or(|e| e > dst.0.size)
            {
                return Err(format!("copying {size} bytes runs past the end of a buffer"));
            }
            if Arc::ptr_eq(&src.0, &dst.0) {
                return Err("source and destination are the same buffer".into());
            }
            Ok(Command::CopyBufferToBuffer {
                src,
                src_offset: source_offset,
                dst,
                dst_offset: destination_offset,
                size,
            })
        });
    }

    fn copy_buffer_to_texture(
        &self,
        source: wgpu::TexelCopyBufferInfo<'_>,
        destination: wgpu::TexelCopyTextureInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        self.record("CommandEncoder::copy_buffer_to_texture", || {
            let src = source.buffer.as_custom::<Buffer>().cloned().ok_or("not a skyrast buffer")?;
            needs(&src, wgpu::BufferUsages::COPY_SRC, "source")?;
            let dst = TexelTarget::of(&destination)?;
            dst.texture.usable("destination")?;
            if !dst.texture.0.desc.usage.contains(wgpu::TextureUsages::COPY_DST) {
                return Err("the texture lacks usage COPY_DST".into());
            }
            crate::backend::texture::check_buffer_copy_layout(dst.texture.0.desc.format, &source.layout)?;
            Ok(Command::CopyBufferToTexture { src, layout: source.layout, dst, size: copy_size })
        });
    }

    fn copy_texture_to_buffer(
        &self,
        source: wgpu::TexelCopyTextureInfo<'_>,
        destination: wgpu::TexelCopyBufferInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        self.record("CommandEncoder::copy_texture_to_buffer", || {
            let dst = destination.buffer.as_custom::<Buffer>().cloned().ok_or("not a skyrast buffer")?;
            needs(&dst, wgpu::BufferUsages::COPY_DST, "destination")?;
            let src = TexelTarget::of(&source)?;
            src.texture.usable("source")?;
            if !src.texture.0.desc.usage.contains(wgpu::TextureUsages::COPY_SRC) {
                return Err("the texture lacks usage COPY_SRC".into());
            }
            crate::backend::texture::check_buffer_copy_layout(src.texture.0.desc.format, &destination.layout)?;
            Ok(Command::CopyTextureToBuffer { src, dst, layout: destination.layout, size: copy_size })
        });
    }

    fn copy_texture_to_texture(
        &self,
        source: wgpu::TexelCopyTextureInfo<'_>,
        destination: wgpu::TexelCopyTextureInfo<'_>,
        copy_size: wgpu::Extent3d,
    ) {
        self.record("CommandEncoder::copy_texture_to_texture", || {
            let src = TexelTarget::of(&source)?;
            let dst = TexelTarget::of(&destination)?;
            src.texture.usable("source")?;
            dst.texture.usable("destination")?;
            if !src.texture.0.desc.usage.contains(wgpu::TextureUsages::COPY_SRC) {
                return Err("the source lacks usage COPY_SRC".into());
            }
            if !dst.texture.0.desc.usage.contains(wgpu::TextureUsages::COPY_DST) {
                return Err("the destination lacks usage COPY_DST".into());
            }
            let (a, b) = (src.texture.0.desc.format, dst.texture.0.desc.format);
            if a.remove_srgb_suffix() != b.remove_srgb_suffix() {
                return Err(format!("formats {a:?} and {b:?} are not copy-compatible"));
            }
            Ok(Command::CopyTextureToTexture { src, dst, size: copy_size })
        });
    }

    fn begin_compute_pass(&self, _desc: &wgpu::ComputePassDescriptor<'_>) -> DispatchComputePass {
        lock(&self.rec)
            .fail("CommandEncoder::begin_compute_pass: compute is not supported by the skyrast adapter".into());
        DispatchComputePass::custom(ComputePass)
    }

    fn begin_render_pass(&self, desc: &wgpu::RenderPassDescriptor<'_>) -> DispatchRenderPass {
        let pass = match begin_pass(desc) {
            Ok(p) => Some(p),
            Err(e) => {
                lock(&self.rec).fail(format!("CommandEncoder::begin_render_pass: {e}"));
                None
            }
        };
        let state = pass.as_ref().map(|p| PassState::new(p.width, p.height));
        DispatchRenderPass::custom(RenderPass { rec: self.rec.clone(), pass, state, error: None })
    }

    fn finish(&mut self) -> DispatchCommandBuffer {
        let rec = std::mem::take(&mut *lock(&self.rec));
        if let Some(e) = &rec.error {
            self.shared.errors.report(validation("CommandEncoder::finish", e));
        }
        DispatchCommandBuffer::custom(CommandBuffer {
            commands: Mutex::new(if rec.error.is_some() { None } else { Some(rec.commands) }),
        })
    }

    fn clear_texture(&self, texture: &DispatchTexture, subresource_range: &wgpu::ImageSubresourceRange) {
        self.record("CommandEncoder::clear_texture", || {
            let texture = texture.as_custom::<Texture>().cloned().ok_or("not a skyrast texture")?;
            texture.usable("clear_texture")?;
            Ok(Command::ClearTexture { texture, range: *subresource_range })
        });
    }

    fn clear_buffer(&self, b: &DispatchBuffer, offset: u64, size: Option<u64>) {
        self.record("CommandEncoder::clear_buffer", || {
            let buffer = buffer(b)?;
            needs(&buffer, wgpu::BufferUsages::COPY_DST, "clear_buffer")?;
            let size = size.unwrap_or(buffer.0.size.saturating_sub(offset));
            if !offset.is_multiple_of(4)
                || !size.is_multiple_of(4)
                || offset.checked_add(size).is_none_or(|e| e > buffer.0.size)
            {
                return Err(format!("range {offset}+{size} is misaligned or outside the buffer"));
            }
            Ok(Command::ClearBuffer { buffer, offset, size })
        });
    }

    fn insert_debug_marker(&self, _label: &str) {}
    fn push_debug_group(&self, _label: &str) {}
    fn pop_debug_group(&self) {}

    fn write_timestamp(&self, _query_set: &DispatchQuerySet, _query_index: u32) {
        lock(&self.rec)
            .fail("CommandEncoder::write_timestamp: queries are not supported by the skyrast adapter".into());
    }

    fn resolve_query_set(&self, _: &DispatchQuerySet, _: u32, _: u32, _: &DispatchBuffer, _: u64) {
        lock(&self.rec)
            .fail("CommandEncoder::resolve_query_set: queries are not supported by the skyrast adapter".into());
    }

    fn mark_acceleration_structures_built<'a>(
        &self,
        _blas: &mut dyn Iterator<Item = &'a wgpu::Blas>,
        _tlas: &mut dyn Iterator<Item = &'a wgpu::Tlas>,
    ) {
        lock(&self.rec).fail("ray tracing is not supported by the skyrast adapter".into());
    }

    fn build_acceleration_structures<'a>(
        &self,
        _blas: &mut dyn Iterator<Item = &'a wgpu::BlasBuildEntry<'a>>,
        _tlas: &mut dyn Iterator<Item = &'a wgpu::Tlas>,
    ) {
        lock(&self.rec).fail("ray tracing is not supported by the skyrast adapter".into());
    }

    fn transition_resources<'a>(
        &mut self,
        _buffer_transitions: &mut dyn Iterator<Item = wgpu::wgt::BufferTransition<&'a DispatchBuffer>>,
        _texture_transitions: &mut dyn Iterator<Item = wgpu::wgt::TextureTransition<&'a DispatchTexture>>,
    ) {
    }
}

/// Checks a pass's attachments (usage, one mip level and layer each, equal sizes, renderable
/// formats) and records them.
fn begin_pass(desc: &wgpu::RenderPassDescriptor<'_>) -> Result<PassRecord, String> {
    if desc.timestamp_writes.is_some() || desc.occlusion_query_set.is_some() {
        return Err("queries are not supported by the skyrast adapter".into());
    }
    if desc.multiview_mask.is_some() {
        return Err("multiview is not supported by the skyrast adapter".into());
    }
    let mut size: Option<(u32, u32)> = None;
    let mut check_size = |w: u32, h: u32| -> Result<(), String> {
        match size {
            Some(s) if s != (w, h) => Err(format!("attachments differ in size: {}x{} and {w}x{h}", s.0, s.1)),
            _ => {
                size = Some((w, h));
                Ok(())
            }
        }
    };
    let mut colors = Vec::new();
    for (i, a) in desc.color_attachments.iter().enumerate() {
        let Some(a) = a else {
            colors.push(None);
            continue;
        };
        if a.resolve_target.is_some() {
            return Err(format!("colour attachment {i}: resolve targets need multisampling, which is not supported"));
        }
        let view = a.view.as_custom::<TextureView>().cloned().ok_or("not a skyrast view")?;
        let (w, h, layer) = attachment_of(&view, a.depth_slice, i)?;
        if view.0.texture.0.desc.format.is_depth_stencil_format() {
            return Err(format!("colour attachment {i} has a depth format"));
        }
        check_size(w, h)?;
        let load = match a.ops.load {
            wgpu::LoadOp::Clear(c) => Some(c),
            wgpu::LoadOp::Load => None,
            // Whatever the attachment holds is allowed; zeros are one such value, and deterministic.
            wgpu::LoadOp::DontCare(_) => Some(wgpu::Color::TRANSPARENT),
        };
        colors.push(Some(ColorRecord { view, layer, load, store: a.ops.store == wgpu::StoreOp::Store }));
    }
    let depth = match &desc.depth_stencil_attachment {
        Some(d) => {
            let view = d.view.as_custom::<TextureView>().cloned().ok_or("not a skyrast view")?;
            let (w, h, _) = attachment_of(&view, None, usize::MAX)?;
            if !view.0.texture.0.desc.format.is_depth_stencil_format() {
                return Err("the depth attachment's format has no depth".into());
            }
            check_size(w, h)?;
            let (load, store, read_only) = match &d.depth_ops {
                Some(ops) => (
                    match ops.load {
                        wgpu::LoadOp::Clear(v) => {
                            if !(0.0..=1.0).contains(&v) {
                                return Err(format!("depth clear value {v} is outside [0, 1]"));
                            }
                            Some(v)
                        }
                        wgpu::LoadOp::Load => None,
                        wgpu::LoadOp::DontCare(_) => Some(0.0),
                    },
                    ops.store == wgpu::StoreOp::Store,
                    false,
                ),
                None => (None, true, true),
            };
            Some(DepthRecord { view, load, store, read_only })
        }
        None => None,
    };
    let (width, height) = size.ok_or("a render pass needs at least one attachment")?;
    Ok(PassRecord { width, height, colors, depth, draws: Vec::new() })
}

/// An attachment view's size and layer, checked.
fn attachment_of(view: &TextureView, depth_slice: Option<u32>, i: usize) -> Result<(u32, u32, u32), String> {
    let what = if i == usize::MAX { "the depth attachment".to_string() } else { format!("colour attachment {i}") };
    let v = view.0.view.as_ref().ok_or_else(|| format!("{what}: the view is invalid"))?;
    let t = &view.0.texture;
    t.usable(&what)?;
    if !t.0.desc.usage.contains(wgpu::TextureUsages::RENDER_ATTACHMENT) {
        return Err(format!("{what}: the texture lacks usage RENDER_ATTACHMENT"));
    }
    if v.mip_count != 1 || (v.layer_count != 1 && t.0.desc.dimension != wgpu::TextureDimension::D3) {
        return Err(format!("{what}: an attachment view must have one mip level and one layer"));
    }
    let w = (t.0.desc.size.width >> v.base_mip).max(1);
    let h = (t.0.desc.size.height >> v.base_mip).max(1);
    let layer = match t.0.desc.dimension {
        wgpu::TextureDimension::D3 => {
            depth_slice.ok_or_else(|| format!("{what}: a 3D attachment needs depth_slice"))?
        }
        _ => v.base_layer,
    };
    Ok((w, h, layer))
}
