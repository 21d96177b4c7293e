//! Format rules the adapter's validation and rasterizer share (docs/DESIGN.md §13.2, §13.7): what a
//! format can be used for (`TextureFormatFeatures`), which shader sample types may bind it, what a
//! fragment output must be to write it, and texture descriptors' usage checks.

use crate::backend::shader::ScalarKind;
use crate::backend::texture::{format_info, SampleKind};

/// What `format` supports on this adapter, as `Adapter::get_texture_format_features` says it.
#[must_use]
pub(crate) fn format_features(format: wgpu::TextureFormat) -> wgpu::TextureFormatFeatures {
    use wgpu::TextureFormatFeatureFlags as Flags;
    use wgpu::TextureUsages as U;
    let Some(info) = format_info(format) else {
        return wgpu::TextureFormatFeatures { allowed_usages: U::empty(), flags: Flags::empty() };
    };
    let mut usages = U::COPY_SRC | U::COPY_DST | U::TEXTURE_BINDING;
    if info.renderable {
        usages |= U::RENDER_ATTACHMENT;
    }
    // Depth24Plus has no defined byte layout in wgpu: it cannot be copied.
    if format == wgpu::TextureFormat::Depth24Plus {
        usages -= U::COPY_SRC | U::COPY_DST;
    }
    let mut flags = Flags::empty();
    // 32-bit floats filter with FLOAT32_FILTERABLE, which the adapter has.
    let float32 = matches!(
        format,
        wgpu::TextureFormat::R32Float | wgpu::TextureFormat::Rg32Float | wgpu::TextureFormat::Rgba32Float
    );
    if matches!(info.sample, SampleKind::Float { filterable: true }) || float32 {
        flags |= Flags::FILTERABLE;
    }
    if info.blendable {
        flags |= Flags::BLENDABLE;
    }
    wgpu::TextureFormatFeatures { allowed_usages: usages, flags }
}

/// Bytes of one texel of an uncompressed format (the rasterizer's attachments).
#[must_use]
pub(crate) fn bytes_per_texel(format: wgpu::TextureFormat) -> usize {
    format_info(format).map_or(4, |i| i.block_bytes as usize)
}

/// Whether the format stores unsigned normalized values (its blend inputs are clamped to [0, 1]).
#[must_use]
pub(crate) fn is_unorm(format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat as F;
    matches!(
        format,
        F::R8Unorm
            | F::Rg8Unorm
            | F::Rgba8Unorm
            | F::Rgba8UnormSrgb
            | F::Bgra8Unorm
            | F::Bgra8UnormSrgb
            | F::Rgb10a2Unorm
    )
}

/// The scalar kind a fragment output must have to write `format`.
#[must_use]
pub(crate) fn output_kind(format: wgpu::TextureFormat) -> ScalarKind {
    match format_info(format).map(|i| i.sample) {
        Some(SampleKind::Uint) => ScalarKind::U32,
        Some(SampleKind::Sint) => ScalarKind::I32,
        _ => ScalarKind::F32,
    }
}

/// Whether a view of `format` may be bound where a layout says `sample_type` (WebGPU's table:
/// unfilterable float binds filterable-float layouts only as unfilterable, depth binds depth or
/// unfilterable float).
#[must_use]
pub(crate) fn sample_type_compatible(
    format: wgpu::TextureFormat,
    sample_type: wgpu::TextureSampleType,
    features: wgpu::Features,
) -> bool {
    let Some(i) = format_info(format) else { return false };
    use wgpu::TextureSampleType as T;
    let float32_filterable = features.contains(wgpu::Features::FLOAT32_FILTERABLE);
    match (i.sample, sample_type) {
        (SampleKind::Float { filterable: true }, T::Float { .. }) => true,
        (SampleKind::Float { filterable: false }, T::Float { .. }) if float32_filterable => true,
        (SampleKind::Float { filterable: false }, T::Float { filterable: false }) => true,
        (SampleKind::Depth, T::Depth | T::Float { filterable: false }) => true,
        (SampleKind::Uint, T::Uint) | (SampleKind::Sint, T::Sint) => true,
        _ => false,
    }
}

/// A texture descriptor's checks beyond the storage's own (`TextureData::new`): usages the format
/// and the adapter allow, features for compressed formats, and the device's size limits.
pub(crate) fn check_texture(
    desc: &wgpu::TextureDescriptor<'_>,
    limits: &wgpu::Limits,
    features: wgpu::Features,
) -> Result<(), String> {
    let format = desc.format;
    let name = desc.label.unwrap_or("");
    if format_info(format).is_none() {
        return Err(format!("texture `{name}`: format {format:?} is not supported by the skyrast adapter"));
    }
    if desc.usage.is_empty() {
        return Err(format!("texture `{name}`: usage is empty"));
    }
    if desc.sample_count != 1 {
        return Err(format!(
            "texture `{name}`: multisampling ({} samples) is not supported by the skyrast adapter",
            desc.sample_count
        ));
    }
    let allowed = format_features(format).allowed_usages;
    let unsupported = desc.usage - allowed;
    if unsupported.contains(wgpu::TextureUsages::STORAGE_BINDING)
        || unsupported.contains(wgpu::TextureUsages::STORAGE_ATOMIC)
    {
        return Err(format!("texture `{name}`: storage textures are not supported by the skyrast adapter"));
    }
    if !unsupported.is_empty() {
        return Err(format!("texture `{name}`: format {format:?} does not allow usage {unsupported:?}"));
    }
    let needed = format.required_features();
    if !features.contains(needed) {
        return Err(format!("texture `{name}`: format {format:?} needs {:?}", needed - features));
    }
    let s = desc.size;
    let max = match desc.dimension {
        wgpu::TextureDimension::D1 => limits.max_texture_dimension_1d,
        wgpu::TextureDimension::D2 => limits.max_texture_dimension_2d,
        wgpu::TextureDimension::D3 => limits.max_texture_dimension_3d,
    };
    let over = match desc.dimension {
        wgpu::TextureDimension::D3 => s.width > max || s.height > max || s.depth_or_array_layers > max,
        _ => s.width > max || s.height > max || s.depth_or_array_layers > limits.max_texture_array_layers,
    };
    if over {
        return Err(format!(
            "texture `{name}`: size {}x{}x{} exceeds the device's limits",
            s.width, s.height, s.depth_or_array_layers
        ));
    }
    for f in desc.view_formats {
        if f.remove_srgb_suffix() != format.remove_srgb_suffix() {
            return Err(format!("texture `{name}`: view format {f:?} is not {format:?} or its sRGB twin"));
        }
    }
    Ok(())
}
