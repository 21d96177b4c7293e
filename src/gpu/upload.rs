//! Uploads: meshes, uniform buffers, samplers, textures and cube maps with every mip level, and
//! render attachments.

use wgpu::util::DeviceExt;

use super::convert::bytes_per_texel;
use super::GpuRenderer;
use crate::cube::{CubeFace, CubeTexture};
use crate::pipeline::target::TextureFormat;
use crate::texture::sampler::Sampler;
use crate::texture::Texture2D;

/// A mesh's vertex and index buffers, uploaded once per frame (or once for a benchmark's frames).
#[derive(Clone)]
pub(super) struct MeshBuffers {
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    pub(super) count: u32,
}

impl MeshBuffers {
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, query: Option<(&wgpu::QuerySet, u32)>) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        if let Some((set, index)) = query {
            pass.begin_pipeline_statistics_query(set, index);
        }
        pass.draw_indexed(0..self.count, 0, 0..1);
        if query.is_some() {
            pass.end_pipeline_statistics_query();
        }
    }
}

pub(super) fn floats_to_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

pub(super) fn u32s_to_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

impl GpuRenderer {
    /// A mesh as `object.wgsl` reads it (position, normal, uv; 32 bytes a vertex). The sky's shader
    /// reads the first 12 bytes only, through its own stride.
    pub(super) fn upload_mesh(&self, vertices: &[crate::render::material::MeshVertex], indices: &[u32]) -> MeshBuffers {
        let floats: Vec<f32> = vertices
            .iter()
            .flat_map(|v| {
                let (p, n) = (v.position, v.normal);
                [p.x, p.y, p.z, n.x, n.y, n.z, v.uv[0], v.uv[1]]
            })
            .collect();
        MeshBuffers {
            vertices: self.buffer(&floats_to_bytes(&floats), wgpu::BufferUsages::VERTEX),
            indices: self.buffer(&u32s_to_bytes(indices), wgpu::BufferUsages::INDEX),
            count: indices.len() as u32,
        }
    }

    /// A `w` x `h` render attachment with `extra` usages.
    pub(super) fn target(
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

    pub(super) fn buffer(&self, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    }

    pub(super) fn uniforms(&self, block: &impl bytemuck::NoUninit) -> wgpu::Buffer {
        self.buffer(bytemuck::bytes_of(block), wgpu::BufferUsages::UNIFORM)
    }

    pub(super) fn sampler(&self, s: &Sampler) -> wgpu::Sampler {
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

    /// Uploads mip level `level` of array layer `layer` (`w` x `h` texels, as `format` stores them).
    pub(super) fn write_level(
        &self,
        texture: &wgpu::Texture,
        (level, layer): (usize, u32),
        (w, h): (u32, u32),
        format: TextureFormat,
        bytes: &[u8],
    ) {
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: level as u32,
                origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * bytes_per_texel(format)),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    }

    pub(super) fn sampled_texture(
        &self,
        label: &str,
        w: u32,
        h: u32,
        layers: u32,
        levels: u32,
        format: TextureFormat,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: layers },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: format.into(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    }

    /// A cube texture with every mip level, uploaded as the format stores it.
    pub(super) fn upload_cube(&self, cube: &CubeTexture) -> wgpu::TextureView {
        let base = cube.base();
        let format = base.format();
        let texture = self.sampled_texture("cube", base.size(), base.size(), 6, cube.level_count() as u32, format);
        for level in 0..cube.level_count() {
            let map = cube.level(level);
            let n = map.size();
            for face in CubeFace::ALL {
                self.write_level(&texture, (level, face.index() as u32), (n, n), format, &map.face_bytes(face));
            }
        }
        texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::Cube),
            ..Default::default()
        })
    }

    /// A 2D texture with every mip level.
    pub(super) fn upload_texture(&self, t: &Texture2D) -> wgpu::TextureView {
        let texture = self.sampled_texture("texture", t.width(), t.height(), 1, t.level_count() as u32, t.format());
        for level in 0..t.level_count() {
            let (w, h, texels) = t.level_texels(level);
            self.write_level(
                &texture,
                (level, 0),
                (w, h),
                t.format(),
                &crate::pipeline::target::texels_to_bytes(t.format(), texels),
            );
        }
        texture.create_view(&Default::default())
    }
}
