//! Equirectangular (latitude-longitude) panoramas: importing one as a cube map, and exporting a cube
//! map as one.
//!
//! # Convention
//! A unit direction `d` sits at panorama coordinates
//!
//! ```text
//! u = 0.5 + atan2(d.x, -d.z) / (2 * pi)      (0 = left edge, 1 = right edge)
//! v = acos(d.y) / pi                         (0 = top row, 1 = bottom row)
//! ```
//!
//! so the centre column of the panorama looks down -Z (the camera's default view), +X is a quarter
//! to the right of it (u = 0.75), -X a quarter to the left (u = 0.25), +Z is on the wrap seam
//! (u = 0 and u = 1), the top row is +Y and the bottom row -Y. Pixel (i, j) of a `W`x`H` panorama has
//! its centre at `((i + 0.5) / W, (j + 0.5) / H)`, as docs/DESIGN.md §1 puts pixel centres.
//!
//! # Filtering
//! Import: each face texel's centre direction (`face_to_direction`, normalised with
//! [`normalize3`](crate::math::normalize3)) is mapped to (u, v) and the panorama is sampled there
//! bilinearly, `x = u * W - 0.5`, `i0 = floor(x)`, `a = x - i0` (likewise y), wrapping horizontally
//! and clamping vertically, with the cube sampler's lerp order, so a constant panorama gives exactly a
//! constant cube map. Texels are decoded as the format holds them first (sRGB codes to linear,
//! docs/DESIGN.md §1), and the filtered values are quantized into the cube map.
//! Export: each output pixel's centre direction is sampled from the cube map with
//! [`CubeMap::sample_linear`], whose cross-face filtering makes the result seamless.
//!
//! # Determinism
//! This is a one-off import or export, not per-pixel rendering, so trigonometry is allowed here (and
//! only here): `atan2`, `acos`, `sin` and `cos` are std's f64 functions and their results are rounded
//! to f32 once. libm may differ in the last f64 bit between platforms; after rounding to f32 that
//! practically never changes a coordinate, and a texel only if the coordinate also sits on a rounding
//! boundary of its format. Everything after the rounding is IEEE f32 arithmetic in a fixed order, and
//! the work is split over threads per texel, so the bytes do not depend on the thread count.

use std::f64::consts::PI;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::face::face_to_direction;
use super::layout::{charge_faces, check_float_header, check_float_input, decode_within};
use super::{CubeFace, CubeMap, MAX_FACE_SIZE};
use crate::error::{Error, Result};
use crate::io::probe_image;
use crate::limits::{texels_bytes, try_collect, Budget};
use crate::math::{filter_weight, floor, normalize3};
use crate::pipeline::target::TextureFormat;

/// The widest equirectangular export: four faces of the largest face size around the horizon.
pub const MAX_EQUIRECT_WIDTH: u32 = 4 * MAX_FACE_SIZE;

/// Panorama coordinates (u, v) in [0, 1] of a unit direction, per the convention in the module docs:
/// `u = 0.5 + atan2(d.x, -d.z) / (2 * pi)`, `v = acos(d.y) / pi`, in f64, rounded to f32. `d.y` is
/// clamped to [-1, 1] first, so a direction normalised in f32 never gives NaN; +Z gives u = 1.0 (or
/// 0.0 for z = -0.0 components), the same column after wrapping.
#[must_use]
pub fn direction_to_equirect(d: Vec3) -> (f32, f32) {
    let (x, y, z) = (f64::from(d.x), f64::from(d.y), f64::from(d.z));
    let u = 0.5 + x.atan2(-z) / (2.0 * PI);
    let v = y.clamp(-1.0, 1.0).acos() / PI;
    (u as f32, v as f32)
}

/// The unit direction at panorama coordinates (u, v): the inverse of [`direction_to_equirect`].
#[must_use]
pub fn equirect_to_direction(u: f32, v: f32) -> Vec3 {
    equirect_direction_f64(f64::from(u), f64::from(v))
}

/// With longitude `phi = (u - 0.5) * 2 * pi` and polar angle `theta = v * pi`:
/// `d = (sin theta sin phi, cos theta, -sin theta cos phi)`, in f64, rounded to f32.
fn equirect_direction_f64(u: f64, v: f64) -> Vec3 {
    let phi = (u - 0.5) * (2.0 * PI);
    let theta = v * PI;
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    Vec3::new((sin_t * sin_p) as f32, cos_t as f32, (-sin_t * cos_p) as f32)
}

/// A decoded panorama: linear texels as `format` holds them, row-major, top row first.
struct Panorama {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
}

impl Panorama {
    fn decode(img: &image::DynamicImage, format: TextureFormat) -> Result<Self> {
        let n = img.width() as usize * img.height() as usize;
        let what = "panorama texels";
        let texels = if format.is_unorm() {
            try_collect(n, img.to_rgba8().pixels().map(|p| format.decode8(p.0)), what)?
        } else {
            try_collect(n, img.to_rgba32f().pixels().map(|p| format.quantize(p.0)), what)?
        };
        Ok(Self { width: img.width(), height: img.height(), texels })
    }

    /// Bilinear at (u, v): wraps in x, clamps in y; `lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)`
    /// with `lerp(p, q, w) = p + w * (q - p)`, per channel.
    fn sample(&self, u: f32, v: f32) -> [f32; 4] {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let fx = floor(x);
        let fy = floor(y);
        let a = filter_weight(x, fx);
        let b = filter_weight(y, fy);
        // NaN converts to 0 and a huge value saturates: the indices stay in range either way.
        let i0 = (fx as i64).rem_euclid(w);
        let i1 = (i0 + 1) % w;
        let j0 = (fy as i64).clamp(0, h - 1);
        let j1 = (fy as i64).saturating_add(1).clamp(0, h - 1);
        let at = |i: i64, j: i64| self.texels[(j * w + i) as usize];
        let (t00, t10, t01, t11) = (at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1));
        std::array::from_fn(|c| {
            let top = t00[c] + a * (t10[c] - t00[c]);
            let bottom = t01[c] + a * (t11[c] - t01[c]);
            top + b * (bottom - top)
        })
    }
}

fn check_panorama_size(w: u32, h: u32, path: &Path) -> Result<()> {
    if h == 0 || u64::from(w) != 2 * u64::from(h) {
        return Err(Error::cube(
            path,
            format!("an equirectangular panorama must be 2:1 (width = 2 * height); got {w}x{h}"),
        ));
    }
    Ok(())
}

fn check_face_size(n: u32, path: &Path) -> Result<()> {
    if n == 0 || n > MAX_FACE_SIZE {
        return Err(Error::cube(path, format!("cube face size {n} is outside 1..={MAX_FACE_SIZE}")));
    }
    Ok(())
}

impl CubeMap {
    /// Loads an equirectangular panorama (PNG, JPEG, Radiance HDR or OpenEXR) as a cube map of faces
    /// `face_size` texels wide (default: the panorama's height / 2, at least 1).
    ///
    /// The panorama must be 2:1. Its centre column looks down -Z and its top row is +Y:
    /// `u = 0.5 + atan2(d.x, -d.z) / (2 * pi)`, `v = acos(d.y) / pi` (see [`direction_to_equirect`]);
    /// each face texel takes the bilinear sample (wrapping horizontally, clamping vertically) at its
    /// centre's direction. Float images need a float `format`. Errors name the file.
    pub fn load_equirect(path: &Path, face_size: Option<u32>, format: TextureFormat) -> Result<Self> {
        Self::load_equirect_within(path, face_size, format, &mut Budget::default())
    }

    /// [`load_equirect`](Self::load_equirect), charging what it allocates to `budget` (the faces, the
    /// faces' working copy and the decoded panorama) before decoding.
    pub fn load_equirect_within(
        path: &Path,
        face_size: Option<u32>,
        format: TextureFormat,
        budget: &mut Budget,
    ) -> Result<Self> {
        let info = probe_image(path)?;
        check_float_header(info.float, format, path)?;
        let (w, h) = (info.width, info.height);
        check_panorama_size(w, h, path)?;
        let n = face_size.unwrap_or((h / 2).max(1));
        check_face_size(n, path)?;
        charge_faces(budget, n, format, path)?;
        budget.charge("the faces' working copy", 6 * texels_bytes(n, n, 1), path)?;
        budget.charge(format!("the {w}x{h} panorama's texels"), texels_bytes(w, h, 1), path)?;
        let img = decode_within(path, &info, budget)?;
        Self::from_equirect_image(&img, face_size, format, path)
    }

    /// [`load_equirect`](Self::load_equirect) on an image already decoded; `path` is only for errors.
    pub fn from_equirect_image(
        img: &image::DynamicImage,
        face_size: Option<u32>,
        format: TextureFormat,
        path: &Path,
    ) -> Result<Self> {
        check_float_input(img, format, path)?;
        let (w, h) = (img.width(), img.height());
        check_panorama_size(w, h, path)?;
        let n = face_size.unwrap_or((h / 2).max(1));
        check_face_size(n, path)?;
        let pano = Panorama::decode(img, format)?;
        let nf = n as f32;
        let faces: Vec<Vec<[f32; 4]>> = CubeFace::ALL
            .iter()
            .map(|&face| {
                (0..n * n)
                    .into_par_iter()
                    .map(|i| {
                        let s = ((i % n) as f32 + 0.5) / nf;
                        let t = ((i / n) as f32 + 0.5) / nf;
                        let (u, v) = direction_to_equirect(normalize3(face_to_direction(face, s, t)));
                        pano.sample(u, v)
                    })
                    .collect()
            })
            .collect();
        Self::try_from_fn(n, format, |face, x, y| faces[face.index()][(y * n + x) as usize])
    }

    /// The cube map as a `width` x `width / 2` equirectangular panorama (the convention of
    /// [`load_equirect`](Self::load_equirect)): each pixel centre's direction sampled with
    /// [`sample_linear`](Self::sample_linear). 8-bit formats give 8-bit RGBA codes
    /// ([`TextureFormat::encode8`]), float formats an RGBA 32-bit float image.
    ///
    /// # Panics
    /// When `width` is odd or outside `2..=MAX_EQUIRECT_WIDTH`; [`try_to_equirect_image`](Self::try_to_equirect_image)
    /// returns an error instead.
    #[must_use]
    pub fn to_equirect_image(&self, width: u32) -> image::DynamicImage {
        self.try_to_equirect_image(width).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`to_equirect_image`](Self::to_equirect_image), or an error for a width that is odd or outside
    /// `2..=MAX_EQUIRECT_WIDTH`.
    pub fn try_to_equirect_image(&self, width: u32) -> Result<image::DynamicImage> {
        if !width.is_multiple_of(2) || !(2..=MAX_EQUIRECT_WIDTH).contains(&width) {
            return Err(Error::InvalidArgument(format!(
                "equirectangular width {width} must be even and in 2..={MAX_EQUIRECT_WIDTH}"
            )));
        }
        let height = width / 2;
        let (wf, hf) = (f64::from(width), f64::from(height));
        let direction = |i: usize, j: u32| equirect_direction_f64((i as f64 + 0.5) / wf, (f64::from(j) + 0.5) / hf);
        let row_len = width as usize * 4;
        if self.format().is_unorm() {
            let mut buf = vec![0u8; row_len * height as usize];
            buf.par_chunks_mut(row_len).enumerate().for_each(|(j, row)| {
                for (i, px) in row.chunks_exact_mut(4).enumerate() {
                    px.copy_from_slice(&self.format().encode8(self.sample_linear(direction(i, j as u32))));
                }
            });
            let img = image::RgbaImage::from_raw(width, height, buf).expect("buffer size matches dimensions");
            Ok(image::DynamicImage::ImageRgba8(img))
        } else {
            let mut buf = vec![0f32; row_len * height as usize];
            buf.par_chunks_mut(row_len).enumerate().for_each(|(j, row)| {
                for (i, px) in row.chunks_exact_mut(4).enumerate() {
                    px.copy_from_slice(&self.sample_linear(direction(i, j as u32)));
                }
            });
            let img = image::Rgba32FImage::from_raw(width, height, buf).expect("buffer size matches dimensions");
            Ok(image::DynamicImage::ImageRgba32F(img))
        }
    }
}
