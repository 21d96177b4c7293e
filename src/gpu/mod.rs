//! The wgpu renderer (feature `gpu`): the same [`Scene`]s on a GPU, so a driver can be diffed against
//! the CPU oracle. One scene model: the draw order comes from [`Scene::draw_order`], the pipeline
//! state converts into wgpu's one to one (`convert.rs`), and the WGSL beside this file mirrors the CPU
//! shaders term for term (`sky.wgsl`, `object.wgsl`).
//!
//! Headless: no window or surface. The adapter comes from `WGPU_BACKEND` (e.g. `vulkan`, `gl`) when
//! set, any otherwise; `WGPU_ADAPTER_NAME` picks one by name. Readback removes wgpu's row padding
//! for any width. Not yet on the GPU path: textures, dynamic environments, point-light shadows and
//! cube baking; scenes using them are refused with an error saying which.

mod convert;

use std::borrow::Cow;

use wgpu::util::DeviceExt;

use crate::cube::{CubeFace, CubeTexture};
use crate::error::{Error, Result};
use crate::frame::DrawItem;
use crate::light::LightKind;
use crate::material::MaterialKind;
use crate::mesh::Mesh;
use crate::sampler::Sampler;
use crate::scene::{Object, Scene};
use crate::state::PipelineState;
use crate::target::{ColorTarget, TextureFormat};
use crate::view::View;

use convert::bytes_per_texel;

/// The most lights `object.wgsl` takes.
pub const MAX_GPU_LIGHTS: usize = 8;

fn gpu_error(message: impl Into<String>) -> Error {
    Error::Gpu(message.into())
}

/// A headless wgpu device.
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
}

impl GpuRenderer {
    /// Opens the adapter `WGPU_BACKEND` / `WGPU_ADAPTER_NAME` select (any, without them).
    pub fn new() -> Result<Self> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None))
            .map_err(|e| gpu_error(format!("no GPU adapter: {e}")))?;
        Self::open(adapter)
    }

    /// Opens the first adapter of `backends` (e.g. `wgpu::Backends::GL`).
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| gpu_error(format!("no {backends:?} adapter: {e}")))?;
        Self::open(adapter)
    }

    fn open(adapter: wgpu::Adapter) -> Result<Self> {
        let info = adapter.get_info();
        let features = adapter.features() & wgpu::Features::FLOAT32_FILTERABLE;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("skyrast"),
            required_features: features,
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| gpu_error(format!("{} ({:?}): cannot open a device: {e}", info.name, info.backend)))?;
        if info.backend == wgpu::Backend::Gl {
            enable_seamless_cube_maps(&device);
        }
        Ok(Self { device, queue, info })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    #[must_use]
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// Renders the frame the scene's camera sees, and reads it back.
    pub fn render(&self, scene: &Scene) -> Result<ColorTarget> {
        check_supported(scene)?;
        if scene.sky.as_ref().is_some_and(|s| s.cube.base().format() == TextureFormat::Rgba32Float)
            && !self.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
        {
            return Err(gpu_error(format!(
                "{}: rgba32float cube maps need FLOAT32_FILTERABLE, not supported by this adapter",
                self.adapter_name()
            )));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.render_unchecked(scene);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_error(format!("{}: {e}", self.adapter_name())));
        }
        result
    }

    fn render_unchecked(&self, scene: &Scene) -> Result<ColorTarget> {
        let (w, h) = (scene.width, scene.height);
        let view = View::from_camera(&scene.camera, w, h);
        let format = scene.format;
        let color = self.target("colour target", w, h, format.into(), wgpu::TextureUsages::COPY_SRC);
        let depth = self.target("depth", w, h, wgpu::TextureFormat::Depth32Float, wgpu::TextureUsages::empty());
        let color_view = color.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());

        // The sky's cube (also the environment of reflective objects), or a 1x1 stand-in.
        let (env_view, env_sampler) = match &scene.sky {
            Some(sky) => (self.upload_cube(&sky.cube), self.sampler(&sky.sampler)),
            None => {
                let one = CubeTexture::new(
                    crate::cube::CubeMap::try_from_fn(1, TextureFormat::Rgba8Unorm, |_, _, _| [0.0; 4])?,
                    1,
                );
                (
                    self.upload_cube(&one),
                    self.sampler(&Sampler::new(crate::cube::FilterMode::Nearest, Default::default())),
                )
            }
        };

        let sky_module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sky.wgsl"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(include_str!("sky.wgsl"))),
        });
        let object_module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("object.wgsl"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(include_str!("object.wgsl"))),
        });

        // Everything a draw needs, created before the pass borrows it.
        struct Draw {
            pipeline: wgpu::RenderPipeline,
            bind_group: wgpu::BindGroup,
            vertices: wgpu::Buffer,
            indices: wgpu::Buffer,
            index_count: u32,
            blend_constant: [f32; 4],
        }
        let mut draws = Vec::new();
        for item in scene.draw_order(&view, None) {
            let draw = match item {
                DrawItem::Sky => {
                    let sky = scene.sky.as_ref().expect("the draw order has a sky only when the scene does");
                    let mesh = Mesh::sky_box();
                    let pipeline = self.pipeline(&sky_module, &sky.pipeline, format, 12, SKY_ATTRIBUTES);
                    let uniforms = self.buffer(
                        &floats_to_bytes(&view.sky_view_projection.to_cols_array()),
                        wgpu::BufferUsages::UNIFORM,
                    );
                    let bind_group = self.bind_group(&pipeline, &uniforms, &env_view, &env_sampler);
                    let vertices: Vec<f32> = mesh.positions.iter().flat_map(|p| p.to_array()).collect();
                    Draw {
                        pipeline,
                        bind_group,
                        vertices: self.buffer(&floats_to_bytes(&vertices), wgpu::BufferUsages::VERTEX),
                        indices: self.buffer(&u32s_to_bytes(&mesh.indices), wgpu::BufferUsages::INDEX),
                        index_count: mesh.indices.len() as u32,
                        blend_constant: [0.0; 4],
                    }
                }
                DrawItem::Object(i) => {
                    let ob = &scene.objects[i];
                    let pipeline = self.pipeline(&object_module, &ob.pipeline, format, 32, OBJECT_ATTRIBUTES);
                    let uniforms =
                        self.buffer(&floats_to_bytes(&object_uniforms(scene, &view, ob)), wgpu::BufferUsages::UNIFORM);
                    let bind_group = self.bind_group(&pipeline, &uniforms, &env_view, &env_sampler);
                    let vertices: Vec<f32> = ob
                        .vertices
                        .iter()
                        .flat_map(|v| {
                            let (p, n) = (v.position, v.normal);
                            [p.x, p.y, p.z, n.x, n.y, n.z, v.uv[0], v.uv[1]]
                        })
                        .collect();
                    Draw {
                        pipeline,
                        bind_group,
                        vertices: self.buffer(&floats_to_bytes(&vertices), wgpu::BufferUsages::VERTEX),
                        indices: self.buffer(&u32s_to_bytes(&ob.indices), wgpu::BufferUsages::INDEX),
                        index_count: ob.indices.len() as u32,
                        blend_constant: ob.pipeline.blend_constant,
                    }
                }
            };
            draws.push(draw);
        }

        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        {
            let c = scene.clear_color;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("colour passes"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: c[0] as f64,
                            g: c[1] as f64,
                            b: c[2] as f64,
                            a: c[3] as f64,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(scene.depth_clear),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            for d in &draws {
                pass.set_pipeline(&d.pipeline);
                pass.set_bind_group(0, &d.bind_group, &[]);
                let k = d.blend_constant;
                pass.set_blend_constant(wgpu::Color { r: k[0] as f64, g: k[1] as f64, b: k[2] as f64, a: k[3] as f64 });
                pass.set_vertex_buffer(0, d.vertices.slice(..));
                pass.set_index_buffer(d.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..d.index_count, 0, 0..1);
            }
        }
        let bytes = self.read_back(encoder, &color, w, h, format)?;
        ColorTarget::try_from_bytes(w, h, format, &bytes)
    }

    /// A `w` x `h` render attachment with `extra` usages.
    fn target(
        &self,
        label: &str,
        w: u32,
        h: u32,
        format: wgpu::TextureFormat,
        extra: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | extra,
            view_formats: &[],
        })
    }

    fn buffer(&self, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    }

    fn sampler(&self, s: &Sampler) -> wgpu::Sampler {
        self.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sampler"),
            address_mode_u: s.address_mode_u.into(),
            address_mode_v: s.address_mode_v.into(),
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: s.mag_filter.into(),
            min_filter: s.min_filter.into(),
            mipmap_filter: s.mipmap_filter.into(),
            lod_min_clamp: s.lod_min_clamp,
            lod_max_clamp: s.lod_max_clamp,
            ..Default::default()
        })
    }

    /// A cube texture with every mip level, uploaded as the format stores it.
    fn upload_cube(&self, cube: &CubeTexture) -> wgpu::TextureView {
        let base = cube.base();
        let format = base.format();
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("cube"),
            size: wgpu::Extent3d { width: base.size(), height: base.size(), depth_or_array_layers: 6 },
            mip_level_count: cube.level_count() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: format.into(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for level in 0..cube.level_count() {
            let map = cube.level(level);
            let n = map.size();
            for face in CubeFace::ALL {
                let texels = map.face_texels(face);
                let bytes = crate::target::texels_to_bytes(format, texels);
                self.queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: level as u32,
                        origin: wgpu::Origin3d { x: 0, y: 0, z: face.index() as u32 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    &bytes,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(n * bytes_per_texel(format)),
                        rows_per_image: Some(n),
                    },
                    wgpu::Extent3d { width: n, height: n, depth_or_array_layers: 1 },
                );
            }
        }
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    }

    fn pipeline(
        &self,
        module: &wgpu::ShaderModule,
        state: &PipelineState,
        format: TextureFormat,
        stride: u64,
        attributes: &[wgpu::VertexAttribute],
    ) -> wgpu::RenderPipeline {
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pipeline"),
            layout: None,
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: stride,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: state.primitive.front_face.into(),
                cull_mode: state.primitive.cull_mode.into(),
                unclipped_depth: state.primitive.unclipped_depth,
                ..Default::default()
            },
            depth_stencil: Some(match state.depth {
                Some(d) => wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(d.depth_write_enabled),
                    depth_compare: Some(d.depth_compare.into()),
                    stencil: Default::default(),
                    bias: Default::default(),
                },
                // No depth state: no test and no write, as on the CPU.
                None => wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: Default::default(),
                    bias: Default::default(),
                },
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: format.into(),
                    blend: state.blend.map(Into::into),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    fn bind_group(
        &self,
        pipeline: &wgpu::RenderPipeline,
        uniforms: &wgpu::Buffer,
        env: &wgpu::TextureView,
        sampler: &wgpu::Sampler,
    ) -> wgpu::BindGroup {
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(env) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(sampler) },
            ],
        })
    }

    /// Copies the target into a buffer (rows padded to wgpu's 256-byte alignment), waits, and returns
    /// the texels without the padding.
    fn read_back(
        &self,
        mut encoder: wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        w: u32,
        h: u32,
        format: TextureFormat,
    ) -> Result<Vec<u8>> {
        let row = w * bytes_per_texel(format);
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_error(format!("{}: {e}", self.adapter_name())))?;
        rx.recv()
            .map_err(|e| gpu_error(e.to_string()))?
            .map_err(|e| gpu_error(format!("{}: cannot map the readback buffer: {e}", self.adapter_name())))?;
        let mapped = buffer.get_mapped_range(..).map_err(|e| gpu_error(format!("{e:?}")))?;
        let mut out = Vec::with_capacity((row * h) as usize);
        for y in 0..h as usize {
            let start = y * padded as usize;
            out.extend_from_slice(&mapped[start..start + row as usize]);
        }
        Ok(out)
    }
}

/// wgpu 30's GL backend never enables `GL_TEXTURE_CUBE_MAP_SEAMLESS` on desktop GL, so drivers such
/// as llvmpipe filter each cube face clamped to its own edge: seams of up to ~90 levels at face edges
/// that the oracle (and Vulkan, where seamless filtering is the only behaviour) does not have. Found
/// by diffing against the oracle; turned on here through wgpu-hal's GL context.
#[cfg(all(unix, not(target_vendor = "apple")))]
fn enable_seamless_cube_maps(device: &wgpu::Device) {
    use glow::HasContext;
    // SAFETY: the hal device is used only to reach its GL context, under the context's lock, to set
    // one piece of global sampling state wgpu does not track; no wgpu object is touched.
    unsafe {
        if let Some(hal) = device.as_hal::<wgpu::hal::api::Gles>() {
            let gl = hal.context().lock();
            gl.enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
        }
    }
}

#[cfg(not(all(unix, not(target_vendor = "apple"))))]
fn enable_seamless_cube_maps(_: &wgpu::Device) {}

const SKY_ATTRIBUTES: &[wgpu::VertexAttribute] = &wgpu::vertex_attr_array![0 => Float32x3];
const OBJECT_ATTRIBUTES: &[wgpu::VertexAttribute] =
    &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];

/// Refuses what the GPU path does not render yet, naming it.
fn check_supported(scene: &Scene) -> Result<()> {
    for ob in &scene.objects {
        if ob.material.texture.is_some() {
            return Err(gpu_error(format!("{}: textured materials are not on the GPU path yet", ob.name)));
        }
        if ob.dynamic_env.is_some() {
            return Err(gpu_error(format!("{}: dynamic environments are not on the GPU path yet", ob.name)));
        }
    }
    if scene.lights.iter().any(|l| l.shadow_map_size > 0) {
        return Err(gpu_error("point-light shadows are not on the GPU path yet"));
    }
    if scene.lights.len() > MAX_GPU_LIGHTS {
        return Err(gpu_error(format!("{} lights: the GPU path takes at most {MAX_GPU_LIGHTS}", scene.lights.len())));
    }
    Ok(())
}

/// `object.wgsl`'s `Object` uniform block, as floats in declaration order.
fn object_uniforms(scene: &Scene, view: &View, ob: &Object) -> Vec<f32> {
    let m = &ob.material;
    let normal_matrix = crate::material::normal_matrix(ob.world);
    let mut u = Vec::with_capacity(64 * 3 / 4 + 24 + MAX_GPU_LIGHTS * 12);
    u.extend(ob.world.to_cols_array());
    u.extend(view.view_projection.to_cols_array());
    u.extend(normal_matrix.to_cols_array());
    u.extend(m.color);
    u.extend([view.eye.x, view.eye.y, view.eye.z, 1.0]);
    u.extend([scene.ambient[0], scene.ambient[1], scene.ambient[2], 0.0]);
    u.extend([m.tint[0], m.tint[1], m.tint[2], 1.0]);
    let kind = match m.kind {
        MaterialKind::Unlit => 0.0,
        MaterialKind::Lit => 1.0,
        MaterialKind::Reflective => 2.0,
    };
    u.extend([kind, m.specular, m.shininess as f32, m.fresnel.unwrap_or(-1.0)]);
    u.extend([scene.lights.len() as f32, 0.0, 0.0, 0.0]);
    for k in 0..MAX_GPU_LIGHTS {
        match scene.lights.get(k) {
            Some(l) => {
                let (kind, v) = match l.kind {
                    LightKind::Directional { direction } => (0.0, direction),
                    LightKind::Point { position } => (1.0, position),
                };
                u.extend([kind, 0.0, 0.0, 0.0]);
                u.extend([v.x, v.y, v.z, 0.0]);
                u.extend([l.color[0], l.color[1], l.color[2], l.intensity]);
            }
            None => u.extend([0.0; 12]),
        }
    }
    u
}

fn floats_to_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn u32s_to_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}
