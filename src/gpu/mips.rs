//! Cube-map mip chains on the GPU: every level from the one above by `mip.wgsl` (the CPU's 2x2 box
//! rule, docs/DESIGN.md §3.5), and a way to read a chain back to check it.

use super::readback::Readback;
use super::upload::u32s_to_bytes;
use super::GpuRenderer;
use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::{Error, Result};
use crate::pipeline::target::{ColorTarget, TextureFormat};
use crate::texture::mip_count;
use crate::texture::sampler::FilterMode;
use crate::texture::sampler::Sampler;

/// A 2D view of one face at one mip level.
pub(super) fn face_view(texture: &wgpu::Texture, face: CubeFace, level: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("cube face"),
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_mip_level: level,
        mip_level_count: Some(1),
        base_array_layer: face.index() as u32,
        array_layer_count: Some(1),
        ..Default::default()
    })
}

impl GpuRenderer {
    /// A cube texture of `levels` levels that can be rendered into, face by face and level by level.
    pub(super) fn renderable_cube(
        &self,
        label: &str,
        size: u32,
        levels: u32,
        format: TextureFormat,
        extra: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: format.into(),
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | extra,
            view_formats: &[],
        })
    }

    /// Levels 1..`levels` of every face from the level above, by `mip.wgsl` (the CPU's box rule).
    pub(super) fn encode_mips(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        levels: u32,
        format: TextureFormat,
    ) {
        let pipeline = self.mip_pipeline(format);
        let nearest = self.sampler(&Sampler::new(FilterMode::Nearest, Default::default()));
        for level in 1..levels {
            // The level above as a cube of its own: no overlap with the level being written.
            let source = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("mip source"),
                dimension: Some(wgpu::TextureViewDimension::Cube),
                base_mip_level: level - 1,
                mip_level_count: Some(1),
                ..Default::default()
            });
            for face in CubeFace::ALL {
                let uniforms =
                    self.buffer(&u32s_to_bytes(&[face.index() as u32, 0, 0, 0]), wgpu::BufferUsages::UNIFORM);
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("mip source"),
                    layout: &self.layouts.mip,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&source) },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&nearest) },
                        wgpu::BindGroupEntry { binding: 2, resource: uniforms.as_entire_binding() },
                    ],
                });
                let target = face_view(texture, face, level);
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("mip level"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &target,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
    }

    /// The mip chain the GPU builds for a cube map (as dynamic environments get theirs): `base`
    /// uploaded, levels 1.. rendered by `mip.wgsl`, every level read back. `levels` counts as in
    /// [`CubeTexture::new`] (0 = the full chain), whose CPU chain this must equal. `base` must be in a
    /// renderable format (`rgba8unorm`, `rgba8unorm-srgb` or `rgba16float`).
    ///
    /// Not on wgpu's GL backend, which cannot copy out of a cube texture (wgpu-hal 30 logs "Not
    /// implemented yet: cubemap texture copy to buffer" and copies nothing); there the chains are
    /// checked through the frames that sample them.
    pub fn cube_mips(&self, base: &CubeMap, levels: u32) -> Result<CubeTexture> {
        let format = base.format();
        if format == TextureFormat::Rgba32Float {
            return Err(Error::GpuUnsupported("rgba32float cube maps cannot be rendered into here".into()));
        }
        if self.info.backend == wgpu::Backend::Gl {
            return Err(Error::GpuUnsupported(format!(
                "{}: wgpu's GL backend cannot copy out of cube textures",
                self.adapter_name()
            )));
        }
        self.scoped(|| {
            let size = base.size();
            let levels = mip_count(levels, size, size);
            let usage = wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC;
            let texture = self.renderable_cube("mip chain", size, levels, format, usage);
            for face in CubeFace::ALL {
                self.write_level(&texture, (0, face.index() as u32), (size, size), format, &base.face_bytes(face));
            }
            let mut encoder = self.encoder("mip chain");
            self.encode_mips(&mut encoder, &texture, levels, format);
            let copies: Vec<Vec<Readback>> = (0..levels)
                .map(|level| {
                    let n = (size >> level).max(1);
                    (0..6).map(|face| self.copy_out(&mut encoder, &texture, (level, face), (n, n), format)).collect()
                })
                .collect();
            self.queue.submit([encoder.finish()]);
            let mut maps = Vec::with_capacity(copies.len());
            for faces in &copies {
                let n = faces[0].height;
                let texels: Vec<Vec<[f32; 4]>> = faces
                    .iter()
                    .map(|c| ColorTarget::try_from_bytes(n, n, format, &self.take(c)?).map(ColorTarget::into_texels))
                    .collect::<Result<_>>()?;
                maps.push(CubeMap::from_face_texels(n, format, texels.try_into().expect("six faces")));
            }
            CubeTexture::from_levels(maps)
        })
    }
}
