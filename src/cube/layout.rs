//! Loading cube maps from files: six face images, or one image in a strip or cross layout, and
//! writing them back out. Faces are placed unrotated except -Z in `vcross`, which hangs below -Y
//! turned 180 degrees (so that every edge of the cross joins the faces that meet on the cube).
//!
//! Float images (Radiance `.hdr`, OpenEXR `.exr`) load at full precision into `rgba16float` and
//! `rgba32float` cube maps, values above 1.0 included. Into an 8-bit format they would clamp, so that
//! is an error naming the file rather than a silent loss.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{CubeFace, CubeMap, MAX_FACE_SIZE};
use crate::error::{Error, Result};
use crate::pipeline::target::TextureFormat;

/// How six faces sit in one image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CubeLayout {
    /// 6x1: +X -X +Y -Y +Z -Z.
    Hstrip,
    /// 1x6, the same order top to bottom.
    Vstrip,
    /// 4x3: +Y above +Z; middle row -X +Z +X -Z; -Y below +Z.
    Hcross,
    /// 3x4: +Y; -X +Z +X; -Y; then -Z below -Y, rotated 180 degrees.
    Vcross,
}

impl CubeLayout {
    /// Every single-image layout.
    pub const ALL: [CubeLayout; 4] = [CubeLayout::Hstrip, CubeLayout::Vstrip, CubeLayout::Hcross, CubeLayout::Vcross];

    /// The scene-file name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            CubeLayout::Hstrip => "hstrip",
            CubeLayout::Vstrip => "vstrip",
            CubeLayout::Hcross => "hcross",
            CubeLayout::Vcross => "vcross",
        }
    }

    /// Image size in faces (columns, rows).
    #[must_use]
    pub fn grid(self) -> (u32, u32) {
        match self {
            CubeLayout::Hstrip => (6, 1),
            CubeLayout::Vstrip => (1, 6),
            CubeLayout::Hcross => (4, 3),
            CubeLayout::Vcross => (3, 4),
        }
    }

    /// Where `face` sits (column, row) and whether it is rotated 180 degrees.
    #[must_use]
    pub fn placement(self, face: CubeFace) -> (u32, u32, bool) {
        let k = face.index() as u32;
        match self {
            CubeLayout::Hstrip => (k, 0, false),
            CubeLayout::Vstrip => (0, k, false),
            CubeLayout::Hcross | CubeLayout::Vcross => match face {
                CubeFace::PositiveY => (1, 0, false),
                CubeFace::NegativeX => (0, 1, false),
                CubeFace::PositiveZ => (1, 1, false),
                CubeFace::PositiveX => (2, 1, false),
                CubeFace::NegativeY => (1, 2, false),
                CubeFace::NegativeZ if self == CubeLayout::Hcross => (3, 1, false),
                CubeFace::NegativeZ => (1, 3, true),
            },
        }
    }
}

impl std::str::FromStr for CubeLayout {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s).ok_or_else(|| {
            Error::InvalidArgument(format!("unknown cube layout `{s}` (hstrip, vstrip, hcross, vcross)"))
        })
    }
}

/// Where a cube map's faces come from.
#[derive(Clone, Debug, PartialEq)]
pub enum FaceSource {
    /// Six files in layer order +X -X +Y -Y +Z -Z.
    Files([PathBuf; 6]),
    /// One image in a layout.
    Layout(PathBuf, CubeLayout),
}

pub(super) fn open_image(path: &Path) -> Result<image::DynamicImage> {
    let reader = image::ImageReader::open(path).map_err(|e| Error::io(path, e))?;
    let reader = reader.with_guessed_format().map_err(|e| Error::io(path, e))?;
    reader.decode().map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })
}

/// Linear texels of a region of `img`, as `format` holds them; `rotate` turns the region 180 degrees.
fn texels_of(
    img: &image::DynamicImage,
    format: TextureFormat,
    x0: u32,
    y0: u32,
    n: u32,
    rotate: bool,
) -> Vec<[f32; 4]> {
    let at = |x: u32, y: u32| if rotate { (x0 + n - 1 - x, y0 + n - 1 - y) } else { (x0 + x, y0 + y) };
    match format {
        TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
            let rgba = img.to_rgba8();
            (0..n * n)
                .map(|i| {
                    let (x, y) = at(i % n, i / n);
                    format.decode8(rgba.get_pixel(x, y).0)
                })
                .collect()
        }
        _ => {
            let rgba = img.to_rgba32f();
            (0..n * n)
                .map(|i| {
                    let (x, y) = at(i % n, i / n);
                    format.quantize(rgba.get_pixel(x, y).0)
                })
                .collect()
        }
    }
}

/// True for images with float channels: what the HDR and OpenEXR decoders produce.
pub(super) fn is_float_image(img: &image::DynamicImage) -> bool {
    matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F)
}

/// A float image keeps its range only in a float format; into an 8-bit one it would clamp silently.
pub(super) fn check_float_input(img: &image::DynamicImage, format: TextureFormat, path: &Path) -> Result<()> {
    if is_float_image(img) && format.is_unorm() {
        return Err(Error::cube(
            path,
            format!(
                "a float image needs format rgba16float or rgba32float, not {format} (values above 1.0 would clamp)"
            ),
        ));
    }
    Ok(())
}

impl CubeMap {
    /// Loads a cube map from six files or a layout image.
    pub fn load(source: &FaceSource, format: TextureFormat) -> Result<Self> {
        match source {
            FaceSource::Files(paths) => Self::load_faces(paths, format),
            FaceSource::Layout(path, layout) => Self::load_layout(path, *layout, format),
        }
    }

    /// Loads six face images (+X -X +Y -Y +Z -Z). Each must be square, and all of one size and one
    /// pixel format; errors name the offending files.
    pub fn load_faces(paths: &[PathBuf; 6], format: TextureFormat) -> Result<Self> {
        let mut images = Vec::with_capacity(6);
        for path in paths {
            let img = open_image(path)?;
            check_float_input(&img, format, path)?;
            if img.width() != img.height() {
                return Err(Error::cube(path, format!("cube face is {}x{}, not square", img.width(), img.height())));
            }
            if img.width() > MAX_FACE_SIZE {
                return Err(Error::cube(
                    path,
                    format!("cube face is {0}x{0}, larger than {MAX_FACE_SIZE}", img.width()),
                ));
            }
            if let Some((first, first_img)) = paths.iter().zip(&images).next() {
                let first_img: &image::DynamicImage = first_img;
                if first_img.width() != img.width() {
                    return Err(Error::cube(
                        path,
                        format!(
                            "cube face is {0}x{0} but {1} is {2}x{2}: faces must have one size",
                            img.width(),
                            first.display(),
                            first_img.width()
                        ),
                    ));
                }
                if first_img.color() != img.color() {
                    return Err(Error::cube(
                        path,
                        format!(
                            "cube face has pixel format {:?} but {} has {:?}: faces must have one format",
                            img.color(),
                            first.display(),
                            first_img.color()
                        ),
                    ));
                }
            }
            images.push(img);
        }
        let n = images[0].width();
        let faces: Vec<Vec<[f32; 4]>> = images.iter().map(|img| texels_of(img, format, 0, 0, n, false)).collect();
        let faces: [Vec<[f32; 4]>; 6] = faces.try_into().expect("six faces");
        Ok(Self { size: n, format, faces })
    }

    /// Loads one image holding six faces in `layout`.
    pub fn load_layout(path: &Path, layout: CubeLayout, format: TextureFormat) -> Result<Self> {
        let img = open_image(path)?;
        check_float_input(&img, format, path)?;
        let (cols, rows) = layout.grid();
        let (w, h) = (img.width(), img.height());
        if w % cols != 0 || h % rows != 0 || w / cols != h / rows || w == 0 {
            return Err(Error::cube(
                path,
                format!(
                    "a {} layout needs a {cols}:{rows} image whose sides divide into {cols}x{rows} square faces; got {w}x{h}",
                    layout.name()
                ),
            ));
        }
        let n = w / cols;
        if n > MAX_FACE_SIZE {
            return Err(Error::cube(path, format!("cube faces would be {n}x{n}, larger than {MAX_FACE_SIZE}")));
        }
        let faces = std::array::from_fn(|f| {
            let (c, r, rot) = layout.placement(CubeFace::from_index(f));
            texels_of(&img, format, c * n, r * n, n, rot)
        });
        Ok(Self { size: n, format, faces })
    }

    /// One face as an image: 8-bit codes for the 8-bit formats, 32-bit float otherwise.
    #[must_use]
    pub fn face_image(&self, face: CubeFace) -> image::DynamicImage {
        self.to_image_grid(1, 1, |f| (f == face).then_some((0, 0, false)))
    }

    /// All six faces in `layout`; cells no face uses are transparent black. Lossless for the 8-bit
    /// formats: loading the result gives back the same cube map.
    #[must_use]
    pub fn to_layout_image(&self, layout: CubeLayout) -> image::DynamicImage {
        let (cols, rows) = layout.grid();
        self.to_image_grid(cols, rows, |f| Some(layout.placement(f)))
    }

    fn to_image_grid(
        &self,
        cols: u32,
        rows: u32,
        place: impl Fn(CubeFace) -> Option<(u32, u32, bool)>,
    ) -> image::DynamicImage {
        let n = self.size;
        let (w, h) = (cols * n, rows * n);
        let eight_bit = matches!(self.format, TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb);
        let mut rgba8 = image::RgbaImage::new(if eight_bit { w } else { 0 }, if eight_bit { h } else { 0 });
        let mut rgbaf = image::Rgba32FImage::new(if eight_bit { 0 } else { w }, if eight_bit { 0 } else { h });
        for face in CubeFace::ALL {
            let Some((c, r, rot)) = place(face) else { continue };
            for y in 0..n {
                for x in 0..n {
                    let t = self.texel(face, x, y);
                    let (ix, iy) = if rot { (n - 1 - x, n - 1 - y) } else { (x, y) };
                    let (px, py) = (c * n + ix, r * n + iy);
                    if eight_bit {
                        rgba8.put_pixel(px, py, image::Rgba(self.format.encode8(t)));
                    } else {
                        rgbaf.put_pixel(px, py, image::Rgba(t));
                    }
                }
            }
        }
        if eight_bit {
            image::DynamicImage::ImageRgba8(rgba8)
        } else {
            image::DynamicImage::ImageRgba32F(rgbaf)
        }
    }
}

/// Finds the six face files of a folder: `px nx py ny pz nz` or `right left up down front back`, with
/// any image extension. Errors name the folder and the faces that are missing or ambiguous.
pub fn find_face_files(dir: &Path) -> Result<[PathBuf; 6]> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut found: [Vec<PathBuf>; 6] = Default::default();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else { continue };
        if path.extension().is_none() {
            continue;
        }
        for face in CubeFace::ALL {
            if stem.eq_ignore_ascii_case(face.short_name()) || stem.eq_ignore_ascii_case(face.lecture_name()) {
                found[face.index()].push(path.clone());
            }
        }
    }
    let mut out: Vec<PathBuf> = Vec::with_capacity(6);
    for face in CubeFace::ALL {
        let list = &mut found[face.index()];
        list.sort();
        match list.len() {
            0 => {
                return Err(Error::cube(
                    dir,
                    format!(
                        "no file for face {} ({} or {}, any image extension)",
                        face.short_name(),
                        face.short_name(),
                        face.lecture_name()
                    ),
                ))
            }
            1 => out.push(list[0].clone()),
            _ => {
                let names: Vec<String> = list.iter().map(|p| p.display().to_string()).collect();
                return Err(Error::cube(
                    dir,
                    format!("several files for face {}: {}", face.short_name(), names.join(", ")),
                ));
            }
        }
    }
    Ok(out.try_into().expect("six faces"))
}
