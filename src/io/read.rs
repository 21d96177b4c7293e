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
    let info = probe_image(path)?;
    if info.decoded_bytes > max_bytes {
        return Err(Error::OverBudget {
            path: path.to_path_buf(),
            needed: info.decoded_bytes,
            budget: max_bytes,
            largest: format!("decoding the {}x{} image", info.width, info.height),
        });
    }
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(max_bytes);
    let mut reader = reader(path)?;
    reader.limits(limits);
    reader.decode().map_err(|e| decode_error(path, &e))
}
