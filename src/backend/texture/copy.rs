//! Copies at wgpu's byte level: buffer (or `queue.write_texture` data) to texture, texture to
//! buffer, texture to texture. Validation follows wgpu-core's `validate_texture_copy_range` and
//! `validate_linear_texture_data`: the copy within the level's physical (block-rounded) size,
//! origin and size multiples of the block, depth formats whole subresources only, `bytes_per_row`
//! and `rows_per_image` (in blocks for compressed formats) at least the copy's and given where more
//! than one row or image is copied, the data long enough. `depth24plus` cannot be copied (wgpu).

use rayon::prelude::*;
use wgpu::{Extent3d, Origin3d, TexelCopyBufferLayout, TextureAspect, TextureFormat};

use super::format::is_depth;
use super::TextureData;

/// A checked copy region: in blocks, planes and bytes.
struct Region {
    /// First block column and row, first plane (layer or slice).
    x: usize,
    y: usize,
    z: u32,
    /// Blocks per row, rows, planes.
    height_blocks: usize,
    depth: u32,
    /// Bytes of one row of the copy.
    row_bytes: usize,
}

/// Where each row of a copy lies in linear (buffer) memory, checked against `len` bytes.
struct Linear {
    offset: u64,
    row_stride: u64,
    image_stride: u64,
}

/// Checks that the aspect and format can be copied.
fn check_aspect(format: TextureFormat, aspect: TextureAspect) -> Result<(), String> {
    if format == TextureFormat::Depth24Plus {
        return Err("depth24plus cannot be copied (wgpu forbids copies of its texels)".into());
    }
    match aspect {
        TextureAspect::All => Ok(()),
        TextureAspect::DepthOnly if is_depth(format) => Ok(()),
        _ => Err(format!("aspect {aspect:?} does not exist in {format:?}")),
    }
}

impl TextureData {
    /// Checks a copy of `size` at `origin` of level `mip` (wgpu-core's `validate_texture_copy_range`).
    fn region(&self, mip: u32, origin: Origin3d, size: Extent3d) -> Result<Region, String> {
        let e = self.mip_size(mip).ok_or_else(|| format!("mip level {mip} of {} levels", self.mip_level_count))?;
        let phys = e.physical_size(self.format);
        let (bw, bh) = self.info.block;
        let exact = is_depth(self.format);
        let check = |axis: &str, start: u32, len: u32, full: u32, exact: bool| {
            if exact && (start != 0 || len != full) {
                Err(format!("{:?} copies whole levels only: {axis} {start}+{len} of {full}", self.format))
            } else if start > full || full - start < len {
                Err(format!("copy {axis} {start}+{len} overruns the level's {full}"))
            } else {
                Ok(())
            }
        };
        check("x", origin.x, size.width, phys.width, exact)?;
        check("y", origin.y, size.height, phys.height, exact)?;
        check("z", origin.z, size.depth_or_array_layers, phys.depth_or_array_layers, false)?;
        if !origin.x.is_multiple_of(bw) || !origin.y.is_multiple_of(bh) {
            return Err(format!("copy origin ({}, {}) is not on a {bw}x{bh} block", origin.x, origin.y));
        }
        if !size.width.is_multiple_of(bw) || !size.height.is_multiple_of(bh) {
            return Err(format!("copy size {}x{} is not whole {bw}x{bh} blocks", size.width, size.height));
        }
        let width_blocks = (size.width / bw) as usize;
        Ok(Region {
            x: (origin.x / bw) as usize,
            y: (origin.y / bh) as usize,
            z: origin.z,
            height_blocks: (size.height / bh) as usize,
            depth: size.depth_or_array_layers,
            row_bytes: width_blocks * self.info.block_bytes as usize,
        })
    }

    /// Checks `layout` for `region` over `len` bytes of linear memory (wgpu-core's
    /// `validate_linear_texture_data`).
    fn linear(&self, layout: &TexelCopyBufferLayout, r: &Region, len: usize) -> Result<Linear, String> {
        let dense = r.row_bytes as u64;
        let row_stride = match layout.bytes_per_row {
            Some(b) if u64::from(b) >= dense => u64::from(b),
            Some(b) => return Err(format!("bytes_per_row {b} is less than the copy's {dense}")),
            None if r.depth > 1 || r.height_blocks > 1 => {
                return Err("bytes_per_row must be given for a copy of more than one row".into())
            }
            None => dense,
        };
        let rows = r.height_blocks as u64;
        let image_rows = match layout.rows_per_image {
            Some(n) if u64::from(n) >= rows => u64::from(n),
            Some(n) => return Err(format!("rows_per_image {n} is less than the copy's {rows}")),
            None if r.depth > 1 => return Err("rows_per_image must be given for a copy of more than one image".into()),
            None => rows,
        };
        let overflow = || "the copy's byte size overflows".to_string();
        let image_dense = match rows.checked_sub(1) {
            Some(k) => k.checked_mul(row_stride).and_then(|b| b.checked_add(dense)).ok_or_else(overflow)?,
            None => 0,
        };
        let image_stride = row_stride.checked_mul(image_rows).ok_or_else(overflow)?;
        let bytes = match u64::from(r.depth).checked_sub(1) {
            None => 0,
            Some(k) => k.checked_mul(image_stride).and_then(|b| b.checked_add(image_dense)).ok_or_else(overflow)?,
        };
        let len = len as u64;
        if layout.offset > len || bytes > len - layout.offset {
            return Err(format!("the copy needs {bytes} bytes from offset {}, the data has {len}", layout.offset));
        }
        Ok(Linear { offset: layout.offset, row_stride, image_stride })
    }

    /// `queue.write_texture` / `copy_buffer_to_texture`: `size` texels of `data` laid out as `layout`
    /// into level `mip` at `origin`. The command encoder's extra rules (`bytes_per_row` a multiple
    /// of 256, the offset of the block size) are [`check_buffer_copy_layout`]'s.
    pub(crate) fn write(
        &mut self,
        mip: u32,
        origin: Origin3d,
        aspect: TextureAspect,
        data: &[u8],
        layout: TexelCopyBufferLayout,
        size: Extent3d,
    ) -> Result<(), String> {
        check_aspect(self.format, aspect)?;
        let r = self.region(mip, origin, size)?;
        let l = self.linear(&layout, &r, data.len())?;
        let pitch = self.row_bytes(mip);
        let block = self.info.block_bytes as usize;
        for k in 0..r.depth {
            let plane = self.subresource_mut(mip, r.z + k);
            for row in 0..r.height_blocks {
                // In range: `linear` checked the source, `region` the destination.
                let src = (l.offset + u64::from(k) * l.image_stride + row as u64 * l.row_stride) as usize;
                let dst = (r.y + row) * pitch + r.x * block;
                plane[dst..dst + r.row_bytes].copy_from_slice(&data[src..src + r.row_bytes]);
            }
        }
        Ok(())
    }

    /// `copy_texture_to_buffer`: `size` texels of level `mip` at `origin` into `out` laid out as
    /// `layout` (bytes between rows and images are left as they are).
    pub(crate) fn read(
        &self,
        mip: u32,
        origin: Origin3d,
        aspect: TextureAspect,
        size: Extent3d,
        layout: TexelCopyBufferLayout,
        out: &mut [u8],
    ) -> Result<(), String> {
        check_aspect(self.format, aspect)?;
        let r = self.region(mip, origin, size)?;
        let l = self.linear(&layout, &r, out.len())?;
        let pitch = self.row_bytes(mip);
        let block = self.info.block_bytes as usize;
        if r.row_bytes == 0 {
            // Nothing to copy (and a zero row stride, which `par_chunks_mut` refuses).
            return Ok(());
        }
        for k in 0..r.depth {
            let plane = self.subresource(mip, r.z + k);
            // Rows in parallel (a readback is memory-bound; the pass's threads are idle here): row
            // `row` is the image's chunk `row` of `row_stride` bytes, its first `row_bytes` written
            // (`linear` checked that they fit).
            let image = (l.offset + u64::from(k) * l.image_stride) as usize;
            out[image..].par_chunks_mut(l.row_stride as usize).take(r.height_blocks).enumerate().for_each(
                |(row, dst)| {
                    let src = (r.y + row) * pitch + r.x * block;
                    dst[..r.row_bytes].copy_from_slice(&plane[src..src + r.row_bytes]);
                },
            );
        }
        Ok(())
    }

    /// `copy_texture_to_texture` from `src` (level `src_mip` at `src_origin`) into this texture:
    /// formats equal up to sRGB, the region block-aligned and inside both levels. A copy within one
    /// texture is [`copy_within`](Self::copy_within).
    pub(crate) fn copy_from(
        &mut self,
        dst_mip: u32,
        dst_origin: Origin3d,
        src: &TextureData,
        src_mip: u32,
        src_origin: Origin3d,
        size: Extent3d,
    ) -> Result<(), String> {
        let bytes = src.gather_for_copy(self.format, src_mip, src_origin, size)?;
        self.scatter_copy(dst_mip, dst_origin, size, &bytes)
    }

    /// A copy between two regions of this one texture (wgpu allows distinct subresources).
    pub(crate) fn copy_within(
        &mut self,
        dst_mip: u32,
        dst_origin: Origin3d,
        src_mip: u32,
        src_origin: Origin3d,
        size: Extent3d,
    ) -> Result<(), String> {
        let bytes = self.gather_for_copy(self.format, src_mip, src_origin, size)?;
        self.scatter_copy(dst_mip, dst_origin, size, &bytes)
    }

    /// The source side of a texture-to-texture copy, tightly packed.
    fn gather_for_copy(
        &self,
        dst_format: TextureFormat,
        mip: u32,
        origin: Origin3d,
        size: Extent3d,
    ) -> Result<Vec<u8>, String> {
        if self.format.remove_srgb_suffix() != dst_format.remove_srgb_suffix() {
            return Err(format!("copy from {:?} to {dst_format:?}: the formats must match", self.format));
        }
        let r = self.region(mip, origin, size)?;
        let n = r.row_bytes * r.height_blocks * r.depth as usize;
        let mut out = Vec::new();
        out.try_reserve_exact(n).map_err(|_| format!("out of memory for a {n}-byte copy"))?;
        let pitch = self.row_bytes(mip);
        let block = self.info.block_bytes as usize;
        for k in 0..r.depth {
            let plane = self.subresource(mip, r.z + k);
            for row in 0..r.height_blocks {
                let src = (r.y + row) * pitch + r.x * block;
                out.extend_from_slice(&plane[src..src + r.row_bytes]);
            }
        }
        Ok(out)
    }

    /// The destination side of a texture-to-texture copy from tightly packed `bytes`.
    fn scatter_copy(&mut self, mip: u32, origin: Origin3d, size: Extent3d, bytes: &[u8]) -> Result<(), String> {
        let r = self.region(mip, origin, size)?;
        let pitch = self.row_bytes(mip);
        let block = self.info.block_bytes as usize;
        let mut rows = bytes.chunks_exact(r.row_bytes.max(1));
        for k in 0..r.depth {
            let plane = self.subresource_mut(mip, r.z + k);
            for row in 0..r.height_blocks {
                let dst = (r.y + row) * pitch + r.x * block;
                let Some(src) = rows.next() else { return Ok(()) };
                plane[dst..dst + r.row_bytes].copy_from_slice(src);
            }
        }
        Ok(())
    }
}

/// The command encoder's rules for buffer copies beyond [`TextureData::write`]'s: `bytes_per_row`
/// a multiple of 256 and the offset a multiple of the texel block's bytes (wgpu-core's
/// `validate_texture_buffer_copy`; `queue.write_texture` has neither).
pub(crate) fn check_buffer_copy_layout(format: TextureFormat, layout: &TexelCopyBufferLayout) -> Result<(), String> {
    let block = super::format_info(format).map_or(1, |i| i.block_bytes);
    if layout.bytes_per_row.is_some_and(|b| b % wgpu::COPY_BYTES_PER_ROW_ALIGNMENT != 0) {
        return Err(format!(
            "bytes_per_row {} is not a multiple of {}",
            layout.bytes_per_row.unwrap_or(0),
            wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
        ));
    }
    if !layout.offset.is_multiple_of(u64::from(block)) {
        return Err(format!("buffer offset {} is not a multiple of the {block}-byte texel block", layout.offset));
    }
    Ok(())
}
