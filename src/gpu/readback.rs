//! Reading textures back: copies with wgpu's row padding, then the tight rows, for any width.

use super::convert::bytes_per_texel;
use super::{gpu_error, GpuRenderer};
use crate::error::{Error, Result};
use crate::pipeline::target::{ColorTarget, TextureFormat};

/// A texture copy on its way back: the buffer, the tight and padded row sizes in bytes, the rows.
pub(super) struct Readback {
    pub(super) buffer: wgpu::Buffer,
    pub(super) row: u32,
    pub(super) padded: u32,
    pub(super) height: u32,
}

impl GpuRenderer {
    /// Reads mip level 0 of layer `layer` of any 2D texture of this renderer's device back into a
    /// [`ColorTarget`], to diff it with the oracle: the texture needs `COPY_SRC` and one of
    /// skyrast's colour formats (`rgba8unorm`, `rgba8unorm-srgb`, `rgba16float`, `rgba32float`).
    pub fn read_texture(&self, texture: &wgpu::Texture, layer: u32) -> Result<ColorTarget> {
        let format = match texture.format() {
            wgpu::TextureFormat::Rgba8Unorm => TextureFormat::Rgba8Unorm,
            wgpu::TextureFormat::Rgba8UnormSrgb => TextureFormat::Rgba8UnormSrgb,
            wgpu::TextureFormat::Rgba16Float => TextureFormat::Rgba16Float,
            wgpu::TextureFormat::Rgba32Float => TextureFormat::Rgba32Float,
            other => {
                return Err(Error::InvalidArgument(format!(
                    "read_texture: {other:?} is not one of skyrast's colour formats"
                )))
            }
        };
        if !texture.usage().contains(wgpu::TextureUsages::COPY_SRC) {
            return Err(Error::InvalidArgument("read_texture: the texture needs TextureUsages::COPY_SRC".into()));
        }
        if texture.dimension() != wgpu::TextureDimension::D2 || layer >= texture.depth_or_array_layers() {
            return Err(Error::InvalidArgument(format!(
                "read_texture: layer {layer} of a {:?} texture with {} layers",
                texture.dimension(),
                texture.depth_or_array_layers()
            )));
        }
        let (w, h) = (texture.width(), texture.height());
        self.scoped(|| {
            let mut encoder = self.encoder("read texture");
            let copy = self.copy_out(&mut encoder, texture, (0, layer), (w, h), format);
            self.queue.submit([encoder.finish()]);
            ColorTarget::try_from_bytes(w, h, format, &self.take(&copy)?)
        })
    }

    /// Copies mip level 0 of each texture out, submits the encoder, waits, and returns each
    /// texture's texels without wgpu's row padding.
    pub(super) fn read_back(
        &self,
        mut encoder: wgpu::CommandEncoder,
        textures: &[&wgpu::Texture],
        w: u32,
        h: u32,
        format: TextureFormat,
    ) -> Result<Vec<Vec<u8>>> {
        let copies: Vec<Readback> =
            textures.iter().map(|t| self.copy_out(&mut encoder, t, (0, 0), (w, h), format)).collect();
        self.queue.submit([encoder.finish()]);
        copies.iter().map(|c| self.take(c)).collect()
    }

    /// Encodes a copy of `(level, layer)` of `texture` (`w` x `h` texels) into a buffer whose rows
    /// are padded to wgpu's 256-byte alignment.
    pub(super) fn copy_out(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        (level, layer): (u32, u32),
        (w, h): (u32, u32),
        format: TextureFormat,
    ) -> Readback {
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
                mip_level: level,
                origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        Readback { buffer, row, padded, height: h }
    }

    /// A copy's texels without the row padding, once the work writing it was submitted.
    pub(super) fn take(&self, c: &Readback) -> Result<Vec<u8>> {
        let mapped = self.map(&c.buffer)?;
        let mut texels = Vec::with_capacity((c.row * c.height) as usize);
        for y in 0..c.height as usize {
            let start = y * c.padded as usize;
            texels.extend_from_slice(&mapped[start..start + c.row as usize]);
        }
        Ok(texels)
    }

    /// Maps a MAP_READ buffer after the work writing it was submitted, and copies its bytes out.
    pub(super) fn map(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_error(format!("{}: {e}", self.adapter_name())))?;
        rx.recv()
            .map_err(|e| gpu_error(e.to_string()))?
            .map_err(|e| gpu_error(format!("{}: cannot map a readback buffer: {e}", self.adapter_name())))?;
        let bytes = buffer.get_mapped_range(..).map_err(|e| gpu_error(format!("{e:?}")))?.to_vec();
        buffer.unmap();
        Ok(bytes)
    }
}
