//! KTX 2.0 cube maps (Khronos KTX File Format Specification 2.0). Reading uses the `ktx2` crate's
//! header and level-index types (not its `Reader`: see [`level_of`]), and `ruzstd` for Zstandard
//! supercompression (scheme 2, §3.12 and RFC 8878); writing is here, since no crate writes KTX2:
//! §3 file structure (header, level index, DFD, key/value data, then the levels from the smallest
//! to level 0, §3.9 "mip level alignment": each at a multiple of lcm(texel block size, 4)), with
//! the DFD the crate builds from the format (§3.10, Khronos Data Format Specification 1.3 §5).
//!
//! A cube map is faceCount 6 (§3.4.5), its faces in a level in the order +X -X +Y -Y +Z -Z and not
//! padded (§3.9.4); levelCount 0 means one level and "generate the rest" (§3.4.6).

use std::borrow::Cow;
use std::io::Read;
use std::path::Path;

use super::{charge_levels, check_cube, decode_level, image_error, level_size, split_faces, Container, ContainerInfo};
use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::Result;
use crate::limits::{format_bytes, Budget};
use crate::pipeline::target::TextureFormat;
use crate::texture::blocks::{Encoding, ASTC_FOOTPRINTS};

/// The encoding of a VkFormat value, or `None` for one skyrast does not decode.
fn encoding_of(vk: u32) -> Option<Encoding> {
    Some(match vk {
        37 => Encoding::Rgba8 { srgb: false },
        43 => Encoding::Rgba8 { srgb: true },
        44 => Encoding::Bgra8 { srgb: false },
        50 => Encoding::Bgra8 { srgb: true },
        97 => Encoding::Rgba16Float,
        109 => Encoding::Rgba32Float,
        131 | 132 => Encoding::Bc1 { srgb: vk == 132, alpha: false },
        133 | 134 => Encoding::Bc1 { srgb: vk == 134, alpha: true },
        135 | 136 => Encoding::Bc2 { srgb: vk == 136 },
        137 | 138 => Encoding::Bc3 { srgb: vk == 138 },
        139 => Encoding::Bc4,
        141 => Encoding::Bc5,
        143 | 144 => Encoding::Bc6h { signed: vk == 144 },
        145 | 146 => Encoding::Bc7 { srgb: vk == 146 },
        147 | 148 => Encoding::Etc2Rgb { srgb: vk == 148 },
        149 | 150 => Encoding::Etc2RgbA1 { srgb: vk == 150 },
        151 | 152 => Encoding::Etc2Rgba { srgb: vk == 152 },
        153 => Encoding::EacR11,
        155 => Encoding::EacRg11,
        157..=184 => {
            let (width, height) = ASTC_FOOTPRINTS[((vk - 157) / 2) as usize];
            Encoding::Astc { width, height, srgb: vk.is_multiple_of(2) }
        }
        _ => return None,
    })
}

/// The VkFormat skyrast writes for `format`.
fn vk_format(format: TextureFormat) -> ktx2::Format {
    match format {
        TextureFormat::Rgba8Unorm => ktx2::Format::R8G8B8A8_UNORM,
        TextureFormat::Rgba8UnormSrgb => ktx2::Format::R8G8B8A8_SRGB,
        TextureFormat::Rgba16Float => ktx2::Format::R16G16B16A16_SFLOAT,
        TextureFormat::Rgba32Float => ktx2::Format::R32G32B32A32_SFLOAT,
    }
}

fn header_of(bytes: &[u8], path: &Path) -> Result<ktx2::Header> {
    let head: &[u8; ktx2::Header::LENGTH] =
        bytes.get(..ktx2::Header::LENGTH).and_then(|b| b.try_into().ok()).ok_or_else(|| {
            image_error(path, format!("truncated: a KTX2 header is 80 bytes; the file has {}", bytes.len()))
        })?;
    ktx2::Header::from_bytes(head).map_err(|e| image_error(path, format!("not a KTX2 file: {e}")))
}

/// The header's checks, in the order a user fixes them: a cube, of a supported encoding and size.
pub(super) fn probe(bytes: &[u8], path: &Path) -> Result<ContainerInfo> {
    let h = header_of(bytes, path)?;
    match h.supercompression_scheme {
        None | Some(ktx2::SupercompressionScheme::Zstandard) => {}
        Some(s) => {
            return Err(image_error(
                path,
                format!(
                    "supercompression scheme {s:?} ({}) is not supported; skyrast reads none or Zstandard (2)",
                    s.value()
                ),
            ))
        }
    }
    if h.pixel_depth > 1 {
        return Err(image_error(path, format!("is a 3D texture (pixelDepth {}), not a cube map", h.pixel_depth)));
    }
    if h.layer_count > 1 {
        return Err(image_error(
            path,
            format!("is an array of {} textures (layerCount); skyrast reads one cube map", h.layer_count),
        ));
    }
    if h.face_count != 6 {
        return Err(image_error(
            path,
            format!("is a 2D texture (faceCount {}), not a cube map (faceCount 6)", h.face_count),
        ));
    }
    let encoding =
        match h.format {
            None => return Err(image_error(
                path,
                "has no format (VK_FORMAT_UNDEFINED: Basis Universal or another transcodable payload), which skyrast \
                 does not decode",
            )),
            Some(f) => encoding_of(f.value()).ok_or_else(|| {
                image_error(
                    path,
                    format!(
                        "format {f:?} (VkFormat {}) is not supported: skyrast reads rgba8, bgra8, rgba16float, \
                     rgba32float, BC1-BC5 (unsigned), BC6H, BC7, ETC2, EAC R11/RG11 (unsigned) and ASTC LDR",
                        f.value()
                    ),
                )
            })?,
        };
    let levels = h.level_count.max(1);
    check_cube(path, h.pixel_width, h.pixel_height.max(1), levels)?;
    Ok(ContainerInfo { container: Container::Ktx2, encoding, size: h.pixel_width, levels })
}

/// Reads every level of a KTX2 cube map, charging the decoded chain (and each supercompressed
/// level's decompressed bytes while it is decoded) to `budget` first.
pub(super) fn read(bytes: &[u8], path: &Path, budget: &mut Budget) -> Result<Vec<CubeMap>> {
    let info = probe(bytes, path)?;
    // Charged first: a header claiming huge faces is refused for what it claims, whatever follows.
    charge_levels(&info, budget, path)?;
    let zstd = header_of(bytes, path)?.supercompression_scheme.is_some();
    let mut out = Vec::with_capacity(info.levels as usize);
    for k in 0..info.levels {
        let level = level_of(bytes, k, path)?;
        let size = level_size(info.size, k);
        let need = 6 * info.encoding.image_bytes(size, size);
        let data: Cow<[u8]> = if zstd {
            if level.uncompressed_byte_length != need {
                return Err(image_error(
                    path,
                    format!(
                        "mip level {k} decompresses to {} bytes (uncompressedByteLength); six {size}x{size} faces of \
                         {} need {need}",
                        level.uncompressed_byte_length,
                        info.encoding.name()
                    ),
                ));
            }
            Cow::Owned(unzstd(level.data, need, k, path, budget)?)
        } else {
            Cow::Borrowed(level.data)
        };
        let faces = split_faces(&data, info.encoding, size, k, path)?;
        out.push(decode_level(info.encoding, size, faces)?);
    }
    Ok(out)
}

/// One level's entry of the level index (§3.8) and its bytes. The index is read here rather than
/// by `ktx2::Reader`, whose Data Format Descriptor parser panics on some descriptors (a
/// texelBlockDimension byte of 255) and whose descriptor skyrast does not need: vkFormat says
/// everything the decoders use.
struct Level<'a> {
    data: &'a [u8],
    uncompressed_byte_length: u64,
}

fn level_of<'a>(bytes: &'a [u8], k: u32, path: &Path) -> Result<Level<'a>> {
    let at = ktx2::Header::LENGTH + ktx2::LevelIndex::LENGTH * k as usize;
    let entry: &[u8; ktx2::LevelIndex::LENGTH] = bytes
        .get(at..at + ktx2::LevelIndex::LENGTH)
        .and_then(|b| b.try_into().ok())
        .ok_or_else(|| image_error(path, format!("truncated: the level index ends before mip level {k}")))?;
    let index = ktx2::LevelIndex::from_bytes(entry);
    let end =
        index.byte_offset.checked_add(index.byte_length).filter(|&e| e <= bytes.len() as u64).ok_or_else(|| {
            image_error(
                path,
                format!(
                    "truncated: mip level {k}'s {} bytes at offset {} run past the end of the file ({} bytes)",
                    index.byte_length,
                    index.byte_offset,
                    bytes.len()
                ),
            )
        })?;
    Ok(Level {
        data: &bytes[index.byte_offset as usize..end as usize],
        uncompressed_byte_length: index.uncompressed_byte_length,
    })
}

/// The window a Zstandard frame asks its decoder to keep (RFC 8878 §3.1.1.1.2): the content size for
/// a single-segment frame, else from the window descriptor. `None` when the header is cut short.
fn zstd_window(data: &[u8]) -> Option<u64> {
    let descriptor = *data.get(4)?;
    let single = descriptor & 0x20 != 0;
    if !single {
        let wd = *data.get(5)?;
        let log = 10 + u64::from(wd >> 3);
        return Some((1u64 << log) + ((1u64 << log) / 8) * u64::from(wd & 7));
    }
    let dict_bytes = [0usize, 1, 2, 4][usize::from(descriptor & 3)];
    let at = 5 + dict_bytes;
    let fcs = match descriptor >> 6 {
        0 => u64::from(*data.get(at)?),
        1 => u64::from(u16::from_le_bytes(data.get(at..at + 2)?.try_into().ok()?)) + 256,
        2 => u64::from(u32::from_le_bytes(data.get(at..at + 4)?.try_into().ok()?)),
        _ => u64::from_le_bytes(data.get(at..at + 8)?.try_into().ok()?),
    };
    Some(fcs)
}

/// Decompresses one level, which must come to exactly `need` bytes. The decoder's window is charged
/// to `budget` for the duration and refused when larger than the level can use.
fn unzstd(data: &[u8], need: u64, k: u32, path: &Path, budget: &mut Budget) -> Result<Vec<u8>> {
    let bad = |m: String| image_error(path, format!("mip level {k}: {m}"));
    let window = zstd_window(data).ok_or_else(|| bad("truncated Zstandard frame header".into()))?;
    // An encoder never needs a window beyond the content; libzstd rounds it up to a power of two.
    if window > need.saturating_mul(2).max(1 << 20) {
        return Err(bad(format!(
            "the Zstandard frame asks for a {} window for {} of level data",
            format_bytes(window),
            format_bytes(need)
        )));
    }
    let mut scratch = budget.clone();
    scratch.charge(format!("decompressing mip level {k}"), need.saturating_add(window), path)?;
    crate::limits::ensure_allocatable(need.saturating_add(window), "a Zstandard window")?;
    let decoder = ruzstd::decoding::StreamingDecoder::new(data).map_err(|e| bad(format!("Zstandard: {e}")))?;
    let mut out = crate::limits::try_vec(need as usize, "a decompressed mip level")?;
    decoder.take(need + 1).read_to_end(&mut out).map_err(|e| bad(format!("Zstandard: {e}")))?;
    if out.len() as u64 != need {
        return Err(bad(format!("decompresses to {} bytes; uncompressedByteLength says {need}", out.len())));
    }
    Ok(out)
}

/// Pads `v` with zeros to a multiple of `align`.
fn pad_to(v: &mut Vec<u8>, align: usize) {
    v.resize(v.len().div_ceil(align) * align, 0);
}

/// A KTX2 file of `texture`'s levels, uncompressed, in its format.
pub(super) fn write(texture: &CubeTexture) -> Vec<u8> {
    let base = texture.base();
    let format = base.format();
    let vk = vk_format(format);
    let (basic, type_size) = ktx2::dfd::Basic::from_format(vk).expect("the crate describes the four formats");
    let dfd_block = ktx2::dfd::Block::Basic(basic).to_vec();
    let levels = texture.level_count();
    let index_at = ktx2::Header::LENGTH;
    let dfd_at = index_at + levels * ktx2::LevelIndex::LENGTH;
    let mut tail = Vec::new();
    // §3.10.1: dfdTotalSize, then the blocks.
    tail.extend_from_slice(&((4 + dfd_block.len()) as u32).to_le_bytes());
    tail.extend_from_slice(&dfd_block);
    let dfd_len = tail.len();
    // §3.11.3 recommends KTXwriter; KTXorientation is the default (rd) so it is left out.
    let kvd_at = dfd_at + dfd_len;
    let entry = b"KTXwriter\0skyrast\0";
    tail.extend_from_slice(&(entry.len() as u32).to_le_bytes());
    tail.extend_from_slice(entry);
    pad_to(&mut tail, 4);
    let kvd_len = tail.len() - dfd_len;
    // Levels from the smallest to level 0 (§3.9), each at a multiple of lcm(texel size, 4).
    let texel = match format {
        TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => 4,
        TextureFormat::Rgba16Float => 8,
        TextureFormat::Rgba32Float => 16,
    };
    let mut index = vec![ktx2::LevelIndex { byte_offset: 0, byte_length: 0, uncompressed_byte_length: 0 }; levels];
    let mut file_len = dfd_at + tail.len();
    let mut body = Vec::new();
    for k in (0..levels).rev() {
        let level = texture.level(k);
        let pad = file_len.div_ceil(texel) * texel - file_len;
        body.resize(body.len() + pad, 0);
        file_len += pad;
        let start = file_len;
        for face in CubeFace::ALL {
            body.extend_from_slice(&level.face_bytes(face));
        }
        file_len = dfd_at + tail.len() + body.len();
        let len = (file_len - start) as u64;
        index[k] = ktx2::LevelIndex { byte_offset: start as u64, byte_length: len, uncompressed_byte_length: len };
    }
    let header = ktx2::Header {
        format: Some(vk),
        type_size,
        pixel_width: base.size(),
        pixel_height: base.size(),
        pixel_depth: 0,
        layer_count: 0,
        face_count: 6,
        level_count: levels as u32,
        supercompression_scheme: None,
        index: ktx2::Index {
            dfd_byte_offset: dfd_at as u32,
            dfd_byte_length: dfd_len as u32,
            kvd_byte_offset: kvd_at as u32,
            kvd_byte_length: kvd_len as u32,
            sgd_byte_offset: 0,
            sgd_byte_length: 0,
        },
    };
    let mut out = Vec::with_capacity(file_len);
    out.extend_from_slice(&header.as_bytes());
    for l in &index {
        out.extend_from_slice(&l.as_bytes());
    }
    out.extend_from_slice(&tail);
    out.extend_from_slice(&body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 8878 §3.1.1.1: a frame's window is `1 << (10 + Exponent)` plus Mantissa eighths of it
    /// (Window_Descriptor, after the Frame_Header_Descriptor, unless Single_Segment), or for a
    /// single-segment frame its Frame_Content_Size: 1, 2 (plus 256), 4 or 8 bytes by
    /// Frame_Content_Size_flag, after 0, 1, 2 or 4 bytes of Dictionary_ID. Cut short, none.
    #[test]
    fn the_zstd_window_is_the_frame_headers() {
        let frame = |rest: &[u8]| [&[0x28, 0xb5, 0x2f, 0xfd][..], rest].concat();
        let cases: [(&[u8], Option<u64>); 10] = [
            (&[0x00, 0x00], Some(1024)),
            (&[0x00, (3 << 3) | 5], Some(8192 + 5 * 1024)),
            (&[0x04, (31 << 3) | 7], Some((1 << 41) + 7 * (1 << 38))),
            (&[0x20, 0xab], Some(0xab)),
            (&[0x60, 0x34, 0x12], Some(0x1234 + 256)),
            (&[0xa1, 0x77, 1, 2, 3, 4], Some(0x0403_0201)),
            (&[0xe2, 0x77, 0x77, 1, 2, 3, 4, 5, 6, 7, 8], Some(0x0807_0605_0403_0201)),
            (&[0x23, 9, 9, 9, 9, 0x42], Some(0x42)),
            (&[0x00], None),
            (&[0xa0, 1, 2, 3], None),
        ];
        for (rest, want) in cases {
            assert_eq!(zstd_window(&frame(rest)), want, "{rest:x?}");
        }
    }

    #[test]
    fn every_ldr_astc_footprint_maps_both_ways_of_srgb() {
        assert_eq!(encoding_of(157), Some(Encoding::Astc { width: 4, height: 4, srgb: false }));
        assert_eq!(encoding_of(158), Some(Encoding::Astc { width: 4, height: 4, srgb: true }));
        assert_eq!(encoding_of(171), Some(Encoding::Astc { width: 8, height: 8, srgb: false }));
        assert_eq!(encoding_of(184), Some(Encoding::Astc { width: 12, height: 12, srgb: true }));
        assert_eq!(encoding_of(185), None);
    }

    /// The written descriptor as Khronos Data Format 1.3 §5 and KTX-Software's dfdutils give it:
    /// RGBSDA model, BT.709 primaries, the sRGB or linear transfer, one plane of 4 or 16 bytes, and
    /// per sample its bit offset, length - 1, channel (alpha 15 with the linear bit 0x10 in sRGB;
    /// float and signed bits 0xC0 for floats) and bounds.
    #[test]
    fn written_descriptors_are_the_specification_ones() {
        let dfd = |format| {
            let base = CubeMap::try_from_fn(1, format, |_, _, _| [0.0; 4]).unwrap();
            let file = write(&CubeTexture::from_levels(vec![base]).unwrap());
            let at = u32::from_le_bytes(file[48..52].try_into().unwrap()) as usize;
            let total = u32::from_le_bytes(file[at..at + 4].try_into().unwrap()) as usize;
            file[at..at + total].to_vec()
        };
        let srgb = dfd(TextureFormat::Rgba8UnormSrgb);
        assert_eq!(srgb.len(), 92);
        assert_eq!(&srgb[4..12], &[0, 0, 0, 0, 2, 0, 88, 0]);
        assert_eq!(&srgb[12..24], &[1, 1, 2, 0, 0, 0, 0, 0, 4, 0, 0, 0]);
        for (k, channel) in [0u8, 1, 2, 0x1f].into_iter().enumerate() {
            let s = &srgb[28 + 16 * k..44 + 16 * k];
            assert_eq!(s, &[8 * k as u8, 0, 7, channel, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 0], "sample {k}");
        }
        assert_eq!(dfd(TextureFormat::Rgba8Unorm)[14], 1, "linear transfer");
        let float = dfd(TextureFormat::Rgba32Float);
        assert_eq!(&float[12..24], &[1, 1, 1, 0, 0, 0, 0, 0, 16, 0, 0, 0]);
        for (k, channel) in [0xc0u8, 0xc1, 0xc2, 0xcf].into_iter().enumerate() {
            let s = &float[28 + 16 * k..44 + 16 * k];
            let mut want = vec![32 * k as u8, 0, 31, channel, 0, 0, 0, 0];
            want.extend_from_slice(&(-1.0f32).to_bits().to_le_bytes());
            want.extend_from_slice(&1.0f32.to_bits().to_le_bytes());
            assert_eq!(s, &want[..], "float sample {k}");
        }
    }

    #[test]
    fn zstd_windows_come_from_the_frame_header() {
        // Window descriptor 0x00: 2^10. 0x5a: exponent 11, mantissa 2 -> 2^21 + 2 * 2^18.
        assert_eq!(zstd_window(&[0x28, 0xb5, 0x2f, 0xfd, 0x00, 0x00]), Some(1024));
        assert_eq!(zstd_window(&[0x28, 0xb5, 0x2f, 0xfd, 0x00, 0x5a]), Some((1 << 21) + (2 << 18)));
        // Single segment, 2-byte content size 0x0100 + 256.
        assert_eq!(zstd_window(&[0x28, 0xb5, 0x2f, 0xfd, 0x60, 0x00, 0x01]), Some(512));
        assert_eq!(zstd_window(&[0x28, 0xb5, 0x2f, 0xfd]), None);
    }
}
