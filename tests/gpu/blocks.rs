//! Block decoders against an outside decoder, Mesa's: random blocks of each compressed format are
//! uploaded to a software driver, read back texel by texel with `textureLoad` in a compute shader,
//! and compared with skyrast's decode (docs/DESIGN.md §12). Random blocks reach every mode (every
//! bit pattern is a valid ETC2, EAC, BC1-BC5 and BC7 block; BC6H's reserved modes decode to 0).
//! - ETC2 and EAC on llvmpipe through wgpu's GL backend (GL 4.3 requires them; Mesa decodes them on
//!   upload, `texcompress_etc.c`); lavapipe in Debian 12's Mesa does not expose them.
//! - BC1-BC7 on lavapipe (Vulkan), which samples them through Mesa's `util_format` decoders.

use skyrast::texture::blocks::Encoding;

const W: u32 = 64;
const H: u32 = 64;

/// A device of `backends` with `feature`, or `None` (printed) when there is none and the GPU is not
/// required; a llvmpipe adapter without the feature is a failure (the test would check nothing).
fn device(backends: wgpu::Backends, feature: wgpu::Features) -> Option<(wgpu::Device, wgpu::Queue)> {
    let adapter = super::adapter(backends)?;
    if !adapter.features().contains(feature) {
        let name = adapter.get_info().name;
        assert!(!name.starts_with("llvmpipe"), "{name} ({backends:?}) should expose {feature:?}");
        eprintln!("skipped: {name} has no {feature:?}");
        return None;
    }
    let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
    let desc = wgpu::DeviceDescriptor { required_features: feature, required_limits: limits, ..Default::default() };
    Some(pollster::block_on(adapter.request_device(&desc)).unwrap())
}

/// Every texel of a `W` x `H` texture of `format` holding `bytes`, as the driver's `textureLoad`
/// returns it (RGBA f32 each).
fn driver_decode(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat, bytes: &[u8]) -> Vec<f32> {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("texel fetch"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var t: texture_2d<f32>;
             @group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;
             @compute @workgroup_size(8, 8)
             fn main(@builtin(global_invocation_id) id: vec3<u32>) {
                 let dims = textureDimensions(t);
                 if (id.x < dims.x && id.y < dims.y) {
                     out[id.y * dims.x + id.x] = textureLoad(t, vec2<i32>(id.xy), 0);
                 }
             }"
            .into(),
        ),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let extent = wgpu::Extent3d { width: W, height: H, depth_or_array_layers: 1 };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: extent,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let row = bytes.len() as u32 / (H / 4);
    let layout = wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None };
    queue.write_texture(texture.as_image_copy(), bytes, layout, extent);
    let size = u64::from(W * H) * 16;
    let buffer =
        |usage| device.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage, mapped_at_creation: false });
    let out = buffer(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
    let read = buffer(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
    let view = texture.create_view(&Default::default());
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) },
            wgpu::BindGroupEntry { binding: 1, resource: out.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(W / 8, H / 8, 1);
    }
    encoder.copy_buffer_to_buffer(&out, 0, &read, 0, size);
    queue.submit([encoder.finish()]);
    read.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let mapped = read.slice(..).get_mapped_range().unwrap();
    mapped.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect()
}

/// Random bytes, reproducibly (xorshift).
fn random_bytes(n: u64, seed: &mut u64) -> Vec<u8> {
    (0..n)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed >> 24) as u8
        })
        .collect()
}

/// How two decodes of one channel may differ.
#[derive(Clone, Copy, Debug)]
enum Agree {
    /// The same 8-bit code (sRGB channels compared as codes).
    Code { srgb: bool },
    /// Within `codes` 8-bit codes: where implementations may round differently (BC1-BC5).
    Codes { codes: u8, srgb: bool },
    /// Within `eps` in value (EAC's 11 bits through Mesa's 16-bit texels; BC6H's half floats).
    Value { eps: f32 },
}

/// Decodes random blocks of each format with skyrast and with the driver and compares every
/// channel that both hold.
fn compare(device: &wgpu::Device, queue: &wgpu::Queue, cases: &[(Encoding, wgpu::TextureFormat, usize, Agree)]) {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    for &(encoding, format, channels, agree) in cases {
        let bytes = random_bytes(encoding.image_bytes(W, H), &mut seed);
        let mut ours = Vec::new();
        encoding.decode_into(&bytes, W, H, &mut ours);
        let theirs = driver_decode(device, queue, format, &bytes);
        let mut differ = Vec::new();
        for (k, texel) in ours.iter().enumerate() {
            for c in 0..channels {
                let (a, b) = (texel[c], theirs[4 * k + c]);
                let code = |v: f32, srgb: bool| {
                    if srgb && c < 3 {
                        skyrast::texture::linear_to_srgb8(v)
                    } else {
                        skyrast::texture::f32_to_unorm8(v)
                    }
                };
                let same = match agree {
                    Agree::Code { srgb } => code(a, srgb) == code(b, srgb),
                    Agree::Codes { codes, srgb } => code(a, srgb).abs_diff(code(b, srgb)) <= codes,
                    Agree::Value { eps } => (a - b).abs() <= eps || (a.is_nan() && b.is_nan()),
                };
                if !same {
                    differ.push((k, c, a, b));
                }
            }
        }
        let first: Vec<_> = differ.iter().take(5).collect();
        assert!(
            differ.is_empty(),
            "{encoding:?}: {} channels differ from Mesa's decode; first (texel, channel, skyrast, Mesa): {first:?}",
            differ.len()
        );
    }
}

#[test]
fn etc2_and_eac_blocks_decode_as_mesa_decodes_them() {
    let Some((device, queue)) = device(wgpu::Backends::GL, wgpu::Features::TEXTURE_COMPRESSION_ETC2) else {
        return;
    };
    let exact = Agree::Code { srgb: false };
    compare(
        &device,
        &queue,
        &[
            (Encoding::Etc2Rgb { srgb: false }, wgpu::TextureFormat::Etc2Rgb8Unorm, 4, exact),
            (Encoding::Etc2RgbA1 { srgb: false }, wgpu::TextureFormat::Etc2Rgb8A1Unorm, 4, exact),
            (Encoding::Etc2Rgba { srgb: false }, wgpu::TextureFormat::Etc2Rgba8Unorm, 4, exact),
            (Encoding::Etc2Rgb { srgb: true }, wgpu::TextureFormat::Etc2Rgb8UnormSrgb, 4, Agree::Code { srgb: true }),
            (Encoding::EacR11, wgpu::TextureFormat::EacR11Unorm, 1, Agree::Value { eps: 1.0 / 65535.0 }),
            (Encoding::EacRg11, wgpu::TextureFormat::EacRg11Unorm, 2, Agree::Value { eps: 1.0 / 65535.0 }),
        ],
    );
}

/// BC1-BC3's interpolated colours and BC3-BC5's interpolated values are where implementations
/// differ (skyrast: the exact value of the endpoints, rounded to nearest; llvmpipe's decoders
/// approximate, up to two codes off on a few interpolants, e.g. BC4's 6-value mode 13..230 at
/// index 5: exactly 186.6, skyrast 187, Mesa 185), which the format's tolerance allows: within two
/// codes there. BC6H and BC7 have one right answer and agree exactly.
#[test]
fn bc_blocks_decode_as_mesa_decodes_them() {
    let Some((device, queue)) = device(wgpu::Backends::VULKAN, wgpu::Features::TEXTURE_COMPRESSION_BC) else {
        return;
    };
    let near = Agree::Codes { codes: 2, srgb: false };
    compare(
        &device,
        &queue,
        &[
            (Encoding::Bc1 { srgb: false, alpha: true }, wgpu::TextureFormat::Bc1RgbaUnorm, 4, near),
            (Encoding::Bc2 { srgb: false }, wgpu::TextureFormat::Bc2RgbaUnorm, 4, near),
            (Encoding::Bc3 { srgb: false }, wgpu::TextureFormat::Bc3RgbaUnorm, 4, near),
            (Encoding::Bc4, wgpu::TextureFormat::Bc4RUnorm, 1, near),
            (Encoding::Bc5, wgpu::TextureFormat::Bc5RgUnorm, 2, near),
            (Encoding::Bc7 { srgb: false }, wgpu::TextureFormat::Bc7RgbaUnorm, 4, Agree::Code { srgb: false }),
            (Encoding::Bc7 { srgb: true }, wgpu::TextureFormat::Bc7RgbaUnormSrgb, 4, Agree::Code { srgb: true }),
            (Encoding::Bc6h { signed: false }, wgpu::TextureFormat::Bc6hRgbUfloat, 3, Agree::Value { eps: 0.0 }),
            (Encoding::Bc6h { signed: true }, wgpu::TextureFormat::Bc6hRgbFloat, 3, Agree::Value { eps: 0.0 }),
        ],
    );
}
