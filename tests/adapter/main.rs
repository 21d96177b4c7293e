//! skyrast as a wgpu adapter (docs/DESIGN.md §13): plain wgpu programs on `skyrast::backend::instance()`,
//! their frames read back through wgpu's own API and checked against the oracle's rules, for bytes
//! that do not depend on threads or band height, and for misuse reported as wgpu reports it.
#![cfg(feature = "backend")]

mod draw;
mod fuzz;
mod goldens;
mod lecture;
mod misuse;
mod state;

use skyrast::RasterConfig;

/// A device and queue on the oracle with `config`.
pub fn device_with(config: RasterConfig) -> (wgpu::Device, wgpu::Queue) {
    let instance = skyrast::backend::instance_with(config);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).unwrap();
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap()
}

/// A device with the default configuration.
pub fn device() -> (wgpu::Device, wgpu::Queue) {
    device_with(RasterConfig::default())
}

/// The bytes of `texture`'s mip 0, layer 0 (`width` x `height`, `bpp` bytes a texel), read back
/// through a buffer with 256-byte rows, as a wgpu program reads a frame.
pub fn read_texture(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture, bpp: u32) -> Vec<u8> {
    let (w, h) = (texture.width(), texture.height());
    let row = (w * bpp).div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| tx.send(r).unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    rx.recv().unwrap().unwrap();
    let data = slice.get_mapped_range().unwrap();
    let mut out = Vec::with_capacity((w * h * bpp) as usize);
    for y in 0..h {
        let start = (y * row) as usize;
        out.extend_from_slice(&data[start..start + (w * bpp) as usize]);
    }
    drop(data);
    buffer.unmap();
    out
}

/// Runs `f` inside a validation error scope and returns what it caught.
pub fn validation_error(device: &wgpu::Device, f: impl FnOnce()) -> Option<String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    f();
    pollster::block_on(scope.pop()).map(|e| e.to_string())
}

#[test]
fn the_adapter_is_the_oracle_and_advertises_only_what_it_does() {
    let instance = skyrast::backend::instance();
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).unwrap();
    let info = adapter.get_info();
    assert_eq!(info.name, "skyrast");
    assert_eq!(info.device_type, wgpu::DeviceType::Cpu);
    let downlevel = adapter.get_downlevel_capabilities();
    assert!(!downlevel.flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS), "compute is not advertised");
    assert!(adapter.features().contains(wgpu::Features::TEXTURE_COMPRESSION_BC));
    // A feature it lacks is refused when asked for, with a message.
    let desc = wgpu::DeviceDescriptor { required_features: wgpu::Features::SHADER_F64, ..Default::default() };
    let err = pollster::block_on(adapter.request_device(&desc)).unwrap_err();
    assert!(err.to_string().contains("SHADER_F64"), "{err}");
    // And so are limits past its own.
    let limits = wgpu::Limits { max_texture_dimension_2d: 1 << 20, ..Default::default() };
    let desc = wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() };
    assert!(pollster::block_on(adapter.request_device(&desc)).is_err());
    // The default device (wgpu's default limits) is granted.
    let (device, _queue) = device();
    assert_eq!(device.adapter_info().name, "skyrast");
}

/// A 2D `format` texture of `w` x `h`, one level, with `usage`.
pub fn texture(
    device: &wgpu::Device,
    (w, h): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A render pipeline of `wgsl`'s `vs` and `fs` with an automatic layout: `fs` into one `target` when
/// there is one (none: a depth-only pipeline), `depth` as given.
pub fn pipeline(
    device: &wgpu::Device,
    wgsl: &str,
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    target: Option<wgpu::TextureFormat>,
    depth: Option<wgpu::DepthStencilState>,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    });
    let targets = [target.map(wgpu::ColorTargetState::from)];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: Default::default(),
        depth_stencil: depth,
        multisample: Default::default(),
        fragment: target.map(|_| wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A stored colour attachment of `view` with `load`.
pub fn attachment(
    view: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
    })
}
