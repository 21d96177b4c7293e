//! Runs functions of the renderer's own WGSL on chosen inputs, so their rules can be tested against
//! the CPU's on exact cases (ties, edges) that frames rarely hit.

use std::borrow::Cow;

use glam::Vec3;
use wgpu::util::DeviceExt;

use super::upload::floats_to_bytes;
use super::{gpu_error, GpuRenderer};
use crate::cube::CubeFace;
use crate::error::{Error, Result};

/// A compute entry point appended to `object.wgsl`: it calls `shadow_texel` once per direction.
/// Bindings 6 and 7 are unused by the render entry points, and an automatic layout takes only what
/// this entry point uses.
const SHADOW_TEXEL_PROBE: &str = "
@group(0) @binding(6) var<storage, read> probe_in: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> probe_out: array<vec4<i32>>;

@compute @workgroup_size(1)
fn probe_shadow_texels(@builtin(global_invocation_id) id: vec3<u32>) {
    let d = probe_in[id.x];
    let t = shadow_texel(d.xyz, d.w);
    probe_out[id.x] = vec4<i32>(t.face, t.i, t.j, 0);
}
";

impl GpuRenderer {
    /// The shadow-cube texel `object.wgsl` reads for each direction from the light, on faces of
    /// `size` texels: what [`crate::cube::nearest_texel`] returns on the CPU. Directions whose major-axis
    /// component is zero have no texel; they may be given but their result means nothing.
    pub fn shadow_texels(&self, dirs: &[Vec3], size: u32) -> Result<Vec<(CubeFace, u32, u32)>> {
        if dirs.is_empty() || dirs.len() > 65_535 || size == 0 || size > 1 << 24 {
            return Err(Error::InvalidArgument(format!(
                "shadow_texels takes 1..=65535 directions and a size in 1..=2^24, got {} and {size}",
                dirs.len()
            )));
        }
        self.scoped(|| {
            let source = format!("{}{SHADOW_TEXEL_PROBE}", super::device::object_wgsl());
            let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("shadow texel probe"),
                source: wgpu::ShaderSource::Wgsl(Cow::Owned(source)),
            });
            let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("shadow texel probe"),
                layout: None,
                module: &module,
                entry_point: Some("probe_shadow_texels"),
                compilation_options: Default::default(),
                cache: None,
            });
            let input: Vec<f32> = dirs.iter().flat_map(|d| [d.x, d.y, d.z, size as f32]).collect();
            let input = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("probe in"),
                contents: &floats_to_bytes(&input),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let bytes = 16 * dirs.len() as u64;
            let output = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe out"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("probe readback"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("probe"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry { binding: 6, resource: input.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 7, resource: output.as_entire_binding() },
                ],
            });
            let mut encoder = self.encoder("shadow texel probe");
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(dirs.len() as u32, 1, 1);
            }
            encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, bytes);
            self.queue.submit([encoder.finish()]);
            let out = self.map(&readback)?;
            out.chunks_exact(16)
                .map(|c| {
                    let v = |k: usize| i32::from_le_bytes(c[4 * k..4 * k + 4].try_into().expect("four bytes"));
                    let face = usize::try_from(v(0)).ok().filter(|&f| f < 6).ok_or_else(|| {
                        gpu_error(format!("{}: shadow_texel gave face {}", self.adapter_name(), v(0)))
                    })?;
                    Ok((CubeFace::from_index(face), v(1).max(0) as u32, v(2).max(0) as u32))
                })
                .collect()
        })
    }
}
