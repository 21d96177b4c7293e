//! Render pipelines (docs/DESIGN.md §13.4): both stages' programs, the layout given or derived,
//! vertex attributes against the shader's inputs, the stages' linkage and the targets.

use std::sync::Arc;

use crate::backend::binding::{entry_serves, used_bindings};
use crate::backend::draw::{AttributeFetch, BufferLayout, FragmentSource, Linkage};
use crate::backend::resource::*;
use crate::backend::shader::{Interpolation, IoBinding, Program, ScalarKind};
fn program_for(
    module: &wgpu::ShaderModule,
    stage: naga::ShaderStage,
    entry: Option<&str>,
    constants: &[(&str, f64)],
) -> Result<Program, String> {
    let m = module.as_custom::<ShaderModule>().ok_or("not a skyrast shader module")?;
    let module = match &*m.0 {
        Ok(m) => m.clone(),
        Err(_) => return Err("the shader module is invalid (see its compilation error)".into()),
    };
    let constants: Vec<(String, f64)> = constants.iter().map(|(k, v)| ((*k).to_string(), *v)).collect();
    Program::new(module, stage, entry, &constants)
}

pub(crate) fn make_render_pipeline(
    desc: &wgpu::RenderPipelineDescriptor<'_>,
    shared: &DeviceShared,
) -> Result<RenderPipelineInner, String> {
    if desc.multisample.count != 1 {
        return Err(format!(
            "multisampling ({} samples) is not supported by the skyrast adapter",
            desc.multisample.count
        ));
    }
    if desc.multiview_mask.is_some() {
        return Err("multiview is not supported by the skyrast adapter".into());
    }
    let prim = &desc.primitive;
    match prim.topology {
        wgpu::PrimitiveTopology::TriangleList | wgpu::PrimitiveTopology::TriangleStrip => {}
        t => return Err(format!("primitive topology {t:?} is not supported by the skyrast adapter (triangles only)")),
    }
    if prim.strip_index_format.is_some() && prim.topology != wgpu::PrimitiveTopology::TriangleStrip {
        return Err("strip_index_format is only for strip topologies".into());
    }
    if prim.polygon_mode != wgpu::PolygonMode::Fill || prim.conservative {
        return Err(
            "only PolygonMode::Fill without conservative rasterization is supported by the skyrast adapter".into()
        );
    }
    if prim.unclipped_depth && !shared.features.contains(wgpu::Features::DEPTH_CLIP_CONTROL) {
        return Err("unclipped_depth needs Features::DEPTH_CLIP_CONTROL".into());
    }
    let vertex = program_for(
        desc.vertex.module,
        naga::ShaderStage::Vertex,
        desc.vertex.entry_point,
        desc.vertex.compilation_options.constants,
    )
    .map_err(|e| format!("vertex stage: {e}"))?;
    let fragment = match &desc.fragment {
        Some(f) => Some(
            program_for(f.module, naga::ShaderStage::Fragment, f.entry_point, f.compilation_options.constants)
                .map_err(|e| format!("fragment stage: {e}"))?,
        ),
        None => None,
    };

    // The layout: the one given, checked against what the stages use, or derived from them.
    let mut used = used_bindings(&vertex);
    let vertex_count = used.len();
    if let Some(f) = &fragment {
        used.extend(used_bindings(f));
    }
    // wgpu-core's limits on the shader's own numbers, before a layout is derived from them.
    for &(group, binding, _) in &used {
        if group >= shared.limits.max_bind_groups {
            return Err(format!("@group({group}) is not below max_bind_groups ({})", shared.limits.max_bind_groups));
        }
        if binding >= shared.limits.max_bindings_per_bind_group {
            return Err(format!(
                "@binding({binding}) is not below max_bindings_per_bind_group ({})",
                shared.limits.max_bindings_per_bind_group
            ));
        }
    }
    let layout: Vec<BindGroupLayout> = match desc.layout {
        Some(l) => {
            let l = l.as_custom::<PipelineLayout>().ok_or("not a skyrast pipeline layout")?;
            if l.0.invalid {
                return Err("the pipeline layout is invalid".into());
            }
            for (k, &(group, binding, ty)) in used.iter().enumerate() {
                let stage = if k < vertex_count { wgpu::ShaderStages::VERTEX } else { wgpu::ShaderStages::FRAGMENT };
                let entry =
                    l.0.groups.get(group as usize).and_then(|g| g.0.entries.iter().find(|e| e.binding == binding));
                let Some(entry) = entry else {
                    return Err(format!(
                        "the shader uses @group({group}) @binding({binding}), which the layout does not have"
                    ));
                };
                if !entry.visibility.contains(stage) {
                    return Err(format!("@group({group}) @binding({binding}) is not visible to the {stage:?} stage"));
                }
                if let Some(ty) = ty {
                    if !entry_serves(&entry.ty, &ty) {
                        return Err(format!(
                            "@group({group}) @binding({binding}): the shader's {ty:?} does not match the layout's {:?}",
                            entry.ty
                        ));
                    }
                }
            }
            l.0.groups.clone()
        }
        None => {
            let groups = used.iter().map(|u| u.0 + 1).max().unwrap_or(0);
            (0..groups)
                .map(|g| {
                    let mut entries: Vec<wgpu::BindGroupLayoutEntry> = Vec::new();
                    for (k, &(group, binding, ty)) in used.iter().enumerate() {
                        let stage =
                            if k < vertex_count { wgpu::ShaderStages::VERTEX } else { wgpu::ShaderStages::FRAGMENT };
                        if group != g {
                            continue;
                        }
                        match entries.iter_mut().find(|e| e.binding == binding) {
                            Some(e) => e.visibility |= stage,
                            None => {
                                if let Some(ty) = ty {
                                    entries.push(wgpu::BindGroupLayoutEntry {
                                        binding,
                                        visibility: stage,
                                        ty,
                                        count: None,
                                    });
                                }
                            }
                        }
                    }
                    entries.sort_by_key(|e| e.binding);
                    BindGroupLayout(Arc::new(BindGroupLayoutInner { entries, invalid: false }))
                })
                .collect()
        }
    };

    // Vertex buffers and the attributes the vertex stage reads.
    let mut buffers = Vec::new();
    let mut attributes = Vec::new();
    for (b, layout) in desc.vertex.buffers.iter().enumerate() {
        let Some(layout) = layout else {
            buffers.push(BufferLayout { stride: 0, step: wgpu::VertexStepMode::Vertex });
            continue;
        };
        if layout.array_stride % wgpu::VERTEX_ALIGNMENT != 0
            || layout.array_stride > u64::from(shared.limits.max_vertex_buffer_array_stride)
        {
            return Err(format!(
                "vertex buffer {b}: stride {} must be a multiple of 4 within the limit",
                layout.array_stride
            ));
        }
        buffers.push(BufferLayout { stride: layout.array_stride, step: layout.step_mode });
        for a in layout.attributes {
            if matches!(
                a.format,
                wgpu::VertexFormat::Float64
                    | wgpu::VertexFormat::Float64x2
                    | wgpu::VertexFormat::Float64x3
                    | wgpu::VertexFormat::Float64x4
            ) {
                return Err(format!(
                    "vertex attribute {}: f64 formats need SHADER_F64, which the adapter does not have",
                    a.shader_location
                ));
            }
            let end = a.offset + a.format.size();
            if layout.array_stride != 0 && end > layout.array_stride {
                return Err(format!(
                    "vertex attribute {}: offset {} + size {} exceeds the stride {}",
                    a.shader_location,
                    a.offset,
                    a.format.size(),
                    layout.array_stride
                ));
            }
            let Some(slot) = vertex.inputs.iter().position(
                |s| matches!(s.binding, IoBinding::Location { location, .. } if location == a.shader_location),
            ) else {
                continue;
            };
            let want = vertex.inputs[slot].kind;
            let have = crate::backend::vertex::kind(a.format);
            if want != have {
                return Err(format!(
                    "vertex attribute {}: format {:?} gives {have:?} but the shader reads {want:?}",
                    a.shader_location, a.format
                ));
            }
            attributes.push(AttributeFetch { slot, buffer: b, offset: a.offset, format: a.format });
        }
    }
    for (slot, io) in vertex.inputs.iter().enumerate() {
        if let IoBinding::Location { location, .. } = io.binding {
            if !attributes.iter().any(|a| a.slot == slot) {
                return Err(format!("the vertex shader reads @location({location}), which no vertex buffer provides"));
            }
        }
    }

    // Linkage: every fragment input at a location comes from a vertex output of the same type and
    // interpolation; the varyings are laid out in fragment input order.
    let position = vertex
        .outputs
        .iter()
        .position(|s| matches!(s.binding, IoBinding::BuiltIn(naga::BuiltIn::Position { .. })))
        .ok_or("the vertex stage does not write @builtin(position)")?;
    let mut linkage = Linkage { position, ..Default::default() };
    if let Some(f) = &fragment {
        for io in &f.inputs {
            let source = match io.binding {
                IoBinding::Location { location, .. } => {
                    let Some(out) = vertex
                        .outputs
                        .iter()
                        .position(|s| matches!(s.binding, IoBinding::Location { location: l, .. } if l == location))
                    else {
                        return Err(format!(
                            "the fragment stage reads @location({location}), which the vertex stage does not write"
                        ));
                    };
                    let o = &vertex.outputs[out];
                    if o.kind != io.kind || o.components != io.components {
                        return Err(format!("@location({location}): the vertex stage writes {:?}x{} but the fragment stage reads {:?}x{}", o.kind, o.components, io.kind, io.components));
                    }
                    let interpolation = io.interpolation.unwrap_or(if io.kind == ScalarKind::F32 {
                        Interpolation::Perspective
                    } else {
                        Interpolation::Flat
                    });
                    if o.interpolation.is_some() && o.interpolation != Some(interpolation) {
                        return Err(format!(
                            "@location({location}): the stages' interpolation differs ({:?} and {interpolation:?})",
                            o.interpolation
                        ));
                    }
                    match interpolation {
                        Interpolation::Flat => {
                            let first = linkage.flats;
                            linkage.flats += io.components as usize;
                            linkage.vertex_to_varying.push((out, true, first));
                            FragmentSource::Flat { first }
                        }
                        i => {
                            let first = linkage.varyings;
                            linkage.varyings += io.components as usize;
                            linkage.vertex_to_varying.push((out, false, first));
                            FragmentSource::Varying { first, perspective: i == Interpolation::Perspective }
                        }
                    }
                }
                IoBinding::BuiltIn(naga::BuiltIn::Position { .. }) => FragmentSource::Position,
                IoBinding::BuiltIn(naga::BuiltIn::FrontFacing) => FragmentSource::FrontFacing,
                IoBinding::BuiltIn(naga::BuiltIn::SampleIndex) => FragmentSource::SampleIndex,
                IoBinding::BuiltIn(naga::BuiltIn::SampleMask) => FragmentSource::SampleMask,
                IoBinding::BuiltIn(b) => {
                    return Err(format!("fragment input @builtin({b:?}) is not supported by the skyrast adapter"))
                }
            };
            linkage.fragment_inputs.push(source);
        }
        let targets = f_targets(desc);
        for (slot, io) in f.outputs.iter().enumerate() {
            match io.binding {
                IoBinding::Location { location, blend_src } => {
                    if blend_src.is_some() {
                        return Err("dual-source blending is not supported by the skyrast adapter".into());
                    }
                    if let Some(Some(t)) = targets.get(location as usize) {
                        let want = crate::backend::formats::output_kind(t.format);
                        if want != io.kind {
                            return Err(format!(
                                "@location({location}): the shader writes {:?} but target format {:?} needs {want:?}",
                                io.kind, t.format
                            ));
                        }
                    }
                    linkage.color_outputs.push((slot, location));
                }
                IoBinding::BuiltIn(naga::BuiltIn::FragDepth) => linkage.depth_output = Some(slot),
                IoBinding::BuiltIn(naga::BuiltIn::SampleMask) => {}
                IoBinding::BuiltIn(b) => return Err(format!("fragment output @builtin({b:?}) is not supported")),
            }
        }
    }
    let targets = f_targets(desc);
    if targets.len() > shared.limits.max_color_attachments as usize {
        return Err(format!("{} colour targets exceed max_color_attachments", targets.len()));
    }
    for (i, t) in targets.iter().enumerate() {
        let Some(t) = t else { continue };
        let features = crate::backend::formats::format_features(t.format);
        if !features.allowed_usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
            || t.format.is_depth_stencil_format()
        {
            return Err(format!("colour target {i}: format {:?} is not renderable", t.format));
        }
        if let Some(b) = &t.blend {
            if !features.flags.contains(wgpu::TextureFormatFeatureFlags::BLENDABLE) {
                return Err(format!("colour target {i}: format {:?} is not blendable", t.format));
            }
            if crate::backend::colour::blend_state(b).is_none() {
                return Err(format!(
                    "colour target {i}: dual-source blend factors are not supported by the skyrast adapter"
                ));
            }
        }
    }
    if let Some(ds) = &desc.depth_stencil {
        if !matches!(
            ds.format,
            wgpu::TextureFormat::Depth16Unorm | wgpu::TextureFormat::Depth24Plus | wgpu::TextureFormat::Depth32Float
        ) {
            return Err(format!(
                "depth format {:?} is not supported by the skyrast adapter (depth16unorm, depth24plus, depth32float)",
                ds.format
            ));
        }
        if ds.stencil.is_enabled() {
            return Err("stencil testing is not supported by the skyrast adapter".into());
        }
    }
    Ok(RenderPipelineInner {
        layout,
        vertex,
        fragment,
        linkage,
        attributes,
        buffers,
        desc_primitive: *prim,
        depth: desc.depth_stencil.clone(),
        targets,
    })
}

fn f_targets(desc: &wgpu::RenderPipelineDescriptor<'_>) -> Vec<Option<wgpu::ColorTargetState>> {
    desc.fragment.as_ref().map(|f| f.targets.to_vec()).unwrap_or_default()
}
