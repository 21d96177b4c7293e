//! Draws on the adapter against the oracle's own rasterizer: coverage, interpolation and depth follow
//! the same rules (docs/DESIGN.md §2, §13.4), so the bytes are equal, not merely close.

use glam::Vec4;
use skyrast::pipeline::{PipelineState, PrimitiveState, Quad, RenderPass, Shader};
use skyrast::{ColorTarget, RasterConfig, TextureFormat};

use crate::{device, device_with, read_texture};

/// A pass with one draw of `vertices` (clip positions and one float attribute) through `wgsl`'s
/// `vs`/`fs` into a `format` target, cleared to transparent black; returns the target's bytes.
pub struct Draw<'a> {
    pub wgsl: &'a str,
    pub vertices: &'a [[f32; 5]],
    pub size: (u32, u32),
    pub format: wgpu::TextureFormat,
    pub bpp: u32,
    pub primitive: wgpu::PrimitiveState,
    pub blend: Option<wgpu::BlendState>,
}

impl Draw<'_> {
    pub fn run(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Vec<u8> {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("draw.wgsl"),
            source: wgpu::ShaderSource::Wgsl(self.wgsl.into()),
        });
        let bytes: Vec<u8> = self.vertices.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let vb = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: bytes.len() as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&vb, 0, &bytes);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: None,
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 20,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32],
                })],
            },
            primitive: self.primitive,
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.format,
                    blend: self.blend,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: self.size.0, height: self.size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = target.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&pipeline);
            pass.set_vertex_buffer(0, vb.slice(..));
            pass.draw(0..self.vertices.len() as u32, 0..1);
        }
        queue.submit([encoder.finish()]);
        read_texture(device, queue, &target, self.bpp)
    }
}

const PASS_THROUGH: &str = r#"
struct Out { @builtin(position) pos: vec4<f32>, @location(0) v: f32 }
@vertex fn vs(@location(0) p: vec4<f32>, @location(1) v: f32) -> Out { return Out(p, v); }
@fragment fn fs(i: Out) -> @location(0) vec4<f32> { return vec4<f32>(i.v, 0.0, 0.0, 1.0); }
"#;

/// The oracle's shader for the same draw: the attribute as red.
struct OracleShader;

impl Shader for OracleShader {
    type Vertex = [f32; 5];
    type Varyings = [f32; 1];
    fn vertex(&self, v: &[f32; 5]) -> (Vec4, [f32; 1]) {
        (Vec4::new(v[0], v[1], v[2], v[3]), [v[4]])
    }
    fn fragment(&self, quad: &Quad<[f32; 1]>) -> [Vec4; 4] {
        quad.varyings.map(|v| Vec4::new(v[0], 0.0, 0.0, 1.0))
    }
}

/// The oracle's frame of the same triangles, as rgba32float bytes.
fn oracle_frame(vertices: &[[f32; 5]], (w, h): (u32, u32)) -> Vec<u8> {
    let mut target = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    target.clear([0.0; 4]);
    {
        let mut pass = RenderPass::try_new(&mut target, None, RasterConfig::default()).unwrap();
        let pipeline =
            PipelineState { primitive: PrimitiveState::DEFAULT, depth: None, blend: None, blend_constant: [0.0; 4] };
        let indices: Vec<u32> = (0..vertices.len() as u32).collect();
        pass.draw(&pipeline, &OracleShader, vertices, &indices).unwrap();
    }
    target.to_bytes()
}

/// Random triangles on an n.8 grid (so edges run through pixel centres, where the top-left rule
/// decides), some leaving the viewport, with perspective (w from 0.5 to 4) and a varying.
fn triangles(seed: u64, count: usize) -> Vec<[f32; 5]> {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (s >> 33) as f32 / (1u64 << 31) as f32
    };
    let mut out = Vec::new();
    for _ in 0..count * 3 {
        let w = 0.5 + 3.5 * next();
        // Window positions on a grid of half pixels over a 48 x 40 target and a little beyond.
        let x = ((next() * 60.0 - 6.0) * 2.0).floor() / 2.0;
        let y = ((next() * 52.0 - 6.0) * 2.0).floor() / 2.0;
        let ndc = [x / 24.0 - 1.0, 1.0 - y / 20.0];
        out.push([ndc[0] * w, ndc[1] * w, 0.5 * w, w, next() * 4.0 - 1.0]);
    }
    out
}

/// Coverage (the top-left rule on n.8 snapped edges), perspective-correct interpolation and
/// clipping are the oracle's: the adapter's frame of random triangles is the oracle's frame, byte
/// for byte, in a float target where every interpolated bit shows.
#[test]
fn triangles_cover_and_interpolate_exactly_as_the_oracle() {
    let (device, queue) = device();
    for seed in 1..=4 {
        let vertices = triangles(seed, 12);
        let draw = Draw {
            wgsl: PASS_THROUGH,
            vertices: &vertices,
            size: (48, 40),
            format: wgpu::TextureFormat::Rgba32Float,
            bpp: 16,
            primitive: wgpu::PrimitiveState::default(),
            blend: None,
        };
        let ours = draw.run(&device, &queue);
        let oracle = oracle_frame(&vertices, (48, 40));
        let differing = ours.chunks(16).zip(oracle.chunks(16)).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "seed {seed}: {differing} of {} pixels differ from the oracle", 48 * 40);
        assert!(ours.chunks(16).any(|t| t != [0; 16]), "seed {seed}: something was drawn");
    }
}

/// The bytes depend on nothing but the program: not the thread count, not the band height.
#[test]
fn bytes_do_not_depend_on_threads_or_band_height() {
    let vertices = triangles(9, 40);
    let draw = Draw {
        wgsl: PASS_THROUGH,
        vertices: &vertices,
        size: (48, 40),
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        bpp: 4,
        primitive: wgpu::PrimitiveState::default(),
        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
    };
    let reference = {
        let (d, q) = device_with(RasterConfig::try_new(64).unwrap().with_threads(1));
        draw.run(&d, &q)
    };
    assert!(reference.chunks(4).any(|t| t[0] != 0), "something was drawn");
    for (threads, tile) in [(2, 2), (3, 16), (2, 4096)] {
        let (d, q) = device_with(RasterConfig::try_new(tile).unwrap().with_threads(threads));
        assert_eq!(draw.run(&d, &q), reference, "{threads} threads, bands of {tile} rows");
    }
}

/// Culling and `front_facing` follow the snapped area's sign and `FrontFace`, as the oracle's setup.
#[test]
fn culling_and_front_facing_follow_the_winding() {
    let wgsl = r#"
    struct Out { @builtin(position) pos: vec4<f32>, @location(0) v: f32 }
    @vertex fn vs(@location(0) p: vec4<f32>, @location(1) v: f32) -> Out { return Out(p, v); }
    @fragment fn fs(@builtin(front_facing) f: bool) -> @location(0) vec4<f32> {
        return select(vec4<f32>(0.0, 0.0, 1.0, 1.0), vec4<f32>(0.0, 1.0, 0.0, 1.0), f);
    }"#;
    // Counter-clockwise on screen (y up in NDC): front under the default FrontFace::Ccw.
    let ccw = [[-1.0, -1.0, 0.5, 1.0, 0.0], [1.0, -1.0, 0.5, 1.0, 0.0], [-1.0, 1.0, 0.5, 1.0, 0.0]];
    let cw = [ccw[0], ccw[2], ccw[1]];
    let (device, queue) = device();
    let run = |v: &[[f32; 5]], primitive| {
        let draw = Draw {
            wgsl,
            vertices: v,
            size: (8, 8),
            format: wgpu::TextureFormat::Rgba8Unorm,
            bpp: 4,
            primitive,
            blend: None,
        };
        // Pixel (0, 7): inside the triangle, off its diagonal (where the top-left rule decides).
        draw.run(&device, &queue)[4 * 56..4 * 57].to_vec()
    };
    let none = wgpu::PrimitiveState::default();
    let back = wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..none };
    assert_eq!(run(&ccw, none), [0, 255, 0, 255], "front facing");
    assert_eq!(run(&cw, none), [0, 0, 255, 255], "back facing");
    assert_eq!(run(&cw, back), [0, 0, 0, 0], "back faces culled");
    assert_eq!(run(&ccw, back), [0, 255, 0, 255], "front faces kept");
    let cw_front = wgpu::PrimitiveState { front_face: wgpu::FrontFace::Cw, ..none };
    assert_eq!(run(&cw, cw_front), [0, 255, 0, 255], "FrontFace::Cw makes it front");
}

/// `wgsl` drawn over a 16 x 16 `rgba32float` target from vertices `(x, y, z, w, v)`: each pixel's
/// four floats.
fn draw_16_float(wgsl: &str, vertices: &[[f32; 5]]) -> impl Fn(usize, usize) -> [f32; 4] {
    let (device, queue) = device();
    let draw = Draw {
        wgsl,
        vertices,
        size: (16, 16),
        format: wgpu::TextureFormat::Rgba32Float,
        bpp: 16,
        primitive: Default::default(),
        blend: None,
    };
    let bytes = draw.run(&device, &queue);
    move |x, y| {
        let t = &bytes[(y * 16 + x) * 16..][..16];
        std::array::from_fn(|c| f32::from_le_bytes(t[4 * c..4 * c + 4].try_into().unwrap()))
    }
}

/// The screen-space barycentrics of pixel (x, y)'s centre in triangle `v` on a 16 x 16 target, in
/// f64: the weights of vertices 0, 1 and 2.
fn screen_weights(v: &[[f32; 5]; 3], x: usize, y: usize) -> [f64; 3] {
    let (sx, sy) = (x as f64 + 0.5, y as f64 + 0.5);
    let win = |v: [f32; 5]| ((v[0] / v[3] + 1.0) as f64 * 8.0, (1.0 - v[1] / v[3]) as f64 * 8.0);
    let (a, b, c) = (win(v[0]), win(v[1]), win(v[2]));
    let area = (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
    let l1 = ((sx - a.0) * (c.1 - a.1) - (c.0 - a.0) * (sy - a.1)) / area;
    let l2 = ((b.0 - a.0) * (sy - a.1) - (sx - a.0) * (b.1 - a.1)) / area;
    [1.0 - l1 - l2, l1, l2]
}

/// Flat inputs are the provoking (first) vertex's, bit for bit; linear ones are screen-space
/// interpolation, which differs from perspective-correct where w varies.
#[test]
fn flat_and_linear_interpolation() {
    let wgsl = r#"
    struct Out {
        @builtin(position) pos: vec4<f32>,
        @location(0) @interpolate(flat) f: f32,
        @location(1) @interpolate(linear) l: f32,
        @location(2) p: f32,
    }
    @vertex fn vs(@location(0) p: vec4<f32>, @location(1) v: f32) -> Out { return Out(p, v, v, v); }
    @fragment fn fs(i: Out) -> @location(0) vec4<f32> { return vec4<f32>(i.f, i.l, i.p, 1.0); }"#;
    // One triangle over the whole 16 x 16 target, w 1 at the left and 4 at the right.
    let v = [[-1.0, -1.0, 0.5, 1.0, 0.25], [12.0, -4.0, 2.0, 4.0, 1.0], [-1.0, 3.0, 0.5, 1.0, 0.5]];
    let px = draw_16_float(wgsl, &v);
    let mut linear_differs = false;
    for y in 0..16 {
        for x in 0..16 {
            let [f, l, p, _] = px(x, y);
            assert_eq!(f.to_bits(), 0.25f32.to_bits(), "flat at ({x}, {y})");
            // Screen-space barycentrics in f64 for the linear input.
            let [_, l1, l2] = screen_weights(&v, x, y);
            let expected = 0.25 + l1 * 0.75 + l2 * 0.25;
            assert!((f64::from(l) - expected).abs() < 1e-5, "linear at ({x}, {y}): {l} against {expected}");
            linear_differs |= (l - p).abs() > 1e-3;
        }
    }
    assert!(linear_differs, "perspective-correct and linear differ where w varies");
}

/// `@builtin(position)` in the fragment stage is the pixel centre, the depth and the interpolated
/// `1 / w` (WGSL "position" built-in: its w is 1/w of the clip position), here where w varies.
#[test]
fn the_fragment_position_is_the_centre_depth_and_one_over_w() {
    let wgsl = r#"
    struct Out { @builtin(position) pos: vec4<f32>, @location(0) v: f32 }
    @vertex fn vs(@location(0) p: vec4<f32>, @location(1) v: f32) -> Out { return Out(p, v); }
    @fragment fn fs(i: Out) -> @location(0) vec4<f32> { return i.pos; }"#;
    let v = [[-1.0, -1.0, 0.5, 1.0, 0.0], [12.0, -4.0, 2.0, 4.0, 0.0], [-1.0, 3.0, 0.5, 1.0, 0.0]];
    let px = draw_16_float(wgsl, &v);
    for y in 0..16 {
        for x in 0..16 {
            let p = px(x, y);
            assert_eq!((p[0], p[1]), (x as f32 + 0.5, y as f32 + 0.5), "the centre of ({x}, {y})");
            let l = screen_weights(&v, x, y);
            let inv_w: f64 = (0..3).map(|k| l[k] / f64::from(v[k][3])).sum();
            let z: f64 = (0..3).map(|k| l[k] * f64::from(v[k][2] / v[k][3])).sum();
            assert!((f64::from(p[3]) - inv_w).abs() < 1e-5, "1/w at ({x}, {y}): {} against {inv_w}", p[3]);
            assert!((f64::from(p[2]) - z).abs() < 1e-5, "depth at ({x}, {y}): {} against {z}", p[2]);
        }
    }
}
