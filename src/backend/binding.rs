//! Bind group layouts and bind groups checked as wgpu-core checks them, and the bindings a shader
//! uses (for automatic layouts and the pipeline layout check).

use crate::backend::buffer::Buffer;
use crate::backend::resource::*;
use crate::backend::shader::Program;
pub(crate) fn check_layout_entries(entries: &[wgpu::BindGroupLayoutEntry]) -> Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    for e in entries {
        if !seen.insert(e.binding) {
            return Err(format!("binding {} appears twice", e.binding));
        }
        if e.count.is_some() {
            return Err(format!("binding {}: binding arrays are not supported by the skyrast adapter", e.binding));
        }
        match e.ty {
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, .. } => {}
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, .. } => {}
            wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: false }, .. } => {
                return Err(format!(
                    "binding {}: writable storage buffers are not supported by the skyrast adapter",
                    e.binding
                ));
            }
            wgpu::BindingType::Sampler(_) => {}
            wgpu::BindingType::Texture { multisampled: false, .. } => {}
            wgpu::BindingType::Texture { multisampled: true, .. } => {
                return Err(format!(
                    "binding {}: multisampled textures are not supported by the skyrast adapter",
                    e.binding
                ));
            }
            ref other => {
                return Err(format!("binding {}: {other:?} is not supported by the skyrast adapter", e.binding));
            }
        }
    }
    Ok(())
}

/// Checks a bind group against its layout (every entry once, of the right kind, usage, range and
/// alignment) and resolves its resources.
pub(crate) fn make_bind_group(
    layout: &BindGroupLayout,
    entries: &[wgpu::BindGroupEntry<'_>],
    limits: &wgpu::Limits,
    features: wgpu::Features,
) -> Result<Vec<(u32, Bound)>, String> {
    if layout.0.invalid {
        return Err("the layout is invalid".into());
    }
    if entries.len() != layout.0.entries.len() {
        return Err(format!("{} entries for a layout of {}", entries.len(), layout.0.entries.len()));
    }
    let mut out = Vec::new();
    for e in entries {
        let Some(le) = layout.0.entries.iter().find(|l| l.binding == e.binding) else {
            return Err(format!("binding {} is not in the layout", e.binding));
        };
        let bound = match (&e.resource, le.ty) {
            (
                wgpu::BindingResource::Buffer(b),
                wgpu::BindingType::Buffer { ty, has_dynamic_offset, min_binding_size },
            ) => {
                let buffer = b.buffer.as_custom::<Buffer>().cloned().ok_or("not a skyrast buffer")?;
                if buffer.0.invalid {
                    return Err(format!("binding {}: the buffer is invalid", e.binding));
                }
                let (usage, align, max) = match ty {
                    wgpu::BufferBindingType::Uniform => (
                        wgpu::BufferUsages::UNIFORM,
                        limits.min_uniform_buffer_offset_alignment,
                        limits.max_uniform_buffer_binding_size,
                    ),
                    _ => (
                        wgpu::BufferUsages::STORAGE,
                        limits.min_storage_buffer_offset_alignment,
                        limits.max_storage_buffer_binding_size,
                    ),
                };
                if !buffer.0.usage.contains(usage) {
                    return Err(format!(
                        "binding {}: the buffer lacks usage {usage:?} ({:?})",
                        e.binding, buffer.0.usage
                    ));
                }
                if b.offset % u64::from(align) != 0 {
                    return Err(format!("binding {}: offset {} is not a multiple of {align}", e.binding, b.offset));
                }
                let size = match b.size {
                    Some(s) => s.get(),
                    None => buffer
                        .0
                        .size
                        .checked_sub(b.offset)
                        .ok_or_else(|| format!("binding {}: offset past the end", e.binding))?,
                };
                if b.offset.checked_add(size).is_none_or(|end| end > buffer.0.size) {
                    return Err(format!(
                        "binding {}: range {}+{size} is outside the buffer's {} bytes",
                        e.binding, b.offset, buffer.0.size
                    ));
                }
                if size > max {
                    return Err(format!("binding {}: size {size} exceeds the binding size limit {max}", e.binding));
                }
                if let Some(min) = min_binding_size {
                    if size < min.get() {
                        return Err(format!(
                            "binding {}: size {size} is below min_binding_size {}",
                            e.binding,
                            min.get()
                        ));
                    }
                }
                Bound::Buffer { buffer, offset: b.offset, size, dynamic: has_dynamic_offset }
            }
            (wgpu::BindingResource::Sampler(s), wgpu::BindingType::Sampler(kind)) => {
                let s = s.as_custom::<Sampler>().cloned().ok_or("not a skyrast sampler")?;
                let ok = match kind {
                    wgpu::SamplerBindingType::Filtering => !s.comparison,
                    wgpu::SamplerBindingType::NonFiltering => !s.comparison && !s.filtering,
                    wgpu::SamplerBindingType::Comparison => s.comparison,
                };
                if !ok || s.invalid {
                    return Err(format!("binding {}: the sampler does not match the layout's {kind:?}", e.binding));
                }
                Bound::Sampler(s)
            }
            (wgpu::BindingResource::TextureView(v), wgpu::BindingType::Texture { sample_type, view_dimension, .. }) => {
                let v = v.as_custom::<TextureView>().cloned().ok_or("not a skyrast texture view")?;
                let Some(view) = &v.0.view else {
                    return Err(format!("binding {}: the view is invalid", e.binding));
                };
                if !v.0.texture.0.desc.usage.contains(wgpu::TextureUsages::TEXTURE_BINDING) {
                    return Err(format!("binding {}: the texture lacks usage TEXTURE_BINDING", e.binding));
                }
                if wgpu_dimension(view.dimension) != view_dimension {
                    return Err(format!(
                        "binding {}: a {:?} view where the layout has {view_dimension:?}",
                        e.binding,
                        wgpu_dimension(view.dimension)
                    ));
                }
                if !crate::backend::formats::sample_type_compatible(view.format, sample_type, features) {
                    return Err(format!(
                        "binding {}: format {:?} cannot be bound as {sample_type:?}",
                        e.binding, view.format
                    ));
                }
                Bound::Texture(v)
            }
            (r, t) => return Err(format!("binding {}: resource {r:?} does not match the layout's {t:?}", e.binding)),
        };
        out.push((e.binding, bound));
    }
    out.sort_by_key(|(b, _)| *b);
    Ok(out)
}

/// What a shader's stage reads through a global: the binding type an automatic layout gives it.
fn binding_type_of(module: &naga::Module, var: &naga::GlobalVariable) -> Option<wgpu::BindingType> {
    match var.space {
        naga::AddressSpace::Uniform => Some(wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        }),
        naga::AddressSpace::Storage { access } => Some(wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: !access.contains(naga::StorageAccess::STORE) },
            has_dynamic_offset: false,
            min_binding_size: None,
        }),
        naga::AddressSpace::Handle => match module.types[var.ty].inner {
            naga::TypeInner::Sampler { comparison } => Some(wgpu::BindingType::Sampler(if comparison {
                wgpu::SamplerBindingType::Comparison
            } else {
                wgpu::SamplerBindingType::Filtering
            })),
            naga::TypeInner::Image { dim, arrayed, class } => {
                let view_dimension = match (dim, arrayed) {
                    (naga::ImageDimension::D1, _) => wgpu::TextureViewDimension::D1,
                    (naga::ImageDimension::D2, false) => wgpu::TextureViewDimension::D2,
                    (naga::ImageDimension::D2, true) => wgpu::TextureViewDimension::D2Array,
                    (naga::ImageDimension::D3, _) => wgpu::TextureViewDimension::D3,
                    (naga::ImageDimension::Cube, false) => wgpu::TextureViewDimension::Cube,
                    (naga::ImageDimension::Cube, true) => wgpu::TextureViewDimension::CubeArray,
                };
                match class {
                    naga::ImageClass::Sampled { kind, multi } => Some(wgpu::BindingType::Texture {
                        sample_type: match kind {
                            naga::ScalarKind::Sint => wgpu::TextureSampleType::Sint,
                            naga::ScalarKind::Uint => wgpu::TextureSampleType::Uint,
                            _ => wgpu::TextureSampleType::Float { filterable: true },
                        },
                        view_dimension,
                        multisampled: multi,
                    }),
                    naga::ImageClass::Depth { multi } => Some(wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension,
                        multisampled: multi,
                    }),
                    _ => None,
                }
            }
            _ => None,
        },
        _ => None,
    }
}

/// The bindings an entry point uses: (group, binding, type).
pub(crate) fn used_bindings(program: &Program) -> Vec<(u32, u32, Option<wgpu::BindingType>)> {
    let m = &program.module;
    let info = m.info.get_entry_point(program.entry);
    m.module
        .global_variables
        .iter()
        .filter(|(h, _)| !info[*h].is_empty())
        .filter_map(|(_, var)| var.binding.as_ref().map(|b| (b.group, b.binding, binding_type_of(&m.module, var))))
        .collect()
}

/// Whether a layout entry can serve what a shader declares (wgpu's pipeline layout check).
pub(crate) fn entry_serves(entry: &wgpu::BindingType, shader: &wgpu::BindingType) -> bool {
    use wgpu::BindingType as B;
    match (entry, shader) {
        (B::Buffer { ty: a, .. }, B::Buffer { ty: b, .. }) => match (a, b) {
            (wgpu::BufferBindingType::Uniform, wgpu::BufferBindingType::Uniform) => true,
            (
                wgpu::BufferBindingType::Storage { read_only: ra },
                wgpu::BufferBindingType::Storage { read_only: rb },
            ) => *rb || !*ra,
            _ => false,
        },
        (B::Sampler(a), B::Sampler(b)) => {
            (*a == wgpu::SamplerBindingType::Comparison) == (*b == wgpu::SamplerBindingType::Comparison)
        }
        (
            B::Texture { sample_type: sa, view_dimension: va, multisampled: ma },
            B::Texture { sample_type: sb, view_dimension: vb, multisampled: mb },
        ) => {
            va == vb
                && ma == mb
                && match (sa, sb) {
                    (wgpu::TextureSampleType::Float { .. }, wgpu::TextureSampleType::Float { .. }) => true,
                    (wgpu::TextureSampleType::Depth, wgpu::TextureSampleType::Float { .. }) => true,
                    (a, b) => a == b,
                }
        }
        _ => false,
    }
}

/// wgpu's name of a view dimension.
fn wgpu_dimension(d: crate::backend::shader::ViewDimension) -> wgpu::TextureViewDimension {
    use crate::backend::shader::ViewDimension as V;
    match d {
        V::D1 => wgpu::TextureViewDimension::D1,
        V::D2 => wgpu::TextureViewDimension::D2,
        V::D2Array => wgpu::TextureViewDimension::D2Array,
        V::Cube => wgpu::TextureViewDimension::Cube,
        V::CubeArray => wgpu::TextureViewDimension::CubeArray,
        V::D3 => wgpu::TextureViewDimension::D3,
    }
}
