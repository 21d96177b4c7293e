//! Textures of the adapter (wgpu semantics): storage of every subresource in its format's own bytes
//! ([`TextureData`]), the formats (`format`), copies at wgpu's byte level (`copy`), views and the
//! shader's sampling of them (`view`, `sample`, with the oracle's rules: docs/DESIGN.md §3, §4).
//!
//! A texture is a list of planes: for each mip level, one per array layer (1D and 2D) or per depth
//! slice (3D), each row-major with rows of texels or of compressed blocks, tightly packed. A new
//! texture is zeros (wgpu's lazy clear reads so). Sampling reads a decoded copy of a plane, built
//! on first use and dropped by any write through `&mut self`.

mod copy;
mod cube_lanes;
mod format;
mod sample;
mod view;

#[cfg(test)]
mod tests_copy;
#[cfg(test)]
mod tests_format;
#[cfg(test)]
mod tests_sample;
#[cfg(test)]
mod tests_view;

use std::sync::OnceLock;

use rayon::prelude::*;
use wgpu::{Extent3d, TextureDimension, TextureFormat};

// The adapter's API: what the device code (render targets, bind groups, format features) calls.
pub(crate) use copy::check_buffer_copy_layout;
pub(crate) use format::{
    decode_color, decode_depth, decode_texel, encode_color, encode_depth, encode_uint, format_info, is_integer,
    FormatInfo, SampleKind,
};
pub(crate) use view::{BoundView, ViewDesc};

/// One plane: a layer or depth slice of one mip level.
#[derive(Debug)]
struct Plane {
    /// The level's size in texels (not rounded up to blocks).
    width: u32,
    height: u32,
    bytes: Vec<u8>,
    /// The texels as four bit patterns each (`format::decode_texel`), filled on first sample. Empty
    /// when the allocation failed: reads then give zeros rather than abort.
    decoded: OnceLock<Vec<[u32; 4]>>,
    /// The same through the format's sRGB or linear twin, for views that reinterpret it.
    decoded_twin: OnceLock<Vec<[u32; 4]>>,
}

/// A wgpu texture's contents.
#[derive(Debug)]
pub(crate) struct TextureData {
    dimension: TextureDimension,
    size: Extent3d,
    mip_level_count: u32,
    format: TextureFormat,
    view_formats: Vec<TextureFormat>,
    info: FormatInfo,
    planes: Vec<Plane>,
    /// Index of each level's first plane, and the plane count last.
    first_plane: Vec<usize>,
}

/// Checks `desc` as wgpu-core does for what this module relies on; the format's info.
fn check_descriptor(desc: &wgpu::TextureDescriptor<'_>) -> Result<FormatInfo, String> {
    let name = desc.label.unwrap_or("");
    let format = desc.format;
    let info = format_info(format).ok_or_else(|| format!("texture `{name}`: format {format:?} is not supported"))?;
    let s = desc.size;
    if s.width == 0 || s.height == 0 || s.depth_or_array_layers == 0 {
        return Err(format!(
            "texture `{name}`: size {}x{}x{} has a zero side",
            s.width, s.height, s.depth_or_array_layers
        ));
    }
    if desc.sample_count != 1 {
        return Err(format!("texture `{name}`: sample count {} (multisampling is not supported)", desc.sample_count));
    }
    let dim = desc.dimension;
    if dim == TextureDimension::D1 && (s.height != 1 || s.depth_or_array_layers != 1) {
        return Err(format!("texture `{name}`: a 1D texture must be {}x1x1", s.width));
    }
    if dim != TextureDimension::D2 && (format::is_depth(format) || info.is_compressed()) {
        return Err(format!("texture `{name}`: format {format:?} needs a 2D texture, not {dim:?}"));
    }
    let max = s.max_mips(dim);
    if desc.mip_level_count == 0 || desc.mip_level_count > max {
        return Err(format!("texture `{name}`: {} mip levels, the size allows 1..={max}", desc.mip_level_count));
    }
    let (bw, bh) = info.block;
    if !s.width.is_multiple_of(bw) || !s.height.is_multiple_of(bh) {
        return Err(format!(
            "texture `{name}`: size {}x{} is not a multiple of {format:?}'s {bw}x{bh} blocks",
            s.width, s.height
        ));
    }
    Ok(info)
}

/// The planes of `desc`: (level, width, height, count), sizes in texels.
fn plane_layout(desc: &wgpu::TextureDescriptor<'_>) -> impl Iterator<Item = (u32, u32, u32, u32)> {
    let (size, dimension) = (desc.size, desc.dimension);
    (0..desc.mip_level_count).map(move |mip| {
        let e = size.mip_level_size(mip, dimension);
        (mip, e.width, e.height, e.depth_or_array_layers)
    })
}

/// Bytes of one `width` x `height` plane of a format with `info` (whole blocks).
fn plane_bytes(info: &FormatInfo, width: u32, height: u32) -> Option<u64> {
    let (bw, bh) = info.block;
    u64::from(width.div_ceil(bw)).checked_mul(u64::from(height.div_ceil(bh)))?.checked_mul(u64::from(info.block_bytes))
}

impl TextureData {
    /// The bytes a texture of `desc` stores (every level, layer and slice), or `None` for an
    /// unsupported format or a size that overflows: for the memory budget, before allocating. The
    /// decoded copies sampling builds can add up to [`decoded_byte_size`](Self::decoded_byte_size).
    pub(crate) fn byte_size(desc: &wgpu::TextureDescriptor<'_>) -> Option<u64> {
        let info = format_info(desc.format)?;
        plane_layout(desc)
            .try_fold(0u64, |sum, (_, w, h, n)| sum.checked_add(plane_bytes(&info, w, h)?.checked_mul(u64::from(n))?))
    }

    /// The most bytes the decoded copies of a texture of `desc` can take (16 a texel).
    pub(crate) fn decoded_byte_size(desc: &wgpu::TextureDescriptor<'_>) -> Option<u64> {
        plane_layout(desc).try_fold(0u64, |sum, (_, w, h, n)| {
            sum.checked_add(u64::from(w).checked_mul(u64::from(h))?.checked_mul(u64::from(n))?.checked_mul(16)?)
        })
    }

    /// A zeroed texture as `desc` describes it, allocated fallibly (a texture too large for memory is
    /// an error, not an abort).
    pub(crate) fn new(desc: &wgpu::TextureDescriptor<'_>) -> Result<Self, String> {
        let info = check_descriptor(desc)?;
        let name = desc.label.unwrap_or("");
        let total = Self::byte_size(desc).ok_or_else(|| format!("texture `{name}`: its size overflows"))?;
        let oom = || format!("texture `{name}`: out of memory for {total} bytes");
        let mut planes = Vec::new();
        let mut first_plane = Vec::new();
        for (_, width, height, count) in plane_layout(desc) {
            first_plane.push(planes.len());
            let n = usize::try_from(plane_bytes(&info, width, height).ok_or_else(oom)?).map_err(|_| oom())?;
            for _ in 0..count {
                let mut bytes = Vec::new();
                bytes.try_reserve_exact(n).map_err(|_| oom())?;
                bytes.resize(n, 0);
                planes.try_reserve(1).map_err(|_| oom())?;
                planes.push(Plane { width, height, bytes, decoded: OnceLock::new(), decoded_twin: OnceLock::new() });
            }
        }
        first_plane.push(planes.len());
        Ok(Self {
            dimension: desc.dimension,
            size: desc.size,
            mip_level_count: desc.mip_level_count,
            format: desc.format,
            view_formats: desc.view_formats.to_vec(),
            info,
            planes,
            first_plane,
        })
    }

    pub(crate) fn format(&self) -> TextureFormat {
        self.format
    }
    pub(crate) fn format_info(&self) -> FormatInfo {
        self.info
    }
    pub(crate) fn dimension(&self) -> TextureDimension {
        self.dimension
    }
    /// Level 0's size as created.
    pub(crate) fn size(&self) -> Extent3d {
        self.size
    }
    pub(crate) fn mip_level_count(&self) -> u32 {
        self.mip_level_count
    }
    /// Array layers (1 for 1D and 3D textures).
    pub(crate) fn array_layer_count(&self) -> u32 {
        match self.dimension {
            TextureDimension::D2 => self.size.depth_or_array_layers,
            _ => 1,
        }
    }
    /// The formats views may take besides the texture's own.
    pub(crate) fn view_formats(&self) -> &[TextureFormat] {
        &self.view_formats
    }

    /// Level `mip`'s size in texels (depth for 3D, layers for 2D), `None` past the last level.
    pub(crate) fn mip_size(&self, mip: u32) -> Option<Extent3d> {
        (mip < self.mip_level_count).then(|| self.size.mip_level_size(mip, self.dimension))
    }

    /// Bytes of one row of texels or blocks of level `mip`.
    pub(crate) fn row_bytes(&self, mip: u32) -> usize {
        let w = self.mip_size(mip).map_or(0, |e| e.width);
        w.div_ceil(self.info.block.0) as usize * self.info.block_bytes as usize
    }

    /// The index of plane `z` (layer or slice) of level `mip`.
    fn plane_index(&self, mip: u32, z: u32) -> Option<usize> {
        let m = mip as usize;
        let (first, end) = (*self.first_plane.get(m)?, *self.first_plane.get(m + 1)?);
        let i = first.checked_add(z as usize)?;
        (i < end).then_some(i)
    }

    /// The bytes of level `mip`, layer or slice `z`, as stored (empty when out of range).
    pub(crate) fn subresource(&self, mip: u32, z: u32) -> &[u8] {
        self.plane_index(mip, z).map_or(&[], |i| &self.planes[i].bytes)
    }

    /// The bytes of level `mip`, layer or slice `z`, for the rasterizer to write (empty when out of
    /// range); drops that plane's decoded copy.
    pub(crate) fn subresource_mut(&mut self, mip: u32, z: u32) -> &mut [u8] {
        match self.plane_index(mip, z) {
            Some(i) => {
                let p = &mut self.planes[i];
                p.decoded.take();
                p.decoded_twin.take();
                &mut p.bytes
            }
            None => &mut [],
        }
    }

    /// Fills level `mip`, layer or slice `z` with one texel's bytes `texel`.
    fn fill(&mut self, mip: u32, z: u32, texel: &[u8]) {
        if texel.is_empty() {
            return;
        }
        let bytes = self.subresource_mut(mip, z);
        let len = bytes.len() / texel.len() * texel.len();
        // A block of whole texels (about 64 KiB) filled first, then copied over the rest by the
        // pass's threads: a clear is memory-bound work the draws' threads would otherwise wait on.
        let block = ((1 << 16) / texel.len()).max(1) * texel.len();
        let (head, rest) = bytes[..len].split_at_mut(block.min(len));
        let Some(first) = head.get_mut(..texel.len()) else { return };
        first.copy_from_slice(texel);
        // Doubling copies of whole texels: a few large memcpys instead of one small one per texel.
        let mut done = texel.len();
        while done < head.len() {
            let n = done.min(head.len() - done);
            head.copy_within(..n, done);
            done += n;
        }
        rest.par_chunks_mut(block).for_each(|chunk| chunk.copy_from_slice(&head[..chunk.len()]));
    }

    /// A render pass's clear of a colour attachment: `color` (wgpu's f64 colour) encoded as the
    /// format stores it; integer formats take each value converted to u32 or i32 (saturating).
    pub(crate) fn clear_color(&mut self, mip: u32, z: u32, color: wgpu::Color) {
        let v = [color.r, color.g, color.b, color.a];
        let mut texel = vec![0u8; self.info.block_bytes as usize];
        match self.info.sample {
            SampleKind::Uint => encode_uint(self.format, v.map(|c| c as u32), &mut texel),
            SampleKind::Sint => encode_uint(self.format, v.map(|c| c as i32 as u32), &mut texel),
            _ => encode_color(self.format, v.map(|c| c as f32), &mut texel),
        }
        self.fill(mip, z, &texel);
    }

    /// A clear of an integer colour attachment with `value` (each truncated to the channel).
    #[cfg(test)]
    pub(crate) fn clear_uint(&mut self, mip: u32, z: u32, value: [u32; 4]) {
        let mut texel = vec![0u8; self.info.block_bytes as usize];
        encode_uint(self.format, value, &mut texel);
        self.fill(mip, z, &texel);
    }

    /// A clear of a depth attachment with `depth`.
    pub(crate) fn clear_depth(&mut self, mip: u32, z: u32, depth: f32) {
        let mut texel = vec![0u8; self.info.block_bytes as usize];
        encode_depth(self.format, depth, &mut texel);
        self.fill(mip, z, &texel);
    }

    /// Plane `z` of level `mip` decoded as `format` (the texture's, or its sRGB or linear twin a
    /// view reads it as): row-major, the level's width x height texels as bit patterns, built on
    /// first use; empty when out of range, out of memory, or `format` is neither.
    pub(crate) fn decoded(&self, format: TextureFormat, mip: u32, z: u32) -> &[[u32; 4]] {
        let Some(p) = self.plane_index(mip, z).map(|i| &self.planes[i]) else { return &[] };
        let cache = if format == self.format {
            &p.decoded
        } else if format.remove_srgb_suffix() == self.format.remove_srgb_suffix() {
            &p.decoded_twin
        } else {
            return &[];
        };
        cache.get_or_init(|| decode_plane(format, &self.info, p).unwrap_or_default())
    }
}

/// Every texel of `plane`, or `None` when memory runs out.
fn decode_plane(format: TextureFormat, info: &FormatInfo, plane: &Plane) -> Option<Vec<[u32; 4]>> {
    let (w, h) = (plane.width as usize, plane.height as usize);
    let n = w.checked_mul(h)?;
    let mut out: Vec<[u32; 4]> = Vec::new();
    out.try_reserve_exact(n).ok()?;
    match format::encoding(format) {
        None => {
            let size = info.block_bytes as usize;
            out.extend(plane.bytes.chunks_exact(size).take(n).map(|b| format::decode_texel(format, b)));
        }
        Some(format::Block::Oracle(encoding)) => {
            let mut texels: Vec<[f32; 4]> = Vec::new();
            texels.try_reserve_exact(n).ok()?;
            if plane.bytes.len() as u64 != encoding.image_bytes(plane.width, plane.height) {
                return None;
            }
            encoding.decode_into(&plane.bytes, plane.width, plane.height, &mut texels);
            out.extend(texels.iter().map(|t| t.map(f32::to_bits)));
        }
        Some(kind) => {
            out.resize(n, [0; 4]);
            let (bw, bh) = (info.block.0 as usize, info.block.1 as usize);
            let cols = w.div_ceil(bw);
            let mut texels = [[0.0f32; 4]; 16];
            for (k, block) in plane.bytes.chunks_exact(info.block_bytes as usize).enumerate() {
                format::decode_signed_block(kind, block, &mut texels);
                let (x0, y0) = ((k % cols) * bw, (k / cols) * bh);
                for (i, t) in texels.iter().enumerate() {
                    let (x, y) = (x0 + i % bw, y0 + i / bw);
                    if x < w && y < h {
                        out[y * w + x] = t.map(f32::to_bits);
                    }
                }
            }
        }
    }
    out.resize(n, [0; 4]);
    Some(out)
}
