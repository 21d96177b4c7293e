//! Render-pass and pipeline state as wgpu defines it (docs/DESIGN.md §13.4): viewport and scissor,
//! several colour targets, instancing, strips with primitive restart, depth bias, the blend constant
//! and write masks, each against the value its rule gives.

use crate::{device, read_texture};

const SHADER: &str = r#"
struct Out { @builtin(position) pos: vec4<f32>, @location(0) @interpolate(flat) id: u32 }
@vertex fn vs(@location(0) p: vec2<f32>, @location(1) shift: f32, @builtin(instance_index) i: u32) -> Out {
    return Out(vec4<f32>(p.x + shift, p.y, 0.5, 1.0), i);
}
struct Targets { @location(0) colour: vec4<f32>, @location(1) id: vec4<u32> }
@fragment fn fs(v: Out) -> Targets {
    return Targets(vec4<f32>(0.25, 0.5, 0.75, 1.0), vec4<u32>(v.id + 7u, 0u, 0u, 1u));
}
"#;

/// A target of the tests here: rendered into and read back.
/// Positions per vertex, a shift per instance: the layouts every draw here uses.
const POSITION: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x2];
const SHIFT: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32];
const BUFFERS: [Option<wgpu::VertexBufferLayout<'static>>; 2] = [
    Some(wgpu::VertexBufferLayout { array_stride: 8, step_mode: wgpu::VertexStepMode::Vertex, attributes: &POSITION }),
    Some(wgpu::VertexBufferLayout { array_stride: 4, step_mode: wgpu::VertexStepMode::Instance, attributes: &SHIFT }),
];

fn texture(device: &wgpu::Device, size: (u32, u32), format: wgpu::TextureFormat) -> wgpu::Texture {
    crate::texture(device, size, format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC)
}

fn buffer(device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let b = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes.len() as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&b, 0, bytes);
    b
}

fn floats(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// What a pass sets around one draw.
struct Setup {
    viewport: Option<[f32; 4]>,
    scissor: Option<[u32; 4]>,
    blend: Option<wgpu::BlendState>,
    write_mask: wgpu::ColorWrites,
    blend_constant: Option<wgpu::Color>,
    topology: wgpu::PrimitiveTopology,
    indices: Option<Vec<u32>>,
    instances: u32,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            viewport: None,
            scissor: None,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
            blend_constant: None,
            topology: wgpu::PrimitiveTopology::TriangleList,
            indices: None,
            instances: 1,
        }
    }
}

const SIZE: (u32, u32) = (32, 16);

/// Draws `vertices` (2D positions; a second, per-instance buffer shifts instance k by `shifts[k]`)
/// into an rgba8unorm target cleared to (0.1, 0.2, 0.3, 0.4) and an r32uint target cleared to 0;
/// returns both.
fn run(vertices: &[[f32; 2]], shifts: &[f32], s: &Setup) -> (Vec<u8>, Vec<u8>) {
    let (device, queue) = device();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let vb = buffer(&device, &queue, &floats(&vertices.concat()), wgpu::BufferUsages::VERTEX);
    let ib_inst = buffer(&device, &queue, &floats(shifts), wgpu::BufferUsages::VERTEX);
    let strip = s.topology == wgpu::PrimitiveTopology::TriangleStrip;
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &BUFFERS,
        },
        primitive: wgpu::PrimitiveState {
            topology: s.topology,
            strip_index_format: (strip && s.indices.is_some()).then_some(wgpu::IndexFormat::Uint32),
            ..Default::default()
        },
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[
                Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: s.blend,
                    write_mask: s.write_mask,
                }),
                Some(wgpu::TextureFormat::R32Uint.into()),
            ],
        }),
        multiview_mask: None,
        cache: None,
    });
    let (a, b) =
        (texture(&device, SIZE, wgpu::TextureFormat::Rgba8Unorm), texture(&device, SIZE, wgpu::TextureFormat::R32Uint));
    let (va, vb2) = (a.create_view(&Default::default()), b.create_view(&Default::default()));
    let ib = s.indices.as_ref().map(|i| {
        buffer(&device, &queue, &i.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(), wgpu::BufferUsages::INDEX)
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let attachment = |view, clear| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            })
        };
        let clear = wgpu::Color { r: 0.1, g: 0.2, b: 0.3, a: 0.4 };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[attachment(&va, clear), attachment(&vb2, wgpu::Color::TRANSPARENT)],
            ..Default::default()
        });
        pass.set_pipeline(&pipeline);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.set_vertex_buffer(1, ib_inst.slice(..));
        if let Some([x, y, w, h]) = s.viewport {
            pass.set_viewport(x, y, w, h, 0.0, 1.0);
        }
        if let Some([x, y, w, h]) = s.scissor {
            pass.set_scissor_rect(x, y, w, h);
        }
        if let Some(c) = s.blend_constant {
            pass.set_blend_constant(c);
        }
        match (&ib, &s.indices) {
            (Some(ib), Some(i)) => {
                pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..i.len() as u32, 0, 0..s.instances);
            }
            _ => pass.draw(0..vertices.len() as u32, 0..s.instances),
        }
    }
    queue.submit([encoder.finish()]);
    (read_texture(&device, &queue, &a, 4), read_texture(&device, &queue, &b, 4))
}

/// The whole NDC square as two triangles.
const FULL: [[f32; 2]; 6] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

fn drawn(ids: &[u8]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for (i, t) in ids.chunks(4).enumerate() {
        if t != [0; 4] {
            out.push((i as u32 % SIZE.0, i as u32 / SIZE.0));
        }
    }
    out
}

/// The viewport maps NDC onto its rectangle and the scissor cuts it: exactly the pixels of both are
/// drawn, in both targets (the second holds the instance index + 7, the first the colour).
#[test]
fn viewport_and_scissor_bound_the_drawn_pixels_in_every_target() {
    let s = Setup { viewport: Some([8.0, 4.0, 16.0, 8.0]), scissor: Some([10, 0, 20, 16]), ..Default::default() };
    let (colour, ids) = run(&FULL, &[0.0], &s);
    let expected: Vec<(u32, u32)> = (4..12).flat_map(|y| (10..24).map(move |x| (x, y))).collect();
    assert_eq!(drawn(&ids), expected);
    for (i, t) in colour.chunks(4).enumerate() {
        let inside = expected.contains(&(i as u32 % SIZE.0, i as u32 / SIZE.0));
        // 0.25 * 255 = 63.75 rounds to 64; the clear 0.1 * 255 = 25.5 rounds to 26 (to nearest).
        let want: [u8; 4] = if inside { [64, 128, 191, 255] } else { [26, 51, 77, 102] };
        assert_eq!(t, want, "pixel {i}");
    }
    let ids_at = u32::from_le_bytes(ids[4 * (5 * 32 + 12) as usize..][..4].try_into().unwrap());
    assert_eq!(ids_at, 7, "instance 0 + 7 in the r32uint target");
}

/// Instances read their own attribute; a strip with a restart index draws two separate quads.
#[test]
fn instances_strips_and_primitive_restart() {
    // A quad over the left quarter of NDC x as a strip; instance 1 shifted right by 1 (a quarter
    // of the 32-pixel target... half of NDC's width 2: 8 pixels).
    let quad = [[-1.0, -1.0], [-0.5, -1.0], [-1.0, 1.0], [-0.5, 1.0]];
    let s = Setup {
        topology: wgpu::PrimitiveTopology::TriangleStrip,
        indices: Some(vec![0, 1, 2, 3]),
        instances: 2,
        ..Default::default()
    };
    let (_, ids) = run(&quad, &[0.0, 1.0], &s);
    let id = |x: u32, y: u32| u32::from_le_bytes(ids[4 * (y * 32 + x) as usize..][..4].try_into().unwrap());
    assert_eq!((id(0, 0), id(7, 15), id(8, 8)), (7, 7, 0), "instance 0 covers columns 0..8");
    assert_eq!((id(16, 0), id(23, 15), id(24, 8), id(12, 8)), (8, 8, 0, 0), "instance 1 columns 16..24");
    // With a restart between two strips of one triangle each: the middle triangle (1, 2, 3) of an
    // unbroken strip is missing, so its pixels keep the clear.
    let s = Setup {
        topology: wgpu::PrimitiveTopology::TriangleStrip,
        indices: Some(vec![0, 1, 2, u32::MAX, 1, 3, 2]),
        ..Default::default()
    };
    let (_, ids) = run(&quad, &[0.0], &s);
    let n = drawn(&ids).len();
    let (_, whole) = run(
        &quad,
        &[0.0],
        &Setup {
            topology: wgpu::PrimitiveTopology::TriangleStrip,
            indices: Some(vec![0, 1, 2, 3]),
            ..Default::default()
        },
    );
    assert_eq!(n, drawn(&whole).len(), "(0, 1, 2) and (1, 3, 2) cover the quad as the strip does");
    let (_, half) = run(
        &quad,
        &[0.0],
        &Setup {
            topology: wgpu::PrimitiveTopology::TriangleStrip,
            indices: Some(vec![0, 1, 2, u32::MAX, 3]),
            ..Default::default()
        },
    );
    assert!(drawn(&half).len() < n, "a strip cut by restart loses its second triangle");
}

/// Blending with the constant (clamped to [0, 1] for a unorm target, as Vulkan does) under a write
/// mask that keeps green and alpha as they were.
#[test]
fn blend_constant_and_write_mask() {
    let blend = wgpu::BlendState {
        color: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Constant,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        },
        alpha: wgpu::BlendComponent::REPLACE,
    };
    let s = Setup {
        blend: Some(blend),
        write_mask: wgpu::ColorWrites::RED | wgpu::ColorWrites::BLUE,
        blend_constant: Some(wgpu::Color { r: 2.0, g: 0.5, b: 0.5, a: 1.0 }),
        ..Default::default()
    };
    let (colour, _) = run(&FULL, &[0.0], &s);
    // Red: 0.25 * clamp(2.0) + 26/255 = 0.35196..., 89.75 -> 90; blue: 0.75 * 0.5 + 77/255 = 0.6770,
    // 172.6 -> 173; green and alpha masked: the clear's codes 51 and 102.
    let want = [90, 51, 173, 102];
    assert!(colour.chunks(4).all(|t| t == want), "{:?}", &colour[..4]);
}

/// Draws `FULL` (no shift) with `pipeline` into `colour` (cleared to (0.1, 0.2, 0.3, 0.4)) where
/// given and `depth` (cleared to `clear_depth`), and submits.
fn draw_full(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipeline: &wgpu::RenderPipeline,
    colour: Option<&wgpu::TextureView>,
    depth: &wgpu::TextureView,
    clear_depth: f32,
) {
    let vb = buffer(device, queue, &floats(&FULL.concat()), wgpu::BufferUsages::VERTEX);
    let shift = buffer(device, queue, &floats(&[0.0]), wgpu::BufferUsages::VERTEX);
    let clear = wgpu::Color { r: 0.1, g: 0.2, b: 0.3, a: 0.4 };
    let colour = colour.map(|view| crate::attachment(view, wgpu::LoadOp::Clear(clear)));
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: colour.as_slice(),
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear_depth),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, vb.slice(..));
        pass.set_vertex_buffer(1, shift.slice(..));
        pass.draw(0..6, 0..1);
    }
    queue.submit([encoder.finish()]);
}

/// `shader` drawn with `draw_full` into an 8 x 8 rgba8unorm target and a depth32float one cleared
/// to `clear_depth`, the depth state `(depth_write_enabled, depth_compare)`; both read back.
fn draw_and_read(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    shader: &str,
    (write, compare): (bool, wgpu::CompareFunction),
    clear_depth: f32,
) -> (Vec<u8>, Vec<u8>) {
    let depth = wgpu::DepthStencilState {
        format: wgpu::TextureFormat::Depth32Float,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    };
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let pipeline = crate::pipeline(device, shader, &BUFFERS, Some(format), Some(depth));
    let (colour, depth) = (texture(device, (8, 8), format), texture(device, (8, 8), wgpu::TextureFormat::Depth32Float));
    let (cv, dv) = (colour.create_view(&Default::default()), depth.create_view(&Default::default()));
    draw_full(device, queue, &pipeline, Some(&cv), &dv, clear_depth);
    (read_texture(device, queue, &colour, 4), read_texture(device, queue, &depth, 4))
}

/// Vulkan's depth bias for a float attachment: `m * slope_scale + r * constant` with `r =
/// 2^(e - 23)` for the primitive's largest depth exponent `e`; here a flat quad at depth 0.5
/// (`m = 0`, `r = 2^-24`), read back from the depth32float attachment.
#[test]
fn depth_bias_follows_vulkans_formula() {
    let (device, queue) = device();
    let depth_of = |constant: i32| {
        let depth = wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: wgpu::DepthBiasState { constant, slope_scale: 0.0, clamp: 0.0 },
        };
        let pipeline = crate::pipeline(&device, SHADER, &BUFFERS, None, Some(depth));
        let depth = texture(&device, (8, 8), wgpu::TextureFormat::Depth32Float);
        draw_full(&device, &queue, &pipeline, None, &depth.create_view(&Default::default()), 1.0);
        let bytes = read_texture(&device, &queue, &depth, 4);
        f32::from_le_bytes(bytes[..4].try_into().unwrap())
    };
    assert_eq!(depth_of(0), 0.5, "no bias");
    let r = 1.0f32 / 16_777_216.0;
    assert_eq!(depth_of(1000), 0.5 + (0.0 * 0.0 + r * 1000.0), "0.5 + 1000 * 2^-24");
    assert_eq!(depth_of(-1000), 0.5 + (0.0 * 0.0 + r * -1000.0));
    // A bias past the far plane: the fragment's depth is clamped to the viewport's range [0, 1].
    assert_eq!(depth_of(1 << 26), 1.0, "clamped to 1");
    assert_eq!(depth_of(-(1 << 26)), 0.0, "clamped to 0");
}

/// A lane that discards writes neither colour nor depth, and `depth_write_enabled: false` leaves the
/// depth attachment as it was loaded while colour is still written: an 8 x 8 quad at depth 0.5 whose
/// fragments left of x = 4 (and below y = 2, so that quads are split both ways) discard.
#[test]
fn discard_and_a_disabled_depth_write_leave_the_attachments_as_they_were() {
    const DISCARDS: &str = r#"
struct Out { @builtin(position) pos: vec4<f32> }
@vertex fn vs(@location(0) p: vec2<f32>, @location(1) shift: f32) -> Out {
    return Out(vec4<f32>(p.x + shift, p.y, 0.5, 1.0));
}
@fragment fn fs(v: Out) -> @location(0) vec4<f32> {
    if v.pos.x < 3.0 || (v.pos.y < 1.0 && v.pos.x < 6.0) { discard; }
    return vec4<f32>(0.25, 0.5, 0.75, 1.0);
}
"#;
    let (device, queue) = device();
    let run = |write: bool| draw_and_read(&device, &queue, DISCARDS, (write, wgpu::CompareFunction::LessEqual), 1.0);
    for write in [true, false] {
        let (colour, depth) = run(write);
        for (i, (c, d)) in colour.chunks(4).zip(depth.chunks(4)).enumerate() {
            let (x, y) = (i % 8, i / 8);
            let kept = x < 3 || (y < 1 && x < 6);
            let want_colour: [u8; 4] = if kept { [26, 51, 77, 102] } else { [64, 128, 191, 255] };
            let want_depth = if kept || !write { 1.0f32 } else { 0.5 };
            assert_eq!(c, want_colour, "colour at ({x}, {y}), depth write {write}");
            assert_eq!(
                f32::from_le_bytes(d.try_into().unwrap()),
                want_depth,
                "depth at ({x}, {y}), depth write {write}"
            );
        }
    }
}

/// Where the stage writes `frag_depth`, the depth test is late and takes the written depth: here
/// 0.25 left of x = 4 and 0.75 right of it, against a depth of 0.5 with `Less`, so only the left
/// half is drawn and stores 0.25; a depth of -1 in the bottom row is clamped to the viewport's 0,
/// passes, and stores 0.
#[test]
fn a_written_frag_depth_is_what_the_late_test_compares_and_stores() {
    const DEPTHS: &str = r#"
struct Out { @builtin(position) pos: vec4<f32> }
@vertex fn vs(@location(0) p: vec2<f32>, @location(1) shift: f32) -> Out {
    return Out(vec4<f32>(p.x + shift, p.y, 0.5, 1.0));
}
struct Frag { @location(0) colour: vec4<f32>, @builtin(frag_depth) depth: f32 }
@fragment fn fs(v: Out) -> Frag {
    var d = select(0.75, 0.25, v.pos.x < 4.0);
    if v.pos.y > 7.0 { d = -1.0; }
    return Frag(vec4<f32>(0.25, 0.5, 0.75, 1.0), d);
}
"#;
    let (device, queue) = device();
    let (colour, depth) = draw_and_read(&device, &queue, DEPTHS, (true, wgpu::CompareFunction::Less), 0.5);
    for (i, (c, d)) in colour.chunks(4).zip(depth.chunks(4)).enumerate() {
        let (x, y) = (i % 8, i / 8);
        let (drawn, want_depth) = match (x < 4, y == 7) {
            (_, true) => (true, 0.0),
            (true, false) => (true, 0.25),
            (false, false) => (false, 0.5),
        };
        let want_colour: [u8; 4] = if drawn { [64, 128, 191, 255] } else { [26, 51, 77, 102] };
        assert_eq!(c, want_colour, "colour at ({x}, {y})");
        assert_eq!(f32::from_le_bytes(d.try_into().unwrap()), want_depth, "depth at ({x}, {y})");
    }
}
