//! Reading inputs within bounds: text files up to a size, images decoded only once their header's
//! dimensions fit the memory budget (docs/DESIGN.md §10). Every failure names the file; a file that
//! cannot be opened or read at all is [`Error::Unreadable`] (exit 2), whatever the OS's reason.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, Result};
use crate::limits::format_bytes;

/// Reads the UTF-8 text file `path`, refusing one larger than `max_bytes` (a scene named
/// `/dev/zero` ends after `max_bytes`, not when memory does).
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| Error::unreadable(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(Error::Input {
            path: path.to_path_buf(),
            message: format!("is larger than {}, the most read from a file of this kind", format_bytes(max_bytes)),
        });
    }
    String::from_utf8(bytes)
        .map_err(|e| Error::Input { path: path.to_path_buf(), message: format!("is not UTF-8 text ({e})") })
}

/// What an image file's header says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ImageInfo {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// True for float channels (HDR, EXR).
    pub float: bool,
    /// The decoder's pixel format.
    pub color: image::ColorType,
    /// Bytes the decoder's own buffer takes.
    pub decoded_bytes: u64,
}

fn reader(path: &Path) -> Result<image::ImageReader<std::io::BufReader<std::fs::File>>> {
    let reader = image::ImageReader::open(path).map_err(|e| Error::unreadable(path, e))?;
    reader.with_guessed_format().map_err(|e| Error::unreadable(path, e))
}

fn decode_error(path: &Path, e: &image::ImageError) -> Error {
    Error::Image { path: path.to_path_buf(), message: e.to_string() }
}

/// Reads an image file's header only: its size and channel type, without decoding pixels.
pub fn probe_image(path: &Path) -> Result<ImageInfo> {
    use image::ImageDecoder;
    let decoder = reader(path)?.into_decoder().map_err(|e| decode_error(path, &e))?;
    let (width, height) = decoder.dimensions();
    let color = decoder.color_type();
    let float = matches!(color, image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    Ok(ImageInfo { width, height, float, color, decoded_bytes: decoder.total_bytes() })
}

/// Decodes an image file, refusing before decoding when its decoded size is over `max_bytes`
/// ([`Error::OverBudget`]) and letting the decoder allocate no more than that.
pub fn open_image(path: &Path, max_bytes: u64) -> Result<image::DynamicImage> {
    decode_within(path, &crate::limits::Budget::new(max_bytes), 0)
}

/// Decodes an image file within what `budget` has left, keeping `converted` bytes of it for the
/// copy the caller converts the image into. Refused before decoding ([`Error::OverBudget`], with
/// the budget's total) when the decoder's buffer, the largest block it reads (OpenEXR: a file's
/// header sets it, whatever its pixels) and the copy do not fit; when the machine cannot give that
/// much, [`Error::OutOfMemory`] before the decoder asks for it, never an abort.
pub(crate) fn decode_within(
    path: &Path,
    budget: &crate::limits::Budget,
    converted: u64,
) -> Result<image::DynamicImage> {
    let info = probe_image(path)?;
    let block = exr_block_bytes(path)?;
    let need = info.decoded_bytes.saturating_add(block).saturating_add(converted);
    if need > budget.remaining() {
        return Err(Error::OverBudget {
            path: path.to_path_buf(),
            needed: budget.spent().total().saturating_add(need),
            budget: budget.limit(),
            largest: format!("decoding the {}x{} image: {}", info.width, info.height, format_bytes(need)),
        });
    }
    // The decoder and the conversions allocate infallibly: ask the allocator first, all at once.
    crate::limits::ensure_allocatable(need, "decoding an image")?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(budget.remaining());
    let mut reader = reader(path)?;
    reader.limits(limits);
    reader.decode().map_err(|e| decode_error(path, &e))
}

/// The largest block an OpenEXR file's headers let its decoder read at once (0 for other formats):
/// a 400-byte file can declare 64k x 64k tiles, and the decoder allocates a block before it finds
/// the file too short for it.
fn exr_block_bytes(path: &Path) -> Result<u64> {
    let is_exr = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        || std::fs::File::open(path)
            .and_then(|mut f| {
                let mut magic = [0u8; 4];
                f.read_exact(&mut magic).map(|()| magic == [0x76, 0x2f, 0x31, 0x01])
            })
            .unwrap_or(false);
    if !is_exr {
        return Ok(0);
    }
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    let meta = exr::meta::MetaData::read_from_buffered(std::io::BufReader::new(file), false)
        .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(meta.headers.iter().map(|h| h.max_block_byte_size() as u64).max().unwrap_or(0))
}
