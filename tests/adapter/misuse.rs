//! Misuse is reported as wgpu reports it (docs/DESIGN.md §13.2): a validation error through the
//! device's error channel naming the call and what is wrong, or out-of-memory past the budget; never
//! a panic, and the frame's other work still runs.

use skyrast::RasterConfig;

use crate::{device, device_with, validation_error};

fn buffer(device: &wgpu::Device, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: None, size, usage, mapped_at_creation: false })
}

/// Each case is one misuse wgpu-core rejects; the message names the call and the cause.
#[test]
fn misuse_gives_validation_errors_naming_the_call() {
    let (device, queue) = device();
    let expect = |what: &str, needle: &str, f: &dyn Fn()| {
        let e = validation_error(&device, f).unwrap_or_else(|| panic!("{what}: no validation error"));
        assert!(e.contains(needle), "{what}: {e}");
    };
    expect("a shader naga rejects", "create_shader_module", &|| {
        let _ = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bad.wgsl"),
            source: wgpu::ShaderSource::Wgsl("@fragment fn fs() -> @location(0) vec4<f32> { return 1; }".into()),
        });
    });
    expect("a write past the end of a buffer", "write_buffer", &|| {
        let b = buffer(&device, 16, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::UNIFORM);
        queue.write_buffer(&b, 8, &[0; 16]);
    });
    expect("a write without COPY_DST", "COPY_DST", &|| {
        let b = buffer(&device, 16, wgpu::BufferUsages::UNIFORM);
        queue.write_buffer(&b, 0, &[0; 16]);
    });
    expect("MAP_READ with other usages", "create_buffer", &|| {
        buffer(&device, 16, wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::VERTEX);
    });
    expect("a copy out of bounds", "copy_buffer_to_buffer", &|| {
        let a = buffer(&device, 16, wgpu::BufferUsages::COPY_SRC);
        let b = buffer(&device, 8, wgpu::BufferUsages::COPY_DST);
        let mut e = device.create_command_encoder(&Default::default());
        e.copy_buffer_to_buffer(&a, 0, &b, 0, 16);
        queue.submit([e.finish()]);
    });
    expect("mapping for writing without MAP_WRITE", "MAP_WRITE", &|| {
        let b = buffer(&device, 16, wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
        b.slice(..).map_async(wgpu::MapMode::Write, |r| assert!(r.is_err(), "the callback gets the failure"));
        device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    });
    expect("a compute pipeline", "compute", &|| {
        let m = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: None,
            source: wgpu::ShaderSource::Wgsl("@compute @workgroup_size(1) fn main() {}".into()),
        });
        let _ = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &m,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
    });
    expect("stages whose interfaces do not match", "location(1)", &|| {
        let wgsl = r#"@vertex fn vs() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }
                      @fragment fn fs(@location(1) c: vec4<f32>) -> @location(0) vec4<f32> { return c; }"#;
        let _ = crate::pipeline(&device, wgsl, &[], Some(wgpu::TextureFormat::Rgba8Unorm), None);
    });
    // Found by tests/adapter/fuzz.rs: an automatic layout derived from a group number of 2^31 - 1
    // once tried to make that many bind group layouts.
    expect("a group number past max_bind_groups", "max_bind_groups", &|| {
        let wgsl = r#"@group(2147483647) @binding(0) var<uniform> k: vec4<f32>;
                      @vertex fn vs() -> @builtin(position) vec4<f32> { return k; }"#;
        let _ = crate::pipeline(&device, wgsl, &[], None, None);
    });
    expect("a bind group whose buffer lacks UNIFORM", "UNIFORM", &|| {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let b = buffer(&device, 64, wgpu::BufferUsages::VERTEX);
        let _ = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: b.as_entire_binding() }],
        });
    });
    expect("a multisampled texture", "multisampl", &|| {
        let _ = device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: 4, height: 4, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 4,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
    });
}

/// A draw past the end of its vertex buffer is refused at the draw (reported at `finish`), and the
/// pass's attachments are left as they were.
#[test]
fn a_draw_past_the_end_of_a_vertex_buffer_is_refused() {
    let (device, queue) = device();
    let wgsl = r#"@vertex fn vs(@location(0) p: vec4<f32>) -> @builtin(position) vec4<f32> { return p; }
                  @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }"#;
    let pipeline = crate::pipeline(
        &device,
        wgsl,
        &[Some(wgpu::VertexBufferLayout {
            array_stride: 16,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x4],
        })],
        Some(wgpu::TextureFormat::Rgba8Unorm),
        None,
    );
    let vb = buffer(&device, 48, wgpu::BufferUsages::VERTEX);
    let target = crate::texture(
        &device,
        (4, 4),
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let view = target.create_view(&Default::default());
    let e = validation_error(&device, || {
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                color_attachments: &[crate::attachment(&view, wgpu::LoadOp::Clear(wgpu::Color::RED))],
                ..Default::default()
            });
            pass.set_pipeline(&pipeline);
            pass.set_vertex_buffer(0, vb.slice(..));
            // Three vertices fit in 48 bytes; six do not.
            pass.draw(0..6, 0..1);
        }
        queue.submit([encoder.finish()]);
    })
    .expect("a validation error");
    assert!(e.contains("vertex buffer 0"), "{e}");
    // The whole pass was refused: the target still reads as zeros, not the clear colour.
    assert_eq!(crate::read_texture(&device, &queue, &target, 4), vec![0; 64]);
}

/// Buffers and textures are charged to the memory budget: past it, creation is wgpu's out-of-memory
/// error, caught by an `OutOfMemory` scope, and freeing gives the memory back.
#[test]
fn the_memory_budget_gives_out_of_memory_errors() {
    let (device, _queue) = device_with(RasterConfig::default().with_max_memory(1 << 20));
    let oom = |size: u64| {
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let b = buffer(&device, size, wgpu::BufferUsages::VERTEX);
        (pollster::block_on(scope.pop()), b)
    };
    let (e, small) = oom(600 << 10);
    assert!(e.is_none(), "600 KiB fits a 1 MiB budget");
    let (e, _) = oom(600 << 10);
    assert!(matches!(e, Some(wgpu::Error::OutOfMemory { .. })), "a second 600 KiB does not: {e:?}");
    drop(small);
    let (e, _) = oom(600 << 10);
    assert!(e.is_none(), "dropping the first gives its memory back");
}

/// Buffers round-trip through every path a frame uses: mapped at creation, written by the queue,
/// copied, cleared, mapped for reading.
#[test]
fn buffers_map_write_copy_and_read_back() {
    let (device, queue) = device();
    let src = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 16,
        usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: true,
    });
    src.slice(..)
        .get_mapped_range_mut()
        .unwrap()
        .copy_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]);
    src.unmap();
    queue.write_buffer(&src, 4, &[40, 50, 60, 70]);
    let dst = buffer(&device, 16, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
    let mut e = device.create_command_encoder(&Default::default());
    e.copy_buffer_to_buffer(&src, 0, &dst, 0, 16);
    e.clear_buffer(&dst, 12, None);
    queue.submit([e.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    dst.slice(..).map_async(wgpu::MapMode::Read, move |r| tx.send(r).unwrap());
    assert!(rx.try_recv().is_err(), "the callback waits for poll, as in wgpu");
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    rx.recv().unwrap().unwrap();
    assert_eq!(
        &dst.slice(..).get_mapped_range().unwrap()[..],
        &[1, 2, 3, 4, 40, 50, 60, 70, 9, 10, 11, 12, 0, 0, 0, 0]
    );
}

/// A read mapping's views read the buffer in place (docs/DESIGN.md §13.2): two views at once, one
/// of them dropped on another thread; while they live, a write to the mapped buffer and a copy
/// into it are refused with validation errors (and return, rather than wait on the views), and the
/// bytes stay as they were.
#[test]
fn read_views_live_beside_refused_writes() {
    let (device, queue) = device();
    let b = buffer(&device, 16, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
    let bytes: Vec<u8> = (0..16).collect();
    queue.write_buffer(&b, 0, &bytes);
    queue.submit([]);
    b.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let (first, second) = (b.slice(..8).get_mapped_range().unwrap(), b.slice(8..).get_mapped_range().unwrap());
    assert_eq!((&first[..], &second[..]), (&bytes[..8], &bytes[8..]));
    std::thread::spawn(move || assert_eq!(second.len(), 8)).join().unwrap();
    let e = validation_error(&device, || queue.write_buffer(&b, 0, &[1; 4])).expect("a write to a mapped buffer");
    assert!(e.contains("write_buffer"), "{e}");
    let src = buffer(&device, 16, wgpu::BufferUsages::COPY_SRC);
    let e = validation_error(&device, || {
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&src, 0, &b, 0, 16);
        queue.submit([enc.finish()]);
    })
    .expect("a copy into a mapped buffer");
    assert!(e.contains("copy_buffer_to_buffer"), "{e}");
    assert_eq!(&first[..], &bytes[..8]);
    drop(first);
    b.unmap();
    // Unmapped, the buffer takes writes again.
    queue.write_buffer(&b, 0, &[1; 4]);
    queue.submit([]);
    b.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    assert_eq!(&b.slice(..).get_mapped_range().unwrap()[..8], &[1, 1, 1, 1, 4, 5, 6, 7]);
}

/// A draw of four billion procedural vertices is within WebGPU's rules (no vertex buffer bounds it)
/// but not within the memory budget: it is refused with an out-of-memory error before anything is
/// allocated, never an abort.
#[test]
fn a_draw_too_large_for_the_budget_is_out_of_memory() {
    let (device, queue) = device();
    let wgsl = r#"@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> { return vec4<f32>(f32(i), 0.0, 0.0, 1.0); }
                  @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }"#;
    let pipeline = crate::pipeline(&device, wgsl, &[], Some(wgpu::TextureFormat::Rgba8Unorm), None);
    let target =
        crate::texture(&device, (4, 4), wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let view = target.create_view(&Default::default());
    let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[crate::attachment(&view, wgpu::LoadOp::Load)],
            ..Default::default()
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..u32::MAX - 2, 0..1);
    }
    queue.submit([encoder.finish()]);
    let e = pollster::block_on(scope.pop());
    assert!(matches!(&e, Some(wgpu::Error::OutOfMemory { .. })), "{e:?}");
}

/// A draw whose bind group does not match the pipeline's layout is refused (reported at `finish`),
/// as is one with no bind group set where the layout has one.
#[test]
fn a_bind_group_not_matching_the_pipeline_is_refused() {
    let (device, queue) = device();
    let wgsl = r#"@group(0) @binding(0) var<uniform> k: vec4<f32>;
                  @vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> { return k + vec4<f32>(f32(i)); }
                  @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }"#;
    let pipeline = crate::pipeline(&device, wgsl, &[], Some(wgpu::TextureFormat::Rgba8Unorm), None);
    // A layout with a sampler at binding 0: a different layout from the pipeline's uniform buffer.
    let other = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        }],
    });
    let sampler = device.create_sampler(&Default::default());
    let wrong = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &other,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::Sampler(&sampler) }],
    });
    let target =
        crate::texture(&device, (4, 4), wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let view = target.create_view(&Default::default());
    for (what, group) in [("does not match", Some(&wrong)), ("is not set", None)] {
        let e = validation_error(&device, || {
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    color_attachments: &[crate::attachment(&view, wgpu::LoadOp::Load)],
                    ..Default::default()
                });
                pass.set_pipeline(&pipeline);
                if let Some(g) = group {
                    pass.set_bind_group(0, g, &[]);
                }
                pass.draw(0..3, 0..1);
            }
            queue.submit([encoder.finish()]);
        })
        .unwrap_or_else(|| panic!("a bind group that {what}: no error"));
        assert!(e.contains(&format!("bind group 0 {what}")), "{e}");
    }
}

/// Texel copies both ways and texture to texture, at wgpu's byte level: a region written by the
/// queue, copied into a second texture at an offset, and back out through a buffer with 256-byte
/// rows; a buffer copied into a texture.
#[test]
fn texture_copies_both_ways_and_between_textures() {
    let (device, queue) = device();
    let usage = wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST;
    let texture = |w, h| crate::texture(&device, (w, h), wgpu::TextureFormat::Rgba8Unorm, usage);
    let (a, b) = (texture(4, 4), texture(8, 8));
    let texels: Vec<u8> = (0..64).collect();
    queue.write_texture(
        a.as_image_copy(),
        &texels,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16), rows_per_image: None },
        a.size(),
    );
    let mut e = device.create_command_encoder(&Default::default());
    e.copy_texture_to_texture(
        a.as_image_copy(),
        wgpu::TexelCopyTextureInfo {
            texture: &b,
            mip_level: 0,
            origin: wgpu::Origin3d { x: 2, y: 3, z: 0 },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::Extent3d { width: 2, height: 1, depth_or_array_layers: 1 },
    );
    // A buffer's bytes into row 0 of `b` (256-byte rows in an encoder).
    let src = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 256,
        usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&src, 0, &[9; 32]);
    e.copy_buffer_to_texture(
        wgpu::TexelCopyBufferInfo {
            buffer: &src,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(256), rows_per_image: None },
        },
        b.as_image_copy(),
        wgpu::Extent3d { width: 8, height: 1, depth_or_array_layers: 1 },
    );
    queue.submit([e.finish()]);
    let out = crate::read_texture(&device, &queue, &b, 4);
    assert_eq!(&out[..32], &[9; 32], "row 0 from the buffer");
    let at = |x: usize, y: usize| &out[(y * 8 + x) * 4..(y * 8 + x) * 4 + 4];
    assert_eq!(at(2, 3), &texels[0..4], "texel (0, 0) of a at (2, 3)");
    assert_eq!(at(3, 3), &texels[4..8], "texel (1, 0) of a at (3, 3)");
    assert_eq!(at(4, 3), &[0; 4], "past the copied region: zeros (a new texture)");
    assert_eq!(at(2, 4), &[0; 4]);
    // Out of bounds and misaligned copies are refused.
    let err = crate::validation_error(&device, || {
        let mut e = device.create_command_encoder(&Default::default());
        e.copy_texture_to_texture(
            a.as_image_copy(),
            wgpu::TexelCopyTextureInfo {
                texture: &b,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 6, y: 0, z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d { width: 4, height: 1, depth_or_array_layers: 1 },
        );
        queue.submit([e.finish()]);
    });
    assert!(err.is_some(), "a copy past the destination's edge");
    let err = crate::validation_error(&device, || {
        let mut e = device.create_command_encoder(&Default::default());
        e.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: &src,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(32), rows_per_image: None },
            },
            b.as_image_copy(),
            wgpu::Extent3d { width: 8, height: 2, depth_or_array_layers: 1 },
        );
        queue.submit([e.finish()]);
    })
    .expect("bytes_per_row not a multiple of 256");
    assert!(err.contains("256"), "{err}");
}
