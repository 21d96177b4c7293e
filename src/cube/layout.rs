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
use crate::io::{probe_image, ImageInfo};
use crate::limits::{texels_bytes, try_collect, Budget};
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

/// Decodes `path` once its cube faces are charged to `budget`: the decoder's buffer and one converted
/// copy of the image (four f32 a pixel) must fit in what is left.
pub(super) fn decode_within(path: &Path, info: &ImageInfo, budget: &Budget) -> Result<image::DynamicImage> {
    crate::io::decode_within(path, budget, texels_bytes(info.width, info.height, 1))
}

/// Charges six `n` x `n` faces of `format` to `budget`.
pub(super) fn charge_faces(budget: &mut Budget, n: u32, format: TextureFormat, path: &Path) -> Result<()> {
    budget.charge(format!("cube faces {n}x{n} {format}"), 6 * texels_bytes(n, n, 1), path)
}

/// An image converted once to the channel type a cube map of some format reads.
enum Converted {
    Eight(image::RgbaImage),
    Float(image::Rgba32FImage),
}

impl Converted {
    fn of(img: &image::DynamicImage, format: TextureFormat) -> Self {
        if format.is_unorm() {
            Converted::Eight(img.to_rgba8())
        } else {
            Converted::Float(img.to_rgba32f())
        }
    }
}

/// Linear texels of a region of `img`, as `format` holds them; `rotate` turns the region 180 degrees.
fn texels_of(img: &Converted, format: TextureFormat, x0: u32, y0: u32, n: u32, rotate: bool) -> Result<Vec<[f32; 4]>> {
    let at = |i: u32| {
        let (x, y) = (i % n, i / n);
        if rotate {
            (x0 + n - 1 - x, y0 + n - 1 - y)
        } else {
            (x0 + x, y0 + y)
        }
    };
    let texel = |i: u32| {
        let (x, y) = at(i);
        match img {
            Converted::Eight(rgba) => format.decode8(rgba.get_pixel(x, y).0),
            Converted::Float(rgba) => format.quantize(rgba.get_pixel(x, y).0),
        }
    };
    try_collect(n as usize * n as usize, (0..n * n).map(texel), "cube face texels")
}

/// True for images with float channels: what the HDR and OpenEXR decoders produce.
pub(super) fn is_float_image(img: &image::DynamicImage) -> bool {
    matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F)
}

/// A float image keeps its range only in a float format; into an 8-bit one it would clamp silently.
pub(super) fn check_float_input(img: &image::DynamicImage, format: TextureFormat, path: &Path) -> Result<()> {
    check_float_header(is_float_image(img), format, path)
}

pub(super) fn check_float_header(float: bool, format: TextureFormat, path: &Path) -> Result<()> {
    if float && format.is_unorm() {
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
        Self::load_within(source, format, &mut Budget::default())
    }

    /// [`load`](Self::load), charging what it allocates to `budget` before allocating it.
    pub fn load_within(source: &FaceSource, format: TextureFormat, budget: &mut Budget) -> Result<Self> {
        match source {
            FaceSource::Files(paths) => Self::load_faces_within(paths, format, budget),
            FaceSource::Layout(path, layout) => Self::load_layout_within(path, *layout, format, budget),
        }
    }

    /// Loads six face images (+X -X +Y -Y +Z -Z). Each must be square, and all of one size and one
    /// pixel format; errors name the offending files.
    pub fn load_faces(paths: &[PathBuf; 6], format: TextureFormat) -> Result<Self> {
        Self::load_faces_within(paths, format, &mut Budget::default())
    }

    /// [`load_faces`](Self::load_faces), charging what it allocates to `budget`: every face's header is
    /// read and checked before any face is decoded.
    pub fn load_faces_within(paths: &[PathBuf; 6], format: TextureFormat, budget: &mut Budget) -> Result<Self> {
        let mut infos: Vec<ImageInfo> = Vec::with_capacity(6);
        for path in paths {
            let info = probe_image(path)?;
            check_float_header(info.float, format, path)?;
            if info.width != info.height {
                return Err(Error::cube(path, format!("cube face is {}x{}, not square", info.width, info.height)));
            }
            if info.width > MAX_FACE_SIZE {
                return Err(Error::cube(
                    path,
                    format!("cube face is {0}x{0}, larger than {MAX_FACE_SIZE}", info.width),
                ));
            }
            if let Some(first) = infos.first() {
                if first.width != info.width {
                    return Err(Error::cube(
                        path,
                        format!(
                            "cube face is {0}x{0} but {1} is {2}x{2}: faces must have one size",
                            info.width,
                            paths[0].display(),
                            first.width
                        ),
                    ));
                }
                if first.color != info.color {
                    return Err(Error::cube(
                        path,
                        format!(
                            "cube face has pixel format {:?} but {} has {:?}: faces must have one format",
                            info.color,
                            paths[0].display(),
                            first.color
                        ),
                    ));
                }
            }
            infos.push(info);
        }
        let n = infos[0].width;
        charge_faces(budget, n, format, &paths[0])?;
        let mut faces: Vec<Vec<[f32; 4]>> = Vec::with_capacity(6);
        for (path, info) in paths.iter().zip(&infos) {
            let img = decode_within(path, info, budget)?;
            // The header promised this; a decoder that disagrees is a malformed file.
            if (img.width(), img.height(), img.color()) != (info.width, info.height, info.color) {
                return Err(Error::cube(path, "decoded image differs from its header"));
            }
            faces.push(texels_of(&Converted::of(&img, format), format, 0, 0, n, false)?);
        }
        let faces: [Vec<[f32; 4]>; 6] = faces.try_into().expect("six faces");
        Ok(Self::from_face_texels(n, format, faces))
    }

    /// Loads one image holding six faces in `layout`.
    pub fn load_layout(path: &Path, layout: CubeLayout, format: TextureFormat) -> Result<Self> {
        Self::load_layout_within(path, layout, format, &mut Budget::default())
    }

    /// [`load_layout`](Self::load_layout), charging what it allocates to `budget`.
    pub fn load_layout_within(
        path: &Path,
        layout: CubeLayout,
        format: TextureFormat,
        budget: &mut Budget,
    ) -> Result<Self> {
        let info = probe_image(path)?;
        check_float_header(info.float, format, path)?;
        let (cols, rows) = layout.grid();
        let (w, h) = (info.width, info.height);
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
        charge_faces(budget, n, format, path)?;
        let img = decode_within(path, &info, budget)?;
        if (img.width(), img.height()) != (w, h) {
            return Err(Error::cube(path, "decoded image differs from its header"));
        }
        let converted = Converted::of(&img, format);
        drop(img);
        let mut faces: Vec<Vec<[f32; 4]>> = Vec::with_capacity(6);
        for face in CubeFace::ALL {
            let (c, r, rot) = layout.placement(face);
            faces.push(texels_of(&converted, format, c * n, r * n, n, rot)?);
        }
        let faces: [Vec<[f32; 4]>; 6] = faces.try_into().expect("six faces");
        Ok(Self::from_face_texels(n, format, faces))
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
