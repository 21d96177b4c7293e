//! Cube maps in texture containers: KTX2 (`ktx2.rs`) and DDS (`dds.rs`), read with every mip level
//! they hold and written with the levels of a [`CubeTexture`] (docs/DESIGN.md §12).
//!
//! Reading is done in two steps, as for images (docs/DESIGN.md §10): the header is parsed and
//! checked (a cube of six square faces, a supported encoding, a level count a face of that size can
//! have, level data of exactly the size the encoding needs), then the decoded levels are charged to
//! the budget, and only then decoded. Every error is [`Error::Image`] naming the file.

mod dds;
mod ktx2;

use std::io::Read;
use std::path::Path;

use super::{CubeMap, CubeTexture, MAX_FACE_SIZE};
use crate::error::{Error, Result};
use crate::limits::{texels_bytes, try_vec, Budget};
use crate::pipeline::target::TextureFormat;
use crate::texture::blocks::Encoding;
use crate::texture::full_mip_count;

/// A texture container format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Container {
    /// Khronos KTX 2.0 (`.ktx2`).
    Ktx2,
    /// DirectDraw Surface (`.dds`), as Direct3D 10 and later write it.
    Dds,
}

impl Container {
    /// The container a path's extension names, if any (case-insensitive).
    #[must_use]
    pub fn of_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ktx2" => Some(Container::Ktx2),
            "dds" => Some(Container::Dds),
            _ => None,
        }
    }

    /// Its name in messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Container::Ktx2 => "KTX2",
            Container::Dds => "DDS",
        }
    }
}

/// What a container's header says about its cube map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct ContainerInfo {
    /// KTX2 or DDS.
    pub container: Container,
    /// How the texels are encoded.
    pub encoding: Encoding,
    /// Face width and height of level 0.
    pub size: u32,
    /// Mip levels stored (at least 1).
    pub levels: u32,
}

impl ContainerInfo {
    /// The format the decoded texels are held in.
    #[must_use]
    pub fn format(&self) -> TextureFormat {
        self.encoding.texture_format()
    }
}

pub(super) fn image_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Image { path: path.to_path_buf(), message: message.into() }
}

/// The checks both containers share once their header is read: square faces within
/// [`MAX_FACE_SIZE`] and a level count that a face of that size can have.
fn check_cube(path: &Path, width: u32, height: u32, levels: u32) -> Result<()> {
    if width != height {
        return Err(image_error(path, format!("cube faces are {width}x{height}, not square")));
    }
    if width == 0 || width > MAX_FACE_SIZE {
        return Err(image_error(path, format!("cube faces are {width}x{width}, outside 1..={MAX_FACE_SIZE}")));
    }
    let most = full_mip_count(width, width);
    if levels > most {
        return Err(image_error(path, format!("holds {levels} mip levels; a {width}x{width} face has at most {most}")));
    }
    Ok(())
}

/// Face size of level `k` of a chain whose base is `size`.
fn level_size(size: u32, k: u32) -> u32 {
    (size >> k).max(1)
}

/// Reads the whole file, charging its bytes to `budget` first.
fn read_file(path: &Path, budget: &mut Budget) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    let len = file.metadata().map_err(|e| Error::unreadable(path, e))?.len();
    budget.charge("the container file", len, path)?;
    let mut bytes = try_vec(usize::try_from(len).unwrap_or(usize::MAX), "a container file")?;
    // A file that grows while being read is cut at the size charged.
    file.take(len).read_to_end(&mut bytes).map_err(|e| Error::unreadable(path, e))?;
    Ok(bytes)
}

/// Charges the decoded chain of `info` to `budget`.
fn charge_levels(info: &ContainerInfo, budget: &mut Budget, path: &Path) -> Result<()> {
    let n = info.size;
    budget.charge(
        format!("cube faces {n}x{n} {}, {} levels", info.format(), info.levels),
        6 * texels_bytes(n, n, info.levels),
        path,
    )
}

/// Decodes one level: `data` holds the six faces' images in layer order +X -X +Y -Y +Z -Z, each
/// `encoding.image_bytes(size, size)` long (checked by the caller).
fn decode_level(encoding: Encoding, size: u32, faces: [&[u8]; 6]) -> Result<CubeMap> {
    let n = size as usize * size as usize;
    let mut out: Vec<Vec<[f32; 4]>> = Vec::with_capacity(6);
    for data in faces {
        let mut texels = try_vec(n, "cube face texels")?;
        encoding.decode_into(data, size, size, &mut texels);
        out.push(texels);
    }
    Ok(CubeMap::from_face_texels(size, encoding.texture_format(), out.try_into().expect("six faces")))
}

/// Header facts only, for a command to check an input before it loads it.
pub fn probe_container(path: &Path) -> Result<ContainerInfo> {
    let container = Container::of_path(path)
        .ok_or_else(|| image_error(path, "is not a container: the extension must be .ktx2 or .dds"))?;
    // A header and its level index are far smaller than this; DDS headers are 148 bytes.
    let bytes = read_prefix(path, container)?;
    match container {
        Container::Ktx2 => ktx2::probe(&bytes, path),
        Container::Dds => dds::probe(&bytes, path),
    }
}

/// The part of the file the header parsers need: a DDS's 148 bytes, a KTX2's header, level index and
/// descriptor (its level index can be up to 15 x 24 bytes, then the descriptor).
fn read_prefix(path: &Path, container: Container) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
    let mut bytes = Vec::new();
    let limit = match container {
        Container::Dds => 148,
        Container::Ktx2 => 1 << 16,
    };
    file.take(limit).read_to_end(&mut bytes).map_err(|e| Error::unreadable(path, e))?;
    Ok(bytes)
}

impl CubeTexture {
    /// Loads a KTX2 or DDS cube map (by extension) with the levels it stores, as stored.
    pub fn load_container(path: &Path) -> Result<Self> {
        Self::load_container_within(path, &mut Budget::default())
    }

    /// [`load_container`](Self::load_container), charging the file and the decoded levels to
    /// `budget` before allocating them.
    pub fn load_container_within(path: &Path, budget: &mut Budget) -> Result<Self> {
        let container = Container::of_path(path)
            .ok_or_else(|| image_error(path, "is not a container: the extension must be .ktx2 or .dds"))?;
        let bytes = read_file(path, budget)?;
        let levels = match container {
            Container::Ktx2 => ktx2::read(&bytes, path, budget)?,
            Container::Dds => dds::read(&bytes, path, budget)?,
        };
        CubeTexture::from_levels(levels)
    }

    /// Writes the chain to `path` as the container its extension names (`.ktx2` or `.dds`), every
    /// level uncompressed in the cube's own format, whole or not at all.
    pub fn save_container(&self, path: &Path) -> Result<()> {
        let container = Container::of_path(path).ok_or_else(|| Error::Cube {
            path: path.to_path_buf(),
            message: "a container output needs the extension .ktx2 or .dds".into(),
        })?;
        let bytes = match container {
            Container::Ktx2 => ktx2::write(self),
            Container::Dds => dds::write(self, path)?,
        };
        crate::io::write_atomic(path, |w| w.write_all(&bytes).map_err(|e| Error::io(path, e)))
    }
}

/// The bytes a container of `levels` levels of `size` faces in `format` takes, for estimates.
#[must_use]
pub fn container_bytes(size: u32, levels: u32, format: TextureFormat) -> u64 {
    let enc = Encoding::of_format(format);
    // Headers and alignment: a few hundred bytes at most.
    (0..levels.max(1)).map(|k| 6 * enc.image_bytes(level_size(size, k), level_size(size, k))).sum::<u64>() + 1024
}

/// A level's bytes split into its six faces, or the error naming the file when there are not
/// exactly enough of them.
fn split_faces<'a>(data: &'a [u8], encoding: Encoding, size: u32, k: u32, path: &Path) -> Result<[&'a [u8]; 6]> {
    let face = encoding.image_bytes(size, size);
    let need = 6 * face;
    if data.len() as u64 != need {
        let what = if (data.len() as u64) < need { "truncated: " } else { "" };
        return Err(image_error(
            path,
            format!(
                "{what}mip level {k} holds {} bytes; six {size}x{size} faces of {} need {need}",
                data.len(),
                encoding.name()
            ),
        ));
    }
    let face = face as usize;
    Ok(std::array::from_fn(|f| &data[f * face..(f + 1) * face]))
}
