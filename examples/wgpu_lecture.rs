//! The skybox lecture as an ordinary wgpu program with its own WGSL (`wgpu_lecture.wgsl`): a mirror
//! sphere reflecting a procedural cube map, a lit cube, and the sky box drawn last. Nothing here uses
//! skyrast's renderer, so it runs on any adapter: lavapipe, llvmpipe, a GPU, or skyrast's own.
//!
//! ```sh
//! cargo run --release --example wgpu_lecture -- [--adapter skyrast|vulkan|gl] [--frames N]
//!     [--width W --height H] [-o out.png] [--frame K]
//! ```

use std::f32::consts::TAU;
use std::process::exit;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

const FACE_SIZE: u32 = 128;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Position, normal and colour: nine floats per vertex.
const VERTEX_FLOATS: usize = 9;

/// Prints `message` and exits with code 2: for bad arguments, a missing adapter and device errors.
fn fail(message: impl std::fmt::Display) -> ! {
    eprintln!("wgpu_lecture: {message}");
    exit(2)
}

struct Args {
    adapter: String,
    frames: Option<u32>,
    frame: u32,
    width: u32,
    height: u32,
    output: String,
}

fn parse_args() -> Args {
    let mut args = Args {
        adapter: "skyrast".into(),
        frames: None,
        frame: 0,
        width: 1024,
        height: 768,
        output: "wgpu_lecture.png".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| fail(format!("{flag} needs a value")));
        let number = |v: String, min: u32, max: u32| match v.parse::<u32>() {
            Ok(n) if (min..=max).contains(&n) => n,
            _ => fail(format!("{flag} takes a whole number from {min} to {max}, not {v:?}")),
        };
        match flag.as_str() {
            "--adapter" => args.adapter = value(),
            "--frames" => args.frames = Some(number(value(), 1, 100_000)),
            "--frame" => args.frame = number(value(), 0, u32::MAX),
            "--width" => args.width = number(value(), 1, 16384),
            "--height" => args.height = number(value(), 1, 16384),
            "-o" | "--output" => args.output = value(),
            _ => fail(format!(
                "unknown argument {flag:?}; usage: wgpu_lecture [--adapter skyrast|vulkan|gl] [--frames N] \
                 [--width W --height H] [-o out.png] [--frame K]"
            )),
        }
    }
    if !matches!(args.adapter.as_str(), "skyrast" | "vulkan" | "gl") {
        fail(format!("--adapter is skyrast, vulkan or gl, not {:?}", args.adapter));
    }
    args
}

/// skyrast as a wgpu adapter: an instance whose one adapter is the CPU rasterizer.
fn skyrast_instance() -> wgpu::Instance {
    skyrast::backend::instance()
}

fn native_instance(backends: wgpu::Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

/// wgpu's GL backend leaves `GL_TEXTURE_CUBE_MAP_SEAMLESS` off on desktop GL, so drivers such as
/// llvmpipe filter each face clamped to its own edges: seams along every cube edge, in the sky and in
/// the reflection. A program that wants the cube map filtered as Vulkan, D3D and WebGPU filter it
/// turns it on through wgpu-hal's GL context.
#[cfg(all(unix, not(target_vendor = "apple")))]
fn enable_seamless_cube_maps(device: &wgpu::Device) {
    use glow::HasContext;
    // SAFETY: the hal device is used only to reach its GL context, under the context's lock, to set
    // one piece of global sampling state wgpu does not track.
    unsafe {
        if let Some(hal) = device.as_hal::<wgpu::hal::api::Gles>() {
            hal.context().lock().enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
        }
    }
}

#[cfg(not(all(unix, not(target_vendor = "apple"))))]
fn enable_seamless_cube_maps(_: &wgpu::Device) {}

// --- The procedural cube map -------------------------------------------------------------------

fn srgb_encode(linear: f32) -> u8 {
    let l = linear.clamp(0.0, 1.0);
    let s = if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round() as u8
}

fn srgb_decode(code: u8) -> f32 {
    let s = f32::from(code) / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// The world direction through point (s, t) in [0, 1]^2 of `face` (0..6 = +X, -X, +Y, -Y, +Z, -Z):
/// the inverse of the cube lookup's face table (Vulkan's, which wgpu's backends share).
fn face_direction(face: usize, s: f32, t: f32) -> Vec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
    .normalize()
}

/// The sky in direction `d`, linear RGB: a blue gradient above the horizon with the sun, a
/// checkered ground below, each face tinted its own colour so that a misplaced face shows.
fn sky_color(face: usize, d: Vec3, sun: Vec3) -> Vec3 {
    let horizon = Vec3::new(0.70, 0.80, 0.90);
    let color = if d.y >= 0.0 {
        let sky = horizon.lerp(Vec3::new(0.05, 0.20, 0.65), d.y.sqrt());
        let glow = Vec3::new(0.8, 0.5, 0.2) * d.dot(sun).max(0.0).powf(200.0);
        // The sun's disc, about 7 degrees wide.
        if d.dot(sun) > 0.998 {
            Vec3::new(1.0, 0.95, 0.8)
        } else {
            sky + glow
        }
    } else {
        // The ground plane one unit below the centre, in 1x1 squares, fading into haze at the horizon.
        let (x, z) = (d.x / -d.y, d.z / -d.y);
        let dark = (x.floor() + z.floor()).rem_euclid(2.0) == 0.0;
        let ground = if dark { Vec3::new(0.10, 0.16, 0.05) } else { Vec3::new(0.35, 0.30, 0.18) };
        ground.lerp(horizon * 0.6, (d.y * 6.0).exp())
    };
    const TINTS: [Vec3; 6] = [
        Vec3::new(1.0, 0.8, 0.8), // +X red
        Vec3::new(0.8, 1.0, 0.8), // -X green
        Vec3::new(1.0, 1.0, 1.0), // +Y white
        Vec3::new(1.0, 0.8, 1.0), // -Y magenta
        Vec3::new(0.8, 0.8, 1.0), // +Z blue
        Vec3::new(1.0, 1.0, 0.7), // -Z yellow
    ];
    (color * TINTS[face]).min(Vec3::ONE)
}

/// Every mip level of the six faces as sRGB bytes, level 0 first, each level's faces in layer
/// order. Levels are 2x2 box averages of the one above, on linear values (sRGB bytes are not linear).
fn cube_mips(sun: Vec3) -> Vec<Vec<u8>> {
    let mut linear: Vec<Vec3> = Vec::new();
    // Level 0 averages 4x4 samples per texel, so that the checker's edges are smooth.
    let n = FACE_SIZE as f32;
    for face in 0..6 {
        for j in 0..FACE_SIZE {
            for i in 0..FACE_SIZE {
                let sum: Vec3 = (0..16)
                    .map(|k| {
                        let (s, t) = (
                            (i as f32 + (k % 4) as f32 / 4.0 + 0.125) / n,
                            (j as f32 + (k / 4) as f32 / 4.0 + 0.125) / n,
                        );
                        sky_color(face, face_direction(face, s, t), sun)
                    })
                    .sum();
                linear.push(sum / 16.0);
            }
        }
    }
    let encode = |texels: &[Vec3]| -> Vec<u8> {
        texels.iter().flat_map(|c| [srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 255]).collect()
    };
    let mut levels = vec![encode(&linear)];
    let mut size = FACE_SIZE;
    while size > 1 {
        // Average what the level above holds, as a GPU would sample it: its stored sRGB bytes.
        let above: Vec<Vec3> = levels
            .last()
            .unwrap()
            .chunks(4)
            .map(|t| Vec3::new(srgb_decode(t[0]), srgb_decode(t[1]), srgb_decode(t[2])))
            .collect();
        let half = size / 2;
        let at = |face: u32, i: u32, j: u32| above[((face * size + j) * size + i) as usize];
        linear = (0..6 * half * half)
            .map(|k| {
                let (face, j, i) = (k / (half * half), k / half % half, k % half);
                let (a, b) = (at(face, 2 * i, 2 * j), at(face, 2 * i + 1, 2 * j));
                let (c, d) = (at(face, 2 * i, 2 * j + 1), at(face, 2 * i + 1, 2 * j + 1));
                ((a + b) + (c + d)) * 0.25
            })
            .collect();
        levels.push(encode(&linear));
        size = half;
    }
    levels
}

// --- Meshes ----------------------------------------------------------------------------------

/// A UV sphere of `radius` at `center`, wound counter-clockwise seen from outside.
fn sphere(center: Vec3, radius: f32, rings: u16, segments: u16) -> (Vec<f32>, Vec<u16>) {
    let mut vertices = Vec::new();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * f32::from(r) / f32::from(rings);
        for s in 0..=segments {
            let phi = TAU * f32::from(s) / f32::from(segments);
            let n = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            vertices.extend_from_slice(&(center + n * radius).to_array());
            vertices.extend_from_slice(&n.to_array());
            vertices.extend_from_slice(&[1.0, 1.0, 1.0]);
        }
    }
    let mut indices = Vec::new();
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (r * row + s, (r + 1) * row + s, (r + 1) * row + s + 1, r * row + s + 1);
            // The first ring's and the last ring's quads are triangles: skip the degenerate half.
            if r != rings - 1 {
                indices.extend_from_slice(&[a, b, c]);
            }
            if r != 0 {
                indices.extend_from_slice(&[a, c, d]);
            }
        }
    }
    (vertices, indices)
}

/// A box of half size 1 through `model`, four vertices per face, wound counter-clockwise seen from
/// outside; each vertex coloured by its corner (the RGB cube).
fn cube(model: Mat4) -> (Vec<f32>, Vec<u16>) {
    let (mut vertices, mut indices) = (Vec::new(), Vec::new());
    for n in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z] {
        // u x v = n, so corners in the order (-u-v), (+u-v), (+u+v), (-u+v) turn counter-clockwise.
        let v = if n.y == 0.0 { Vec3::Y } else { Vec3::Z };
        let u = v.cross(n);
        let base = (vertices.len() / VERTEX_FLOATS) as u16;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let corner = n + u * a + v * b;
            vertices.extend_from_slice(&model.transform_point3(corner).to_array());
            vertices.extend_from_slice(&model.transform_vector3(n).normalize().to_array());
            vertices.extend_from_slice(&(corner * 0.5 + 0.5).to_array());
        }
        indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    (vertices, indices)
}

/// The positions alone: the sky box's vertices are directions, with no normal or colour.
fn positions(vertices: &[f32]) -> Vec<f32> {
    vertices.chunks(VERTEX_FLOATS).flat_map(|v| v[..3].to_vec()).collect()
}

fn bytes(floats: &[f32]) -> Vec<u8> {
    floats.iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn index_bytes(indices: &[u16]) -> Vec<u8> {
    indices.iter().flat_map(|i| i.to_le_bytes()).collect()
}

struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

fn mesh(device: &wgpu::Device, label: &str, vertices: &[f32], indices: &[u16]) -> Mesh {
    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
    };
    Mesh {
        vertices: buffer(&bytes(vertices), wgpu::BufferUsages::VERTEX),
        indices: buffer(&index_bytes(indices), wgpu::BufferUsages::INDEX),
        count: indices.len() as u32,
    }
}

// --- The program -----------------------------------------------------------------------------

fn main() {
    let args = parse_args();
    let instance = match args.adapter.as_str() {
        "vulkan" => native_instance(wgpu::Backends::VULKAN),
        "gl" => native_instance(wgpu::Backends::GL),
        _ => skyrast_instance(),
    };
    let frames: Vec<u32> = match args.frames {
        None => vec![args.frame],
        Some(n) => (0..n).collect(),
    };
    let (mut images, times) =
        run(&instance, &args.adapter, args.width, args.height, &frames).unwrap_or_else(|e| fail(e));
    let pixels = images.pop().unwrap_or_default();
    image::save_buffer(&args.output, &pixels, args.width, args.height, image::ColorType::Rgba8)
        .unwrap_or_else(|e| fail(format!("{}: {e}", args.output)));
    if args.frames.is_some() {
        let mut times = times;
        times.sort_by(f64::total_cmp);
        let median = if times.len() % 2 == 1 {
            times[times.len() / 2]
        } else {
            (times[times.len() / 2 - 1] + times[times.len() / 2]) / 2.0
        };
        println!("app adapter={} frames={} ms_median={median:.2} ms_min={:.2}", args.adapter, times.len(), times[0]);
    }
}

/// Renders `frames` (frame indices: the camera's position on its orbit) at `width` x `height` on
/// `instance`'s first adapter, and returns each frame's RGBA8 pixels (sRGB, top row first) and the
/// milliseconds each took from the uniform write through the readback. Any wgpu error, reported or
/// uncaptured, is an `Err` naming it. Everything but the frames themselves is made once.
pub fn run(
    instance: &wgpu::Instance,
    name: &str,
    width: u32,
    height: u32,
    frames: &[u32],
) -> Result<(Vec<Vec<u8>>, Vec<f64>), String> {
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
        .map_err(|e| format!("no {name} adapter: {e}"))?;
    let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
    if width.max(height) > limits.max_texture_dimension_2d {
        return Err(format!(
            "{width}x{height} is larger than the adapter's {} pixels",
            limits.max_texture_dimension_2d
        ));
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("wgpu_lecture"),
        required_limits: limits,
        ..Default::default()
    }))
    .map_err(|e| format!("cannot open a device on {}: {e}", adapter.get_info().name))?;
    if adapter.get_info().backend == wgpu::Backend::Gl {
        enable_seamless_cube_maps(&device);
    }
    // A validation error is a bug, in this program or in the adapter: every frame checks for one.
    let errors = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = errors.clone();
    device.on_uncaptured_error(Arc::new(move |e| {
        sink.lock().unwrap_or_else(PoisonError::into_inner).push(e.to_string())
    }));
    let check = || -> Result<(), String> {
        let errors = errors.lock().unwrap_or_else(PoisonError::into_inner);
        match errors.first() {
            Some(e) => Err(format!("wgpu error: {e}")),
            None => Ok(()),
        }
    };

    // The cube map: one 2D texture with six layers, viewed as a cube.
    let sun = Vec3::new(0.4, 0.25, -1.0).normalize();
    let levels = cube_mips(sun);
    let sky_texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("sky"),
        size: wgpu::Extent3d { width: FACE_SIZE, height: FACE_SIZE, depth_or_array_layers: 6 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: COLOR_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, texels) in levels.iter().enumerate() {
        let size = FACE_SIZE >> level;
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &sky_texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * size), rows_per_image: Some(size) },
            wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
        );
    }
    let sky_view = sky_texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("sky"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..Default::default() // clamp-to-edge on every axis
    });

    // The uniforms: view, projection, eye and sun, as the WGSL's `Camera`.
    let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("camera"),
        size: 4 * (16 + 16 + 4 + 4),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let entry = |binding, visibility, ty| wgpu::BindGroupLayoutEntry { binding, visibility, ty, count: None };
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("camera and sky"),
        entries: &[
            entry(
                0,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
                wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            ),
            entry(
                1,
                wgpu::ShaderStages::FRAGMENT,
                wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::Cube,
                    multisampled: false,
                },
            ),
            entry(2, wgpu::ShaderStages::FRAGMENT, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
        ],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("camera and sky"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: camera_buffer.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&sky_view) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
        ],
    });

    // The pipelines: two for the objects (one vertex layout, two materials), one for the sky.
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("wgpu_lecture.wgsl"),
        source: wgpu::ShaderSource::Wgsl(include_str!("wgpu_lecture.wgsl").into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("lecture"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let object_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3];
    let sky_attributes = wgpu::vertex_attr_array![0 => Float32x3];
    let pipeline = |vs, fs, attributes: &[wgpu::VertexAttribute], cull, depth_write, compare| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(fs),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    // Every attribute is a vec3<f32>, packed.
                    array_stride: 4 * 3 * attributes.len() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: Some(cull),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(depth_write),
                depth_compare: Some(compare),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets: &[Some(COLOR_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    use wgpu::{CompareFunction, Face};
    let mirror_pipeline =
        pipeline("vs_object", "fs_mirror", &object_attributes, Face::Back, true, CompareFunction::Less);
    let lit_pipeline = pipeline("vs_object", "fs_lit", &object_attributes, Face::Back, true, CompareFunction::Less);
    // The box is wound counter-clockwise seen from outside like any mesh; the camera is inside it
    // and sees its back faces, so the front faces are the ones culled. Depth 1.0 passes LessEqual
    // only where the clear value is left, so the sky fills exactly the pixels no object covered,
    // and drawn last it shades only those. It writes no depth: it is infinitely far.
    let sky_pipeline = pipeline("vs_sky", "fs_sky", &sky_attributes, Face::Front, false, CompareFunction::LessEqual);

    let (sphere_vertices, sphere_indices) = sphere(Vec3::ZERO, 1.0, 32, 64);
    let sphere_mesh = mesh(&device, "sphere", &sphere_vertices, &sphere_indices);
    let cube_model = Mat4::from_translation(Vec3::new(1.6, -0.55, 1.2))
        * Mat4::from_rotation_y(0.6)
        * Mat4::from_scale(Vec3::splat(0.45));
    let (cube_vertices, cube_indices) = cube(cube_model);
    let cube_mesh = mesh(&device, "cube", &cube_vertices, &cube_indices);
    let (box_vertices, box_indices) = cube(Mat4::IDENTITY);
    let sky_mesh = mesh(&device, "sky box", &positions(&box_vertices), &box_indices);

    // The render target, its depth buffer and the buffer it is read back into, made once.
    let target_texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("target"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = target_texture(COLOR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let color_view = color.create_view(&Default::default());
    let depth_view =
        target_texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT).create_view(&Default::default());
    // A texture-to-buffer copy needs each row to start at a multiple of 256 bytes.
    let row = 4 * width;
    let padded_row = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded_row) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let projection =
        glam::camera::rh::proj::directx::perspective(60f32.to_radians(), width as f32 / height as f32, 0.1, 100.0);

    // One frame: the camera orbits the sphere, 120 frames a turn.
    let render = |frame: u32| -> Result<Vec<u8>, String> {
        let angle = -0.3 + TAU * (frame % 120) as f32 / 120.0;
        let eye = Vec3::new(5.0 * angle.sin(), 1.0, 5.0 * angle.cos());
        let view = glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y);
        let uniforms = [view.to_cols_array(), projection.to_cols_array()].concat();
        let uniforms = [uniforms, eye.extend(1.0).to_array().to_vec(), sun.extend(0.0).to_array().to_vec()].concat();
        queue.write_buffer(&camera_buffer, 0, &bytes(&uniforms));

        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("lecture"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        // Magenta: the sky covers every pixel, so any that shows is a bug.
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: 1.0, g: 0.0, b: 1.0, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_bind_group(0, &bind_group, &[]);
            // Opaque objects first, then the sky where none was drawn.
            for (pipeline, mesh) in
                [(&mirror_pipeline, &sphere_mesh), (&lit_pipeline, &cube_mesh), (&sky_pipeline, &sky_mesh)]
            {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint16);
                pass.draw_indexed(0..mesh.count, 0, 0..1);
            }
        }
        encoder.copy_texture_to_buffer(
            color.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        queue.submit([encoder.finish()]);

        // Map the buffer, wait for the GPU, and drop the padding at the end of each row.
        let (tx, rx) = std::sync::mpsc::channel();
        readback.map_async(wgpu::MapMode::Read, .., move |r| drop(tx.send(r)));
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| format!("device lost: {e}"))?;
        rx.recv().map_err(|e| format!("the map callback never ran: {e}"))?.map_err(|e| format!("cannot map: {e}"))?;
        let pixels = {
            let mapped = readback.get_mapped_range(..).map_err(|e| format!("cannot read: {e:?}"))?;
            let mut pixels = Vec::with_capacity(row as usize * height as usize);
            mapped.chunks(padded_row as usize).for_each(|r| pixels.extend_from_slice(&r[..row as usize]));
            pixels
        };
        readback.unmap();
        check()?;
        Ok(pixels)
    };

    check()?;
    let mut images = Vec::new();
    let mut times = Vec::new();
    for &frame in frames {
        let start = Instant::now();
        images.push(render(frame)?);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    Ok((images, times))
}
