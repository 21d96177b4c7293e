//! How a cube map is stored in files, and writing it that way: six face images in a folder, one image
//! in a strip or cross ([`CubeLayout`]), or an equirectangular panorama. Every output is written whole
//! or not at all.

use std::path::Path;

use serde::Deserialize;

use super::layout::CubeLayout;
use super::{CubeFace, CubeMap};
use crate::error::{Error, Result};
use crate::io::{os_error, temp_dir_beside, write_all_atomic, write_atomic};
use crate::pipeline::target::TextureFormat;

/// How a cube map is stored in files: the one layout concept of scenes (`[sky] layout`, `[bake]
/// layout`) and of the command line (`--layout`, `--from`, `--to`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FileLayout {
    /// Six images in a folder, px nx py ny pz nz (or the lecture's right left up down front back).
    Faces,
    /// 6x1: +X -X +Y -Y +Z -Z.
    Hstrip,
    /// 1x6, the same order top to bottom.
    Vstrip,
    /// 4x3: +Y above +Z; middle row -X +Z +X -Z; -Y below +Z.
    Hcross,
    /// 3x4: +Y; -X +Z +X; -Y; then -Z below -Y, rotated 180 degrees.
    Vcross,
    /// A 2:1 equirectangular panorama (centre column -Z, top row +Y).
    Equirect,
}

impl FileLayout {
    /// Every layout, in the order the command line lists them.
    pub const ALL: [FileLayout; 6] = [
        FileLayout::Faces,
        FileLayout::Hstrip,
        FileLayout::Vstrip,
        FileLayout::Hcross,
        FileLayout::Vcross,
        FileLayout::Equirect,
    ];

    /// The name in scenes and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            FileLayout::Faces => "faces",
            FileLayout::Hstrip => "hstrip",
            FileLayout::Vstrip => "vstrip",
            FileLayout::Hcross => "hcross",
            FileLayout::Vcross => "vcross",
            FileLayout::Equirect => "equirect",
        }
    }

    /// The single-image arrangement of a strip or cross; `None` for faces and panoramas.
    #[must_use]
    pub fn image_layout(self) -> Option<CubeLayout> {
        match self {
            FileLayout::Hstrip => Some(CubeLayout::Hstrip),
            FileLayout::Vstrip => Some(CubeLayout::Vstrip),
            FileLayout::Hcross => Some(CubeLayout::Hcross),
            FileLayout::Vcross => Some(CubeLayout::Vcross),
            FileLayout::Faces | FileLayout::Equirect => None,
        }
    }

    /// The layout a `w` x `h` image has, from its aspect ratio alone.
    #[must_use]
    pub fn guess(w: u32, h: u32) -> Option<Self> {
        let (w, h) = (u64::from(w), u64::from(h));
        [
            (FileLayout::Hstrip, 6, 1),
            (FileLayout::Vstrip, 1, 6),
            (FileLayout::Hcross, 4, 3),
            (FileLayout::Vcross, 3, 4),
            (FileLayout::Equirect, 2, 1),
        ]
        .into_iter()
        .find(|&(_, cols, rows)| w > 0 && w * rows == h * cols)
        .map(|(l, _, _)| l)
    }

    /// The size of the image(s) this layout writes for faces of `size` texels: a strip's or cross's
    /// grid, a panorama 4 faces wide, and for `Faces` the six faces stacked (all are encoded before
    /// any is written). For memory estimates.
    #[must_use]
    pub fn image_size(self, size: u32) -> (u32, u32) {
        match self {
            FileLayout::Faces => (size, 6 * size),
            FileLayout::Equirect => (4 * size, 2 * size),
            other => {
                let (c, r) = other.image_layout().expect("a strip or cross").grid();
                (c * size, r * size)
            }
        }
    }

    /// Checks, before any work, that `output` can receive a `format` cube map in this layout: a
    /// folder (or nothing yet) for faces, a `.png` (8-bit formats) or `.exr` file otherwise.
    pub fn check_output(self, output: &Path, format: TextureFormat) -> Result<()> {
        if self == FileLayout::Faces {
            if output.exists() && !output.is_dir() {
                return Err(cube_error(
                    output,
                    "exists and is not a folder; faces are written as a folder of six files",
                ));
            }
            return Ok(());
        }
        output_format(output, format).map(|_| ())
    }
}

impl From<CubeLayout> for FileLayout {
    fn from(l: CubeLayout) -> Self {
        match l {
            CubeLayout::Hstrip => FileLayout::Hstrip,
            CubeLayout::Vstrip => FileLayout::Vstrip,
            CubeLayout::Hcross => FileLayout::Hcross,
            CubeLayout::Vcross => FileLayout::Vcross,
        }
    }
}

impl std::fmt::Display for FileLayout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for FileLayout {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "unknown cube layout `{s}` (faces, hstrip, vstrip, hcross, vcross, equirect)"
            ))
        })
    }
}

fn cube_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Cube { path: path.to_path_buf(), message: message.into() }
}

impl CubeMap {
    /// The cube map as one image in `layout`: a strip or cross, a panorama `equirect_width` wide (4
    /// faces wide by default), or for `Faces`, which is a folder and not one image, the `hcross`.
    pub fn to_image(&self, layout: FileLayout, equirect_width: Option<u32>) -> Result<image::DynamicImage> {
        match layout {
            FileLayout::Equirect => self.try_to_equirect_image(equirect_width.unwrap_or(4 * self.size())),
            FileLayout::Faces => Ok(self.to_layout_image(CubeLayout::Hcross)),
            other => Ok(self.to_layout_image(other.image_layout().expect("a strip or cross"))),
        }
    }

    /// Writes the cube map to `output` in `layout` (a panorama `equirect_width` wide, 4 faces wide
    /// by default), whole or not at all: PNG for 8-bit formats, OpenEXR for any, by extension.
    pub fn save(&self, output: &Path, layout: FileLayout, equirect_width: Option<u32>) -> Result<()> {
        if layout == FileLayout::Faces {
            return write_faces(output, self);
        }
        let img = self.to_image(layout, equirect_width)?;
        let file_format = output_format(output, self.format())?;
        write_image(output, encode(output, &img, file_format, self.format())?)
    }
}

/// The file format for `path`, by extension: PNG (8-bit cube maps only) or OpenEXR (any).
fn output_format(path: &Path, format: TextureFormat) -> Result<image::ImageFormat> {
    // A device or pipe has no extension to go by: the format's own file type.
    if let crate::io::Destination::InPlace(_) = crate::io::destination(path)? {
        return Ok(if format.is_unorm() { image::ImageFormat::Png } else { image::ImageFormat::OpenExr });
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") if format.is_unorm() => Ok(image::ImageFormat::Png),
        Some("png") => {
            Err(cube_error(path, format!("a PNG holds only 8-bit cube maps; a {format} cube map needs an .exr output")))
        }
        Some("exr") => Ok(image::ImageFormat::OpenExr),
        _ => Err(cube_error(path, "unsupported output extension: use .png or .exr")),
    }
}

/// Encodes `img` (a layout image of a `format` cube map) as `file_format`. EXR holds linear floats, so
/// 8-bit codes are decoded first, exactly as the cube map holds them.
fn encode(
    path: &Path,
    img: &image::DynamicImage,
    file_format: image::ImageFormat,
    format: TextureFormat,
) -> Result<Vec<u8>> {
    let decoded;
    let img = match img {
        image::DynamicImage::ImageRgba8(rgba) if file_format == image::ImageFormat::OpenExr => {
            decoded =
                image::DynamicImage::ImageRgba32F(image::Rgba32FImage::from_fn(rgba.width(), rgba.height(), |x, y| {
                    image::Rgba(format.decode8(rgba.get_pixel(x, y).0))
                }));
            &decoded
        }
        _ => img,
    };
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), file_format)
        .map_err(|e| Error::Encode { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(bytes)
}

fn write_image(path: &Path, bytes: Vec<u8>) -> Result<()> {
    write_atomic(path, |w| w.write_all(&bytes).map_err(|e| Error::Io { path: path.to_path_buf(), source: e }))
}

/// Writes px..nz into the folder `dir`. Every face is encoded before anything is written. A missing
/// folder is filled under a temporary name beside it and renamed into place, so it appears complete or
/// not at all; into an existing folder all six are written beside the old faces before any is renamed
/// over its old one (docs/DESIGN.md §10).
fn write_faces(dir: &Path, cube: &CubeMap) -> Result<()> {
    let (ext, file_format) =
        if cube.format().is_unorm() { ("png", image::ImageFormat::Png) } else { ("exr", image::ImageFormat::OpenExr) };
    let mut files = Vec::with_capacity(6);
    for face in CubeFace::ALL {
        let path = dir.join(format!("{}.{ext}", face.short_name()));
        let bytes = encode(&path, &cube.face_image(face), file_format, cube.format())?;
        files.push((path, bytes));
    }
    if dir.is_dir() {
        return write_all_atomic(&files);
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| Error::Io { path, source: os_error(e) }
    };
    let (tmp, _listed) = temp_dir_beside(dir)?;
    for (path, bytes) in &files {
        let name = path.file_name().expect("a face name");
        std::fs::write(tmp.path().join(name), bytes).map_err(io(path))?;
    }
    // tempfile creates folders readable by their owner only; an output folder is an ordinary one.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o755)).map_err(io(dir))?;
    }
    std::fs::rename(tmp.path(), dir).map_err(io(dir))?;
    // Renamed: nothing is left at the temporary path for the guard to remove.
    let _ = tmp.keep();
    Ok(())
}
