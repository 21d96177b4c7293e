//! What the adapter advertises (docs/DESIGN.md §13.1): its features, limits and identity, shared by
//! the adapter and its devices.

/// The features the adapter implements.
#[must_use]
pub(crate) fn features() -> wgpu::Features {
    wgpu::Features::DEPTH_CLIP_CONTROL
        | wgpu::Features::FLOAT32_FILTERABLE
        | wgpu::Features::ADDRESS_MODE_CLAMP_TO_BORDER
        | wgpu::Features::ADDRESS_MODE_CLAMP_TO_ZERO
        | wgpu::Features::TEXTURE_COMPRESSION_BC
        | wgpu::Features::TEXTURE_COMPRESSION_ETC2
        | wgpu::Features::TEXTURE_COMPRESSION_ASTC
}

/// The limits: wgpu's defaults, with the oracle's largest target as the 2D texture limit. Compute
/// limits keep their default values so that a program asking for `Limits::default()` gets a device;
/// compute itself is refused (and absent from the downlevel flags).
#[must_use]
pub(crate) fn limits() -> wgpu::Limits {
    wgpu::Limits {
        max_texture_dimension_1d: crate::pipeline::target::MAX_TARGET_DIMENSION,
        max_texture_dimension_2d: crate::pipeline::target::MAX_TARGET_DIMENSION,
        ..wgpu::Limits::default()
    }
}

#[must_use]
pub(crate) fn info() -> wgpu::AdapterInfo {
    wgpu::AdapterInfo {
        name: "skyrast".into(),
        vendor: 0,
        device: 0,
        device_type: wgpu::DeviceType::Cpu,
        device_pci_bus_id: String::new(),
        driver: "skyrast".into(),
        driver_info: format!("skyrast {} (bit-exact CPU oracle)", env!("CARGO_PKG_VERSION")),
        backend: wgpu::Backend::Noop,
        ..wgpu::AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Noop)
    }
}

/// The downlevel capabilities: everything WebGPU requires of a render pipeline, less what needs
/// compute, indirect draws, storage from the vertex or fragment stage, or multisampling.
#[must_use]
pub(crate) fn downlevel() -> wgpu::DownlevelCapabilities {
    use wgpu::DownlevelFlags as D;
    let flags = D::all()
        - D::COMPUTE_SHADERS
        - D::INDIRECT_EXECUTION
        - D::FRAGMENT_WRITABLE_STORAGE
        - D::VERTEX_STORAGE
        - D::FRAGMENT_STORAGE
        - D::MULTISAMPLED_SHADING
        - D::BUFFER_BINDINGS_NOT_16_BYTE_ALIGNED;
    wgpu::DownlevelCapabilities { flags, limits: wgpu::DownlevelLimits {}, shader_model: wgpu::ShaderModel::Sm5 }
}
