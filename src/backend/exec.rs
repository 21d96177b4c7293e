//! Running a command buffer (docs/DESIGN.md §13.3): copies, clears, and render passes with their load
//! operations, draws in order and store operations.

use std::sync::{Arc, RwLockReadGuard, RwLockWriteGuard};

use crate::backend::buffer::Buffer;
use crate::backend::draw::{ColorAttachment, DepthAttachment, DrawCall, DrawInputs, PipelineDraw};
use crate::backend::error::lock;
use crate::backend::record::*;
use crate::backend::resource::*;
use crate::backend::shader::{Resources, SampledView, SamplerState};
use crate::backend::texture::{BoundView, TextureData};
use crate::backend::{colour, raster};
use crate::pipeline::setup::Viewport;
fn read<T>(l: &std::sync::RwLock<T>) -> RwLockReadGuard<'_, T> {
    l.read().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn write<T>(l: &std::sync::RwLock<T>) -> RwLockWriteGuard<'_, T> {
    l.write().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl CommandBuffer {
    /// Runs the commands in order. A command buffer runs once; a resource destroyed or mapped since
    /// recording is an error at submit, as in wgpu.
    pub(crate) fn execute(&self, shared: &DeviceShared) -> Result<(), String> {
        let commands = lock(&self.commands).take().ok_or("the command buffer is invalid or was already submitted")?;
        for c in &commands {
            execute(c, shared)?;
        }
        Ok(())
    }
}

fn execute(c: &Command, shared: &DeviceShared) -> Result<(), String> {
    match c {
        Command::CopyBufferToBuffer { src, src_offset, dst, dst_offset, size } => {
            src.usable("copy_buffer_to_buffer")?;
            dst.usable("copy_buffer_to_buffer")?;
            let bytes = src.0.data.read()[*src_offset as usize..(*src_offset + *size) as usize].to_vec();
            dst.0.data.write()[*dst_offset as usize..(*dst_offset + *size) as usize].copy_from_slice(&bytes);
        }
        Command::CopyBufferToTexture { src, layout, dst, size } => {
            src.usable("copy_buffer_to_texture")?;
            dst.texture.usable("copy_buffer_to_texture")?;
            let data = src.0.data.read();
            texture_mut(&mut write(&dst.texture.0.data))?.write(
                dst.mip_level,
                dst.origin,
                dst.aspect,
                &data,
                *layout,
                *size,
            )?;
        }
        Command::CopyTextureToBuffer { src, dst, layout, size } => {
            src.texture.usable("copy_texture_to_buffer")?;
            dst.usable("copy_texture_to_buffer")?;
            let mut data = dst.0.data.write();
            texture_ref(&read(&src.texture.0.data))?.read(
                src.mip_level,
                src.origin,
                src.aspect,
                *size,
                *layout,
                &mut data,
            )?;
        }
        Command::CopyTextureToTexture { src, dst, size } => {
            src.texture.usable("copy_texture_to_texture")?;
            dst.texture.usable("copy_texture_to_texture")?;
            if Arc::ptr_eq(&src.texture.0, &dst.texture.0) {
                let mut d = write(&dst.texture.0.data);
                texture_mut(&mut d)?.copy_within(dst.mip_level, dst.origin, src.mip_level, src.origin, *size)?;
            } else {
                let s = read(&src.texture.0.data);
                let s = texture_ref(&s)?;
                texture_mut(&mut write(&dst.texture.0.data))?.copy_from(
                    dst.mip_level,
                    dst.origin,
                    s,
                    src.mip_level,
                    src.origin,
                    *size,
                )?;
            }
        }
        Command::ClearBuffer { buffer, offset, size } => {
            buffer.usable("clear_buffer")?;
            buffer.0.data.write()[*offset as usize..(*offset + *size) as usize].fill(0);
        }
        Command::ClearTexture { texture, range } => {
            texture.usable("clear_texture")?;
            let mut d = write(&texture.0.data);
            clear_range(texture_mut(&mut d)?, &texture.0.desc, range);
        }
        Command::RenderPass(pass) => run_pass(pass, shared)?,
    }
    Ok(())
}

/// What a draw's shaders read: buffer bytes, views and samplers by group and binding.
struct DrawResources<'a> {
    buffers: Vec<((u32, u32), &'a [u8])>,
    views: Vec<((u32, u32), BoundView<'a>)>,
    samplers: Vec<((u32, u32), SamplerState)>,
}

impl Resources for DrawResources<'_> {
    fn buffer(&self, group: u32, binding: u32) -> Option<&[u8]> {
        self.buffers.iter().find(|(k, _)| *k == (group, binding)).map(|(_, b)| *b)
    }
    fn texture(&self, group: u32, binding: u32) -> Option<&dyn SampledView> {
        self.views.iter().find(|(k, _)| *k == (group, binding)).map(|(_, v)| v as &dyn SampledView)
    }
    fn sampler(&self, group: u32, binding: u32) -> Option<&SamplerState> {
        self.samplers.iter().find(|(k, _)| *k == (group, binding)).map(|(_, s)| s)
    }
}

/// Runs a render pass: load operations, the draws in order, store operations.
fn run_pass(pass: &PassRecord, shared: &DeviceShared) -> Result<(), String> {
    // Attachment textures, each locked for writing once (two attachments on one texture are
    // refused: their subresources would need separate locks).
    let mut textures: Vec<Texture> = Vec::new();
    for t in
        pass.colors.iter().flatten().map(|c| &c.view.0.texture).chain(pass.depth.as_ref().map(|d| &d.view.0.texture))
    {
        t.usable("render pass attachment")?;
        if textures.iter().any(|u| Arc::ptr_eq(&u.0, &t.0)) {
            return Err("two attachments of one pass are views of the same texture".into());
        }
        textures.push(t.clone());
    }
    let mut locks: Vec<RwLockWriteGuard<'_, Option<TextureData>>> = textures.iter().map(|t| write(&t.0.data)).collect();
    let mut guards: Vec<&mut TextureData> = Vec::new();
    for l in &mut locks {
        guards.push(l.as_mut().ok_or("an attachment's texture is invalid")?);
    }
    let slot_of = |t: &Texture| textures.iter().position(|u| Arc::ptr_eq(&u.0, &t.0)).unwrap_or(0);
    // Load operations.
    for c in pass.colors.iter().flatten() {
        let v = c.view.0.view.as_ref().ok_or("an attachment view is invalid")?;
        if let Some(color) = c.load {
            guards[slot_of(&c.view.0.texture)].clear_color(v.base_mip, c.layer, color);
        }
    }
    if let Some(d) = &pass.depth {
        let v = d.view.0.view.as_ref().ok_or("the depth view is invalid")?;
        if let Some(z) = d.load {
            guards[slot_of(&d.view.0.texture)].clear_depth(v.base_mip, v.base_layer, z);
        }
    }
    for draw in &pass.draws {
        run_draw(pass, draw, &textures, &mut guards, shared)?;
    }
    // Store operations: a discarded attachment reads as zeros afterwards (wgpu-core's lazy clear).
    for c in pass.colors.iter().flatten() {
        let v = c.view.0.view.as_ref().ok_or("an attachment view is invalid")?;
        if !c.store {
            guards[slot_of(&c.view.0.texture)].clear_color(v.base_mip, c.layer, wgpu::Color::TRANSPARENT);
        }
    }
    if let Some(d) = &pass.depth {
        let v = d.view.0.view.as_ref().ok_or("the depth view is invalid")?;
        if !d.store {
            guards[slot_of(&d.view.0.texture)].clear_depth(v.base_mip, v.base_layer, 0.0);
        }
    }
    Ok(())
}

fn run_draw(
    pass: &PassRecord,
    draw: &DrawRecord,
    textures: &[Texture],
    guards: &mut [&mut TextureData],
    shared: &DeviceShared,
) -> Result<(), String> {
    let p = draw.pipeline.inner.as_ref().ok_or("the pipeline is invalid")?;
    // A draw's working memory grows with its vertices and instances (each shaded vertex, each set-up
    // triangle): bounded by the budget before anything is allocated, never an abort.
    let (vertices, instances) = match &draw.call {
        DrawCall::Vertices { vertices, instances } => (vertices.len() as u64, instances.len() as u64),
        DrawCall::Indexed { indices, instances, .. } => (indices.len() as u64, instances.len() as u64),
    };
    let per_vertex = 16 + 4 * (p.linkage.varyings as u64 + p.linkage.flats as u64) + 4 * 64;
    let need = vertices
        .saturating_mul(per_vertex)
        .saturating_add(vertices.saturating_mul(instances).saturating_mul(100 + 12 * p.linkage.varyings as u64));
    if need > shared.config.max_memory {
        return Err(format!(
            "out of memory: a draw of {vertices} vertices and {instances} instances needs about {need} bytes, over the memory budget of {} bytes",
            shared.config.max_memory
        ));
    }
    // Bound resources: buffers read-locked; textures read-locked, or copied when a texture is also an
    // attachment of this pass (sampling one mip level while rendering another).
    let mut buffer_guards: Vec<(Buffer, parking_lot::RwLockReadGuard<'_, Vec<u8>>)> = Vec::new();
    let mut all_buffers: Vec<&Buffer> = Vec::new();
    for g in draw.bind_groups.iter().flatten() {
        for (_, b) in &g.0 .0.entries {
            if let Bound::Buffer { buffer, .. } = b {
                all_buffers.push(buffer);
            }
        }
    }
    all_buffers.extend(draw.vertex_buffers.iter().flatten().map(|(b, _, _)| b));
    all_buffers.extend(draw.index.iter().map(|(b, _, _, _)| b));
    for b in all_buffers {
        b.usable("draw")?;
        if !buffer_guards.iter().any(|(u, _)| Arc::ptr_eq(&u.0, &b.0)) {
            buffer_guards.push((b.clone(), b.0.data.read()));
        }
    }
    let bytes_of = |b: &Buffer| -> &[u8] {
        buffer_guards.iter().find(|(u, _)| Arc::ptr_eq(&u.0, &b.0)).map_or(&[][..], |(_, g)| g.as_slice())
    };
    let mut copies: Vec<(u64, TextureData)> = Vec::new();
    let mut texture_guards: Vec<(u64, RwLockReadGuard<'_, Option<TextureData>>)> = Vec::new();
    for g in draw.bind_groups.iter().flatten() {
        for (_, b) in &g.0 .0.entries {
            if let Bound::Texture(v) = b {
                let t = &v.0.texture;
                t.usable("draw")?;
                if let Some(k) = textures.iter().position(|u| Arc::ptr_eq(&u.0, &t.0)) {
                    if !copies.iter().any(|(id, _)| *id == t.0.id) {
                        copies.push((t.0.id, snapshot(guards[k], &t.0.desc)?));
                    }
                } else if !texture_guards.iter().any(|(id, _)| *id == t.0.id) {
                    texture_guards.push((t.0.id, read(&t.0.data)));
                }
            }
        }
    }
    let data_of = |id: u64| -> Option<&TextureData> {
        copies
            .iter()
            .find(|(i, _)| *i == id)
            .map(|(_, d)| d)
            .or_else(|| texture_guards.iter().find(|(i, _)| *i == id).and_then(|(_, g)| g.as_ref()))
    };
    let mut resources = DrawResources { buffers: Vec::new(), views: Vec::new(), samplers: Vec::new() };
    for (group, g) in draw.bind_groups.iter().enumerate() {
        let Some((g, offsets)) = g else { continue };
        let mut k = 0;
        for (binding, b) in &g.0.entries {
            let key = (group as u32, *binding);
            match b {
                Bound::Buffer { buffer, offset, size, dynamic } => {
                    let extra = if *dynamic {
                        k += 1;
                        u64::from(offsets.get(k - 1).copied().unwrap_or(0))
                    } else {
                        0
                    };
                    let start = (*offset + extra) as usize;
                    let bytes = bytes_of(buffer);
                    let end = (start + *size as usize).min(bytes.len());
                    resources.buffers.push((key, bytes.get(start..end).unwrap_or(&[])));
                }
                Bound::Texture(v) => {
                    if let (Some(data), Some(view)) = (data_of(v.0.texture.0.id), v.0.view.as_ref()) {
                        resources.views.push((key, BoundView { data, view: *view }));
                    }
                }
                Bound::Sampler(s) => resources.samplers.push((key, s.state)),
            }
        }
    }
    let vertex_buffers: Vec<&[u8]> = draw
        .vertex_buffers
        .iter()
        .map(|v| match v {
            Some((b, offset, size)) => {
                let bytes = bytes_of(b);
                bytes.get(*offset as usize..(*offset + *size) as usize).unwrap_or(&[])
            }
            None => &[],
        })
        .collect();
    let index = draw.index.as_ref().map(|(b, format, offset, size)| {
        let bytes = bytes_of(b);
        (bytes.get(*offset as usize..(*offset + *size) as usize).unwrap_or(&[]), *format)
    });
    let (vx, vy, vw, vh, min_depth, max_depth) = draw.viewport;
    let (sx, sy, sw, sh) = draw.scissor;
    // Pixels that may be covered: the viewport's, within the scissor rectangle.
    let x0 = (vx.floor() as u32).max(sx);
    let y0 = (vy.floor() as u32).max(sy);
    let x1 = ((vx + vw).ceil() as u32).min(sx + sw).min(pass.width);
    let y1 = ((vy + vh).ceil() as u32).min(sy + sh).min(pass.height);
    if x0 >= x1 || y0 >= y1 || vw <= 0.0 || vh <= 0.0 {
        return Ok(());
    }
    let viewport = if (vx, vy, vw, vh) == (0.0, 0.0, pass.width as f32, pass.height as f32) {
        Viewport { x0, y0, x1, y1, ..Viewport::full(pass.width, pass.height) }
    } else {
        Viewport { x: vx, y: vy, width: vw, height: vh, x0, y0, x1, y1 }
    };
    let inputs = DrawInputs {
        vertex_buffers,
        index,
        resources: &resources,
        viewport,
        depth_range: (min_depth, max_depth),
        blend_constant: draw.blend_constant,
    };
    let targets: Vec<Option<(Option<crate::pipeline::state::BlendState>, wgpu::ColorWrites)>> = p
        .targets
        .iter()
        .map(|t| t.as_ref().map(|t| (t.blend.as_ref().and_then(colour::blend_state), t.write_mask)))
        .collect();
    let pd = PipelineDraw {
        vertex: &p.vertex,
        fragment: p.fragment.as_ref(),
        linkage: &p.linkage,
        attributes: &p.attributes,
        buffers: &p.buffers,
        topology: p.desc_primitive.topology,
        primitive: colour::primitive_state(&p.desc_primitive),
        depth: p.depth.as_ref().map(|d| {
            (d.depth_compare.unwrap_or(wgpu::CompareFunction::Always), d.depth_write_enabled.unwrap_or(false))
        }),
        depth_bias: p.depth.as_ref().map(|d| d.bias).unwrap_or_default(),
        targets: &targets,
    };
    // The attachments' subresources, each borrowed from its texture's guard.
    let mut color_slots: Vec<Option<(usize, u32, u32, wgpu::TextureFormat)>> = Vec::new();
    for c in &pass.colors {
        color_slots.push(c.as_ref().and_then(|c| {
            let v = c.view.0.view.as_ref()?;
            let k = textures.iter().position(|u| Arc::ptr_eq(&u.0, &c.view.0.texture.0))?;
            Some((k, v.base_mip, c.layer, v.format))
        }));
    }
    let depth_slot = pass.depth.as_ref().and_then(|d| {
        let v = d.view.0.view.as_ref()?;
        let k = textures.iter().position(|u| Arc::ptr_eq(&u.0, &d.view.0.texture.0))?;
        Some((k, v.base_mip, v.base_layer, d.view.0.texture.0.desc.format))
    });
    let mut parts: Vec<Option<&mut [u8]>> = Vec::new();
    let mut depth_part: Option<DepthAttachment<'_>> = None;
    // Each guard lends its one subresource (attachments are distinct textures).
    let mut lenders: Vec<Option<&mut &mut TextureData>> = guards.iter_mut().map(Some).collect();
    for slot in &color_slots {
        parts.push(slot.and_then(|(k, mip, layer, _)| lenders[k].take().map(|g| g.subresource_mut(mip, layer))));
    }
    if let Some((k, mip, layer, format)) = depth_slot {
        if let Some(g) = lenders[k].take() {
            depth_part = Some(DepthAttachment { format, bytes: g.subresource_mut(mip, layer) });
        }
    }
    let mut colors: Vec<Option<ColorAttachment<'_>>> = parts
        .into_iter()
        .zip(&color_slots)
        .map(|(bytes, slot)| Some(ColorAttachment { format: slot.as_ref()?.3, bytes: bytes? }))
        .collect();
    let band = shared.config.tile_size.max(2);
    shared
        .config
        .install(|| {
            raster::draw(&pd, &inputs, &draw.call, &mut colors, depth_part.as_mut(), (pass.width, pass.height, band));
            Ok(())
        })
        .map_err(|e| e.to_string())
}

fn texture_ref(d: &Option<TextureData>) -> Result<&TextureData, String> {
    d.as_ref().ok_or_else(|| "the texture is invalid".to_string())
}

fn texture_mut(d: &mut Option<TextureData>) -> Result<&mut TextureData, String> {
    d.as_mut().ok_or_else(|| "the texture is invalid".to_string())
}

/// `clear_texture`: every subresource of `range` to zeros (wgpu's clear).
fn clear_range(
    data: &mut TextureData,
    desc: &wgpu::wgt::TextureDescriptor<Option<&'static str>, Vec<wgpu::TextureFormat>>,
    range: &wgpu::ImageSubresourceRange,
) {
    let mips = range.mip_level_count.unwrap_or(desc.mip_level_count.saturating_sub(range.base_mip_level));
    for mip in range.base_mip_level..(range.base_mip_level + mips).min(desc.mip_level_count) {
        let planes = match desc.dimension {
            wgpu::TextureDimension::D3 => (desc.size.depth_or_array_layers >> mip).max(1),
            _ => desc.size.depth_or_array_layers,
        };
        let (first, count) = match desc.dimension {
            wgpu::TextureDimension::D3 => (0, planes),
            _ => (
                range.base_array_layer,
                range.array_layer_count.unwrap_or(planes.saturating_sub(range.base_array_layer)),
            ),
        };
        for z in first..(first + count).min(planes) {
            data.subresource_mut(mip, z).fill(0);
        }
    }
}

/// A copy of a texture that a draw samples while rendering into it (another subresource): every
/// level copied through the storage's own copy.
fn snapshot(
    data: &TextureData,
    desc: &wgpu::wgt::TextureDescriptor<Option<&'static str>, Vec<wgpu::TextureFormat>>,
) -> Result<TextureData, String> {
    let borrowed = wgpu::TextureDescriptor {
        label: None,
        size: desc.size,
        mip_level_count: desc.mip_level_count,
        sample_count: desc.sample_count,
        dimension: desc.dimension,
        format: desc.format,
        usage: desc.usage,
        view_formats: &desc.view_formats,
    };
    let mut copy = TextureData::new(&borrowed)?;
    for mip in 0..desc.mip_level_count {
        let size = desc.size.mip_level_size(mip, desc.dimension);
        copy.copy_from(mip, wgpu::Origin3d::ZERO, data, mip, wgpu::Origin3d::ZERO, size)?;
    }
    Ok(copy)
}
