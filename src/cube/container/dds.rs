//! DDS cube maps as Direct3D 10 and later read and write them (Microsoft's "DDS" programming guide:
//! DDS_HEADER, DDS_PIXELFORMAT, DDS_HEADER_DXT10), with the `ddsfile` crate's header parser and
//! writer. Two kinds of cube are read:
//!
//! - a DX10 header (FourCC `DX10`) with resourceDimension TEXTURE2D, miscFlag TEXTURECUBE and
//!   arraySize 1 (one cube), its DXGI format naming the encoding;
//! - a legacy header with DDSCAPS2_CUBEMAP and all six face flags, its FourCC (DXT1, DXT3, DXT5,
//!   ATI1/BC4U, ATI2/BC5U, the D3DFMT codes 113 and 116) or 32-bit RGBA masks naming it.
//!
//! The data is face after face in the order +X -X +Y -Y +Z -Z, each face's mip levels from level 0
//! down, tightly packed (the programming guide's "Cubic Environment" layout). skyrast writes the
//! DX10 form, as D3D11's CreateDDSTextureFromFile and wgpu's loaders expect.

use std::path::Path;

use super::{charge_levels, check_cube, decode_level, image_error, level_size, Container, ContainerInfo};
use crate::cube::{CubeFace, CubeMap, CubeTexture};
use crate::error::{Error, Result};
use crate::limits::Budget;
use crate::pipeline::target::TextureFormat;
use crate::texture::blocks::Encoding;

/// Magic, DDS_HEADER, and where a DDS_HEADER_DXT10 would end.
const MAGIC: &[u8; 4] = b"DDS ";
const HEADER_END: usize = 4 + 124;
const DX10_END: usize = HEADER_END + 20;

fn fourcc(code: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*code)
}

/// The encoding of a DXGI_FORMAT value.
fn encoding_of_dxgi(v: u32) -> Option<Encoding> {
    Some(match v {
        2 => Encoding::Rgba32Float,
        10 => Encoding::Rgba16Float,
        28 | 29 => Encoding::Rgba8 { srgb: v == 29 },
        71 | 72 => Encoding::Bc1 { srgb: v == 72, alpha: true },
        74 | 75 => Encoding::Bc2 { srgb: v == 75 },
        77 | 78 => Encoding::Bc3 { srgb: v == 78 },
        80 => Encoding::Bc4,
        83 => Encoding::Bc5,
        87 | 91 => Encoding::Bgra8 { srgb: v == 91 },
        95 | 96 => Encoding::Bc6h { signed: v == 96 },
        98 | 99 => Encoding::Bc7 { srgb: v == 99 },
        _ => return None,
    })
}

/// The DXGI format skyrast writes for `format`.
fn dxgi_format(format: TextureFormat) -> ddsfile::DxgiFormat {
    match format {
        TextureFormat::Rgba8Unorm => ddsfile::DxgiFormat::R8G8B8A8_UNorm,
        TextureFormat::Rgba8UnormSrgb => ddsfile::DxgiFormat::R8G8B8A8_UNorm_sRGB,
        TextureFormat::Rgba16Float => ddsfile::DxgiFormat::R16G16B16A16_Float,
        TextureFormat::Rgba32Float => ddsfile::DxgiFormat::R32G32B32A32_Float,
    }
}

/// A legacy pixel format's encoding, or its description for the error.
fn encoding_of_legacy(pf: &ddsfile::PixelFormat) -> std::result::Result<Encoding, String> {
    use ddsfile::PixelFormatFlags as F;
    if let Some(&ddsfile::FourCC(code)) = pf.fourcc.as_ref().filter(|_| pf.flags.contains(F::FOURCC)) {
        return Ok(match code {
            c if c == fourcc(b"DXT1") => Encoding::Bc1 { srgb: false, alpha: true },
            c if c == fourcc(b"DXT3") => Encoding::Bc2 { srgb: false },
            c if c == fourcc(b"DXT5") => Encoding::Bc3 { srgb: false },
            c if c == fourcc(b"ATI1") || c == fourcc(b"BC4U") => Encoding::Bc4,
            c if c == fourcc(b"ATI2") || c == fourcc(b"BC5U") => Encoding::Bc5,
            113 => Encoding::Rgba16Float,
            116 => Encoding::Rgba32Float,
            c => {
                let text: String =
                    c.to_le_bytes().iter().map(|&b| if b.is_ascii_graphic() { b as char } else { '?' }).collect();
                return Err(format!(
                    "FourCC {text:?} ({c}) is not supported: skyrast reads DXT1, DXT3, DXT5, ATI1/BC4U, ATI2/BC5U, \
                     D3DFMT 113 and 116, or a DX10 header"
                ));
            }
        });
    }
    let masks = (pf.rgb_bit_count, pf.r_bit_mask, pf.g_bit_mask, pf.b_bit_mask, pf.a_bit_mask);
    if pf.flags.contains(F::RGB) && pf.flags.contains(F::ALPHA_PIXELS) {
        match masks {
            (Some(32), Some(0xff), Some(0xff00), Some(0xff_0000), Some(0xff00_0000)) => {
                return Ok(Encoding::Rgba8 { srgb: false })
            }
            (Some(32), Some(0xff_0000), Some(0xff00), Some(0xff), Some(0xff00_0000)) => {
                return Ok(Encoding::Bgra8 { srgb: false })
            }
            _ => {}
        }
    }
    Err(format!(
        "pixel format (flags {:#x}, {} bits, masks {:#x?}) is not supported: skyrast reads 32-bit RGBA or BGRA, a \
         FourCC or a DX10 header",
        pf.flags.bits(),
        pf.rgb_bit_count.unwrap_or(0),
        [pf.r_bit_mask, pf.g_bit_mask, pf.b_bit_mask, pf.a_bit_mask].map(|m| m.unwrap_or(0))
    ))
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"))
}

/// The header's checks: a cube (DX10 or legacy) of a supported encoding and size. Returns the info
/// and where the data starts.
fn parse(bytes: &[u8], path: &Path) -> Result<(ContainerInfo, usize)> {
    if bytes.len() < HEADER_END || &bytes[..4] != MAGIC {
        return Err(image_error(path, "not a DDS file (no \"DDS \" magic and 124-byte header)"));
    }
    let header = ddsfile::Header::read(&bytes[4..HEADER_END])
        .map_err(|e| image_error(path, format!("malformed DDS header: {e}")))?;
    let is_dx10 = header.spf.fourcc == Some(ddsfile::FourCC(ddsfile::FourCC::DX10))
        && header.spf.flags.contains(ddsfile::PixelFormatFlags::FOURCC);
    let (encoding, data_at) = if is_dx10 {
        let ext = bytes
            .get(HEADER_END..DX10_END)
            .ok_or_else(|| image_error(path, "truncated: the DX10 header is cut short"))?;
        let (format, dimension, misc, array) = (u32_at(ext, 0), u32_at(ext, 4), u32_at(ext, 8), u32_at(ext, 12));
        // D3D10_RESOURCE_DIMENSION_TEXTURE2D; D3D11_RESOURCE_MISC_TEXTURECUBE.
        if dimension != 3 {
            let what = match dimension {
                2 => "a 1D texture".to_string(),
                4 => "a 3D texture".to_string(),
                d => format!("resourceDimension {d}"),
            };
            return Err(image_error(path, format!("is {what}, not a cube map (TEXTURE2D with TEXTURECUBE)")));
        }
        if misc & 0x4 == 0 {
            return Err(image_error(path, "is a 2D texture (no TEXTURECUBE flag in miscFlag), not a cube map"));
        }
        if array != 1 {
            return Err(image_error(path, format!("is an array of {array} cube maps (arraySize); skyrast reads one")));
        }
        let encoding = encoding_of_dxgi(format).ok_or_else(|| {
            image_error(
                path,
                format!(
                    "DXGI format {format} is not supported: skyrast reads R8G8B8A8, B8G8R8A8 (UNORM and SRGB), \
                     R16G16B16A16_FLOAT, R32G32B32A32_FLOAT and BC1-BC7 (BC4/BC5 UNORM)"
                ),
            )
        })?;
        (encoding, DX10_END)
    } else {
        use ddsfile::Caps2;
        if header.caps2.contains(Caps2::VOLUME) {
            return Err(image_error(path, "is a volume texture (DDSCAPS2_VOLUME), not a cube map"));
        }
        if !header.caps2.contains(Caps2::CUBEMAP) {
            return Err(image_error(path, "is a 2D texture (no DDSCAPS2_CUBEMAP), not a cube map"));
        }
        if !header.caps2.contains(Caps2::CUBEMAP_ALLFACES) {
            return Err(image_error(path, "holds only some of the six cube faces (DDSCAPS2_CUBEMAP_* flags)"));
        }
        (encoding_of_legacy(&header.spf).map_err(|m| image_error(path, m))?, HEADER_END)
    };
    let levels = header.mip_map_count.unwrap_or(1).max(1);
    check_cube(path, header.width, header.height, levels)?;
    Ok((ContainerInfo { container: Container::Dds, encoding, size: header.width, levels }, data_at))
}

pub(super) fn probe(bytes: &[u8], path: &Path) -> Result<ContainerInfo> {
    parse(bytes, path).map(|(info, _)| info)
}

/// Reads every level of a DDS cube map, charging the decoded chain to `budget` first.
pub(super) fn read(bytes: &[u8], path: &Path, budget: &mut Budget) -> Result<Vec<CubeMap>> {
    let (info, at) = parse(bytes, path)?;
    // Charged first: a header claiming huge faces is refused for what it claims, whatever follows.
    charge_levels(&info, budget, path)?;
    let data = &bytes[at..];
    let sizes: Vec<u64> = (0..info.levels)
        .map(|k| info.encoding.image_bytes(level_size(info.size, k), level_size(info.size, k)))
        .collect();
    let per_face: u64 = sizes.iter().sum();
    let need = 6 * per_face;
    if data.len() as u64 != need {
        let what = if (data.len() as u64) < need { "truncated: " } else { "" };
        return Err(image_error(
            path,
            format!(
                "{what}the file holds {} bytes of texels; six {n}x{n} faces of {} with {} mip levels need {need}",
                data.len(),
                info.encoding.name(),
                info.levels,
                n = info.size,
            ),
        ));
    }
    let mut out = Vec::with_capacity(info.levels as usize);
    for k in 0..info.levels as usize {
        let offset: u64 = sizes[..k].iter().sum();
        let faces: [&[u8]; 6] = std::array::from_fn(|f| {
            let start = (f as u64 * per_face + offset) as usize;
            &data[start..start + sizes[k] as usize]
        });
        out.push(decode_level(info.encoding, level_size(info.size, k as u32), faces)?);
    }
    Ok(out)
}

/// A DX10-header DDS file of `texture`'s levels, uncompressed, in its format.
pub(super) fn write(texture: &CubeTexture, path: &Path) -> Result<Vec<u8>> {
    let base = texture.base();
    let levels = texture.level_count();
    let mut dds = ddsfile::Dds::new_dxgi(ddsfile::NewDxgiParams {
        height: base.size(),
        width: base.size(),
        depth: None,
        format: dxgi_format(base.format()),
        mipmap_levels: (levels > 1).then_some(levels as u32),
        array_layers: Some(6),
        // The DX10 misc flag is what D3D11 reads; the legacy cube flags too, for older readers.
        caps2: Some(ddsfile::Caps2::CUBEMAP | ddsfile::Caps2::CUBEMAP_ALLFACES),
        is_cubemap: true,
        resource_dimension: ddsfile::D3D10ResourceDimension::Texture2D,
        alpha_mode: ddsfile::AlphaMode::Straight,
    })
    .map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    let mut data = Vec::with_capacity(dds.data.len());
    for face in CubeFace::ALL {
        for k in 0..levels {
            data.extend_from_slice(&texture.level(k).face_bytes(face));
        }
    }
    debug_assert_eq!(data.len(), dds.data.len());
    dds.data = data;
    let mut out = Vec::new();
    dds.write(&mut out).map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(out)
}
