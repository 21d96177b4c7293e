//! Render passes being recorded (docs/DESIGN.md §13.3): the state draws are recorded under, each
//! draw checked against it (pipeline, bind groups, vertex and index ranges, attachments).

use std::ops::Range;
use std::sync::{Arc, Mutex};

use wgpu::custom::*;

use crate::backend::buffer::Buffer;
use crate::backend::draw::DrawCall;
use crate::backend::error::lock;
use crate::backend::record::*;
use crate::backend::resource::*;
#[derive(Debug)]
pub(crate) struct PassState {
    pipeline: Option<RenderPipeline>,
    bind_groups: Vec<Option<(BindGroup, Vec<u32>)>>,
    vertex_buffers: Vec<Option<(Buffer, u64, u64)>>,
    index: Option<(Buffer, wgpu::IndexFormat, u64, u64)>,
    viewport: (f32, f32, f32, f32, f32, f32),
    scissor: (u32, u32, u32, u32),
    blend_constant: [f32; 4],
}

impl PassState {
    pub(crate) fn new(width: u32, height: u32) -> Self {
        PassState {
            pipeline: None,
            bind_groups: vec![None; 8],
            vertex_buffers: vec![None; 16],
            index: None,
            viewport: (0.0, 0.0, width as f32, height as f32, 0.0, 1.0),
            scissor: (0, 0, width, height),
            blend_constant: [0.0; 4],
        }
    }
}

#[derive(Debug)]
pub(crate) struct RenderPass {
    pub rec: Arc<Mutex<Recording>>,
    pub pass: Option<PassRecord>,
    pub state: Option<PassState>,
    pub error: Option<String>,
}

impl RenderPass {
    fn fail(&mut self, e: String) {
        if self.error.is_none() {
            self.error = Some(e);
        }
    }

    /// Checks a draw against the pass's state (pipeline, bind groups matching its layout, vertex and
    /// index buffers, the draw's ranges within them) and records it.
    fn draw_call(&mut self, call: DrawCall) {
        let (Some(pass), Some(state)) = (self.pass.as_mut(), self.state.as_ref()) else { return };
        let result = (|| -> Result<DrawRecord, String> {
            let pipeline = state.pipeline.clone().ok_or("no pipeline is set")?;
            let p = pipeline.inner.as_ref().ok_or("the pipeline is invalid")?;
            for (g, layout) in p.layout.iter().enumerate() {
                if layout.0.entries.is_empty() {
                    continue;
                }
                let Some(Some((group, _))) = state.bind_groups.get(g) else {
                    return Err(format!("bind group {g} is not set"));
                };
                if !group.0.layout.compatible(layout) {
                    return Err(format!("bind group {g} does not match the pipeline's layout"));
                }
            }
            // Attachments must match the pipeline's targets (formats) and depth format.
            for (i, c) in pass.colors.iter().enumerate() {
                let target = p.targets.get(i).and_then(|t| t.as_ref()).map(|t| t.format);
                let have = c.as_ref().and_then(|c| c.view.0.view.as_ref().map(|v| v.format));
                if target.is_some() && target != have {
                    return Err(format!("colour attachment {i} is {have:?} but the pipeline's target is {target:?}"));
                }
            }
            if p.targets.len() > pass.colors.len() && p.targets[pass.colors.len()..].iter().any(Option::is_some) {
                return Err("the pipeline has more colour targets than the pass has attachments".into());
            }
            let pass_depth = pass.depth.as_ref().map(|d| d.view.0.texture.0.desc.format);
            if p.depth.as_ref().map(|d| d.format) != pass_depth {
                return Err(format!(
                    "the pass's depth attachment {pass_depth:?} does not match the pipeline's {:?}",
                    p.depth.as_ref().map(|d| d.format)
                ));
            }
            if let (Some(d), Some(pd)) = (&pass.depth, &p.depth) {
                if d.read_only && pd.depth_write_enabled.unwrap_or(false) {
                    return Err("the pipeline writes depth but the pass's depth attachment is read-only".into());
                }
            }
            // Vertex and instance ranges within the bound vertex buffers.
            let (vertices, instances) = match &call {
                DrawCall::Vertices { vertices, instances } => (Some(vertices.clone()), instances.clone()),
                DrawCall::Indexed { indices, instances, .. } => {
                    let (_, format, offset, size) = state.index.as_ref().ok_or("no index buffer is set")?;
                    let stride = match format {
                        wgpu::IndexFormat::Uint16 => 2,
                        wgpu::IndexFormat::Uint32 => 4,
                    };
                    if u64::from(indices.end) * stride > *size {
                        return Err(format!(
                            "indices {indices:?} run past the index buffer ({size} bytes at {offset})"
                        ));
                    }
                    if let Some(f) = p.desc_primitive.strip_index_format {
                        if f != *format {
                            return Err(format!(
                                "the index format {format:?} differs from the pipeline's strip_index_format {f:?}"
                            ));
                        }
                    }
                    (None, instances.clone())
                }
            };
            for (slot, layout) in p.buffers.iter().enumerate() {
                let used = p.attributes.iter().filter(|a| a.buffer == slot).map(|a| a.offset + a.format.size()).max();
                let Some(last_end) = used else { continue };
                let Some(Some((_, _, size))) = state.vertex_buffers.get(slot) else {
                    return Err(format!("vertex buffer {slot} is not set"));
                };
                let count = match layout.step {
                    wgpu::VertexStepMode::Vertex => vertices.as_ref().map(|v| v.end),
                    wgpu::VertexStepMode::Instance => Some(instances.end),
                };
                if let Some(n) = count {
                    if n > 0 && (u64::from(n) - 1) * layout.stride + last_end > *size {
                        return Err(format!(
                            "vertex buffer {slot}: {n} elements of stride {} run past its {size} bytes",
                            layout.stride
                        ));
                    }
                }
            }
            Ok(DrawRecord {
                pipeline: pipeline.clone(),
                bind_groups: state.bind_groups.clone(),
                vertex_buffers: state.vertex_buffers.clone(),
                index: state.index.clone(),
                viewport: state.viewport,
                scissor: state.scissor,
                blend_constant: state.blend_constant,
                call,
            })
        })();
        match result {
            Ok(d) => pass.draws.push(d),
            Err(e) => self.fail(format!("RenderPass::draw: {e}")),
        }
    }
}

impl Drop for RenderPass {
    fn drop(&mut self) {
        let mut rec = lock(&self.rec);
        if let Some(e) = self.error.take() {
            rec.fail(e);
        } else if let Some(pass) = self.pass.take() {
            rec.commands.push(Command::RenderPass(Box::new(pass)));
        }
    }
}

impl RenderPassInterface for RenderPass {
    fn set_pipeline(&mut self, pipeline: &DispatchRenderPipeline) {
        match pipeline.as_custom::<RenderPipeline>() {
            Some(p) => {
                if let Some(s) = self.state.as_mut() {
                    s.pipeline = Some(p.clone());
                }
            }
            None => self.fail("RenderPass::set_pipeline: not a skyrast pipeline".into()),
        }
    }

    fn set_bind_group(&mut self, index: u32, bind_group: Option<&DispatchBindGroup>, offsets: &[wgpu::DynamicOffset]) {
        let Some(state) = self.state.as_mut() else { return };
        let result = (|| -> Result<Option<(BindGroup, Vec<u32>)>, String> {
            if index as usize >= state.bind_groups.len() {
                return Err(format!("index {index} exceeds max_bind_groups"));
            }
            let Some(g) = bind_group else { return Ok(None) };
            let g = g.as_custom::<BindGroup>().cloned().ok_or("not a skyrast bind group")?;
            if g.0.invalid {
                return Err("the bind group is invalid".into());
            }
            if offsets.len() != g.dynamic_count() {
                return Err(format!("{} dynamic offsets for {} dynamic bindings", offsets.len(), g.dynamic_count()));
            }
            let mut k = 0;
            for (binding, b) in &g.0.entries {
                if let Bound::Buffer { buffer, offset, size, dynamic: true } = b {
                    let o = u64::from(offsets[k]);
                    k += 1;
                    if o % 256 != 0 {
                        return Err(format!("dynamic offset {o} for binding {binding} is not a multiple of 256"));
                    }
                    if offset + o + size > buffer.0.size {
                        return Err(format!("dynamic offset {o} for binding {binding} runs past the buffer"));
                    }
                }
            }
            Ok(Some((g, offsets.to_vec())))
        })();
        match result {
            Ok(g) => state.bind_groups[index as usize] = g,
            Err(e) => self.fail(format!("RenderPass::set_bind_group: {e}")),
        }
    }

    fn set_index_buffer(
        &mut self,
        b: &DispatchBuffer,
        index_format: wgpu::IndexFormat,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let Some(state) = self.state.as_mut() else { return };
        let result = (|| -> Result<(Buffer, wgpu::IndexFormat, u64, u64), String> {
            let b = buffer(b)?;
            needs(&b, wgpu::BufferUsages::INDEX, "set_index_buffer")?;
            let size = size.map_or(b.0.size.saturating_sub(offset), |s| s.get());
            if offset.checked_add(size).is_none_or(|e| e > b.0.size) {
                return Err("the range is outside the buffer".into());
            }
            let align = match index_format {
                wgpu::IndexFormat::Uint16 => 2,
                wgpu::IndexFormat::Uint32 => 4,
            };
            if !offset.is_multiple_of(align) {
                return Err(format!("offset {offset} is not a multiple of the index size"));
            }
            Ok((b, index_format, offset, size))
        })();
        match result {
            Ok(i) => state.index = Some(i),
            Err(e) => self.fail(format!("RenderPass::set_index_buffer: {e}")),
        }
    }

    fn set_vertex_buffer(
        &mut self,
        slot: u32,
        b: Option<&DispatchBuffer>,
        offset: u64,
        size: Option<wgpu::BufferSize>,
    ) {
        let Some(state) = self.state.as_mut() else { return };
        let result = (|| -> Result<Option<(Buffer, u64, u64)>, String> {
            if slot as usize >= state.vertex_buffers.len() {
                return Err(format!("slot {slot} exceeds max_vertex_buffers"));
            }
            let Some(b) = b else { return Ok(None) };
            let b = buffer(b)?;
            needs(&b, wgpu::BufferUsages::VERTEX, "set_vertex_buffer")?;
            let size = size.map_or(b.0.size.saturating_sub(offset), |s| s.get());
            if !offset.is_multiple_of(4) || offset.checked_add(size).is_none_or(|e| e > b.0.size) {
                return Err("the range is misaligned or outside the buffer".into());
            }
            Ok(Some((b, offset, size)))
        })();
        match result {
            Ok(v) => state.vertex_buffers[slot as usize] = v,
            Err(e) => self.fail(format!("RenderPass::set_vertex_buffer: {e}")),
        }
    }

    fn set_immediates(&mut self, _offset: u32, _data: &[u8]) {
        self.fail("RenderPass::set_immediates: immediates are not supported by the skyrast adapter".into());
    }

    fn set_blend_constant(&mut self, color: wgpu::Color) {
        if let Some(s) = self.state.as_mut() {
            s.blend_constant = [color.r as f32, color.g as f32, color.b as f32, color.a as f32];
        }
    }

    fn set_scissor_rect(&mut self, x: u32, y: u32, width: u32, height: u32) {
        let (Some(state), Some(pass)) = (self.state.as_mut(), self.pass.as_ref()) else { return };
        if x.checked_add(width).is_none_or(|e| e > pass.width) || y.checked_add(height).is_none_or(|e| e > pass.height)
        {
            self.fail(format!(
                "RenderPass::set_scissor_rect: {x},{y} {width}x{height} is outside the {}x{} attachments",
                pass.width, pass.height
            ));
            return;
        }
        state.scissor = (x, y, width, height);
    }

    fn set_viewport(&mut self, x: f32, y: f32, width: f32, height: f32, min_depth: f32, max_depth: f32) {
        let (Some(state), Some(pass)) = (self.state.as_mut(), self.pass.as_ref()) else { return };
        let ok = x >= 0.0
            && y >= 0.0
            && width >= 0.0
            && height >= 0.0
            && x + width <= pass.width as f32
            && y + height <= pass.height as f32
            && (0.0..=1.0).contains(&min_depth)
            && (0.0..=1.0).contains(&max_depth)
            && min_depth <= max_depth;
        if !ok {
            self.fail(format!("RenderPass::set_viewport: ({x}, {y}, {width}, {height}, {min_depth}, {max_depth}) is outside the attachments or the depth range"));
            return;
        }
        state.viewport = (x, y, width, height, min_depth, max_depth);
    }

    fn set_stencil_reference(&mut self, _reference: u32) {}

    fn draw(&mut self, vertices: Range<u32>, instances: Range<u32>) {
        self.draw_call(DrawCall::Vertices { vertices, instances });
    }

    fn draw_indexed(&mut self, indices: Range<u32>, base_vertex: i32, instances: Range<u32>) {
        self.draw_call(DrawCall::Indexed { indices, base_vertex, instances });
    }

    fn draw_mesh_tasks(&mut self, _x: u32, _y: u32, _z: u32) {
        self.fail("RenderPass::draw_mesh_tasks: mesh shading is not supported by the skyrast adapter".into());
    }
    fn draw_indirect(&mut self, _: &DispatchBuffer, _: u64) {
        self.fail("RenderPass::draw_indirect: indirect draws are not supported by the skyrast adapter".into());
    }
    fn draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64) {
        self.fail("RenderPass::draw_indexed_indirect: indirect draws are not supported by the skyrast adapter".into());
    }
    fn draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64) {
        self.fail("RenderPass::draw_mesh_tasks_indirect: mesh shading is not supported by the skyrast adapter".into());
    }
    fn multi_draw_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail("RenderPass::multi_draw_indirect: indirect draws are not supported by the skyrast adapter".into());
    }
    fn multi_draw_indexed_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail(
            "RenderPass::multi_draw_indexed_indirect: indirect draws are not supported by the skyrast adapter".into(),
        );
    }
    fn multi_draw_indirect_count(&mut self, _: &DispatchBuffer, _: u64, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail(
            "RenderPass::multi_draw_indirect_count: indirect draws are not supported by the skyrast adapter".into(),
        );
    }
    fn multi_draw_mesh_tasks_indirect(&mut self, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail(
            "RenderPass::multi_draw_mesh_tasks_indirect: mesh shading is not supported by the skyrast adapter".into(),
        );
    }
    fn multi_draw_indexed_indirect_count(&mut self, _: &DispatchBuffer, _: u64, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail(
            "RenderPass::multi_draw_indexed_indirect_count: indirect draws are not supported by the skyrast adapter"
                .into(),
        );
    }
    fn multi_draw_mesh_tasks_indirect_count(&mut self, _: &DispatchBuffer, _: u64, _: &DispatchBuffer, _: u64, _: u32) {
        self.fail(
            "RenderPass::multi_draw_mesh_tasks_indirect_count: mesh shading is not supported by the skyrast adapter"
                .into(),
        );
    }
    fn insert_debug_marker(&mut self, _label: &str) {}
    fn push_debug_group(&mut self, _group_label: &str) {}
    fn pop_debug_group(&mut self) {}
    fn write_timestamp(&mut self, _: &DispatchQuerySet, _: u32) {
        self.fail("RenderPass::write_timestamp: queries are not supported by the skyrast adapter".into());
    }
    fn begin_occlusion_query(&mut self, _: u32) {
        self.fail("RenderPass::begin_occlusion_query: queries are not supported by the skyrast adapter".into());
    }
    fn end_occlusion_query(&mut self) {}
    fn begin_pipeline_statistics_query(&mut self, _: &DispatchQuerySet, _: u32) {
        self.fail(
            "RenderPass::begin_pipeline_statistics_query: queries are not supported by the skyrast adapter".into(),
        );
    }
    fn end_pipeline_statistics_query(&mut self) {}
    fn execute_bundles(&mut self, _render_bundles: &mut dyn Iterator<Item = &DispatchRenderBundle>) {
        self.fail("RenderPass::execute_bundles: render bundles are not supported by the skyrast adapter".into());
    }
}

/// The compute pass of an encoder that recorded the "compute is not supported" error.
#[derive(Debug)]
pub(crate) struct ComputePass;

impl Drop for ComputePass {
    fn drop(&mut self) {}
}

impl ComputePassInterface for ComputePass {
    fn set_pipeline(&mut self, _: &DispatchComputePipeline) {}
    fn set_bind_group(&mut self, _: u32, _: Option<&DispatchBindGroup>, _: &[wgpu::DynamicOffset]) {}
    fn set_immediates(&mut self, _: u32, _: &[u8]) {}
    fn insert_debug_marker(&mut self, _: &str) {}
    fn push_debug_group(&mut self, _: &str) {}
    fn pop_debug_group(&mut self) {}
    fn write_timestamp(&mut self, _: &DispatchQuerySet, _: u32) {}
    fn begin_pipeline_statistics_query(&mut self, _: &DispatchQuerySet, _: u32) {}
    fn end_pipeline_statistics_query(&mut self) {}
    fn dispatch_workgroups(&mut self, _: u32, _: u32, _: u32) {}
    fn dispatch_workgroups_indirect(&mut self, _: &DispatchBuffer, _: u64) {}
    fn transition_resources<'a>(
        &mut self,
        _: &mut dyn Iterator<Item = wgpu::wgt::BufferTransition<&'a DispatchBuffer>>,
        _: &mut dyn Iterator<Item = wgpu::wgt::TextureTransition<&'a DispatchTextureView>>,
    ) {
    }
}

impl ComputePipelineInterface for ComputePass {
    fn get_bind_group_layout(&self, index: u32) -> DispatchBindGroupLayout {
        Unsupported.get_bind_group_layout(index)
    }
}
