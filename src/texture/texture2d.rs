//! 2D textures with mip chains, sampled with a [`Sampler`] at a level of detail from quad derivatives.
//!
//! Mip rule (shared with cube maps): level k+1 texel (x, y) is `((a + b) + (c + d)) * 0.25` of level k's
//! texels (2x, 2y), (2x+1, 2y), (2x, 2y+1), (2x+1, 2y+1), indices clamped to the level (odd sizes
//! repeat their last row or column), computed on linear values and stored as the format holds them:
//! a 2x2 box filter, what GPU mip generators do. Level k has size `max(1, size >> k)`.

use std::path::Path;

use crate::error::{Error, Result};
use crate::limits::{texels_bytes, try_collect, Budget};
use crate::math::{filter_weight, floor};
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::pipeline::target::TextureFormat;
use crate::texture::sampler::{lod_from_derivatives, FilterMode, Sampler};

/// The largest 2D texture side: the largest render target's, as on the GPUs skyrast is compared with.
pub const MAX_TEXTURE_DIMENSION: u32 = crate::pipeline::target::MAX_TARGET_DIMENSION;

/// One mip level's texels (linear values as the format holds them), row-major.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Level {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 4]>,
}

/// The next mip level of a `width` x `height` level's `texels` by the 2x2 box rule, quantized to
/// `format`, allocated fallibly.
pub(crate) fn downsample(width: u32, height: u32, texels: &[[f32; 4]], format: TextureFormat) -> Result<Level> {
    let (w, h) = ((width / 2).max(1), (height / 2).max(1));
    let at = |x: u32, y: u32| texels[(y.min(height - 1) * width + x.min(width - 1)) as usize];
    let next = (0..w * h).map(|i| {
        let (x, y) = (2 * (i % w), 2 * (i / w));
        let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1));
        format.quantize(std::array::from_fn(|ch| ((a[ch] + b[ch]) + (c[ch] + d[ch])) * 0.25))
    });
    Ok(Level { width: w, height: h, texels: try_collect(w as usize * h as usize, next, "mip level texels")? })
}

/// The number of levels of a full chain for a `w` x `h` base.
#[must_use]
pub fn full_mip_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).max(1).leading_zeros()
}

/// `requested` levels (0 = the full chain), capped at the full chain.
pub(crate) fn mip_count(requested: u32, w: u32, h: u32) -> u32 {
    let full = full_mip_count(w, h);
    if requested == 0 {
        full
    } else {
        requested.min(full)
    }
}

/// A 2D texture.
#[derive(Clone, PartialEq)]
pub struct Texture2D {
    format: TextureFormat,
    levels: Vec<Level>,
}

impl std::fmt::Debug for Texture2D {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Texture2D")
            .field("width", &self.width())
            .field("height", &self.height())
            .field("format", &self.format)
            .field("levels", &self.levels.len())
            .finish_non_exhaustive()
    }
}

impl Texture2D {
    /// A one-level texture from a function of (x, y) giving linear RGBA.
    pub fn try_from_fn(
        width: u32,
        height: u32,
        format: TextureFormat,
        texel: impl Fn(u32, u32) -> [f32; 4],
    ) -> Result<Self> {
        if width == 0 || height == 0 || width > MAX_TEXTURE_DIMENSION || height > MAX_TEXTURE_DIMENSION {
            return Err(Error::InvalidArgument(format!(
                "texture {width}x{height} {format} is not a valid colour texture"
            )));
        }
        let texels = (0..width * height).map(|i| format.quantize(texel(i % width, i / width)));
        let texels = try_collect(width as usize * height as usize, texels, "texture texels")?;
        Ok(Self { format, levels: vec![Level { width, height, texels }] })
    }

    /// Loads an image file as a texture of `format` (8-bit codes decoded as the format says).
    pub fn load(path: &Path, format: TextureFormat) -> Result<Self> {
        Self::load_within(path, format, 1, &mut Budget::default())
    }

    /// Loads an image file as a texture of `format` with `mip_levels` levels (0: the full chain; see
    /// [`with_mip_levels`](Self::with_mip_levels)), charging the texels of every level to `budget`
    /// from the file's header, before decoding it.
    pub fn load_within(path: &Path, format: TextureFormat, mip_levels: u32, budget: &mut Budget) -> Result<Self> {
        let info = crate::io::probe_image(path)?;
        let (w, h) = (info.width, info.height);
        if w == 0 || h == 0 || w > MAX_TEXTURE_DIMENSION || h > MAX_TEXTURE_DIMENSION {
            return Err(Error::Image {
                path: path.to_path_buf(),
                message: format!("{w}x{h} {format} is not a usable texture"),
            });
        }
        let levels = mip_count(mip_levels, w, h);
        budget.charge(format!("texture {w}x{h} {format}, {levels} levels"), texels_bytes(w, h, levels), path)?;
        // The decoder's buffer and one converted copy (four f32 a pixel) are transient.
        let img = crate::io::decode_within(path, budget, texels_bytes(w, h, 1))?;
        if (img.width(), img.height()) != (w, h) {
            return Err(Error::Image {
                path: path.to_path_buf(),
                message: "decoded image differs from its header".into(),
            });
        }
        let n = w as usize * h as usize;
        let what = "texture texels";
        let texels = if format.is_unorm() {
            try_collect(n, img.to_rgba8().pixels().map(|p| format.decode8(p.0)), what)?
        } else {
            try_collect(n, img.to_rgba32f().pixels().map(|p| format.quantize(p.0)), what)?
        };
        Self { format, levels: vec![Level { width: w, height: h, texels }] }.try_with_mip_levels(mip_levels)
    }

    /// Builds `levels` mip levels from level 0 (0 = the full chain); see the module docs for the rule.
    #[must_use]
    pub fn with_mip_levels(self, levels: u32) -> Self {
        self.try_with_mip_levels(levels).expect("memory for the mip chain")
    }

    /// [`with_mip_levels`](Self::with_mip_levels), with the levels allocated fallibly
    /// ([`Error::OutOfMemory`]).
    pub fn try_with_mip_levels(mut self, levels: u32) -> Result<Self> {
        let n = mip_count(levels, self.width(), self.height()) as usize;
        self.levels.truncate(1);
        while self.levels.len() < n {
            let l = self.levels.last().expect("level 0");
            let next = downsample(l.width, l.height, &l.texels, self.format)?;
            self.levels.push(next);
        }
        Ok(self)
    }

    /// The same stored codes, every level, decoded as the format's sRGB (`srgb`) or linear twin,
    /// as a wgpu view with `view_formats` reads them; `None` for a format without a twin (the float
    /// ones). The chain is not rebuilt: a view reinterprets what the levels hold.
    #[must_use]
    pub fn viewed_as_srgb(&self, srgb: bool) -> Option<Self> {
        let twin = self.format.srgb_twin(srgb)?;
        let levels = self
            .levels
            .iter()
            .map(|l| Level {
                width: l.width,
                height: l.height,
                // Every held value is a code's decoding, so encoding gives that code back exactly.
                texels: l.texels.iter().map(|&t| twin.decode8(self.format.encode8(t))).collect(),
            })
            .collect();
        Some(Self { format: twin, levels })
    }

    /// Width of level 0.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }
    /// Height of level 0.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }
    /// The format texels are held in.
    #[must_use]
    pub fn format(&self) -> TextureFormat {
        self.format
    }
    /// How many mip levels it has.
    #[must_use]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Level `k`'s width, height and texels (row-major, linear values as the format holds them), as
    /// uploads to a GPU need them.
    ///
    /// # Panics
    /// When the level does not exist.
    #[must_use]
    pub fn level_texels(&self, k: usize) -> (u32, u32, &[[f32; 4]]) {
        let l = &self.levels[k];
        (l.width, l.height, &l.texels)
    }

    /// Texel (x, y) of `level`.
    ///
    /// # Panics
    /// When the level or texel does not exist.
    #[must_use]
    pub fn texel(&self, level: usize, x: u32, y: u32) -> [f32; 4] {
        let l = &self.levels[level];
        assert!(x < l.width && y < l.height, "texel ({x}, {y}) outside level {level}");
        l.texels[(y * l.width + x) as usize]
    }

    /// Samples one level at (s, t) with `filter`, wrapping as the sampler says. Nearest reads texel
    /// `floor(s * W)`; linear is `lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)` around `s * W - 0.5`.
    #[must_use]
    pub fn sample_level(&self, uv: [f32; 2], level: usize, filter: FilterMode, sampler: &Sampler) -> [f32; 4] {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let (w, h) = (l.width as i64, l.height as i64);
        let (wrap_u, wrap_v) = (|i: i64| sampler.address_mode_u.wrap(i, w), |j: i64| sampler.address_mode_v.wrap(j, h));
        let fetch = |x: i64, y: i64| l.texels[(y * w + x) as usize];
        // Saturating casts: NaN reads texel 0, huge coordinates the clamped ends before wrapping.
        let coord = |v: f32| (floor(v) as i64).clamp(-(1 << 40), 1 << 40);
        match filter {
            FilterMode::Nearest => fetch(wrap_u(coord(uv[0] * w as f32)), wrap_v(coord(uv[1] * h as f32))),
            FilterMode::Linear => {
                let u = uv[0] * w as f32 - 0.5;
                let v = uv[1] * h as f32 - 0.5;
                let (fu, fv) = (floor(u), floor(v));
                let (a, b) = (filter_weight(u, fu), filter_weight(v, fv));
                let (i, j) = (coord(u), coord(v));
                // Each column and row wrapped once, for the two taps that share it.
                let (x0, x1, y0, y1) = (wrap_u(i), wrap_u(i + 1), wrap_v(j), wrap_v(j + 1));
                let (t00, t10, t01, t11) = (fetch(x0, y0), fetch(x1, y0), fetch(x0, y1), fetch(x1, y1));
                std::array::from_fn(|c| {
                    let top = t00[c] + (t10[c] - t00[c]) * a;
                    let bottom = t01[c] + (t11[c] - t01[c]) * a;
                    top + (bottom - top) * b
                })
            }
        }
    }

    /// Samples at level of detail `lambda` (see [`Texture2D::lod_quad`]) with the sampler's filters.
    #[must_use]
    pub fn sample(&self, uv: [f32; 2], lambda: f32, sampler: &Sampler) -> [f32; 4] {
        let (filter, lo, hi, frac) = sampler.select(lambda, self.levels.len());
        self.sample_selected(uv, filter, [lo, hi], frac, sampler)
    }

    /// Levels `lo` and `hi` sampled with `filter` and blended by `frac` (the second's weight), as
    /// [`Sampler::select`] chose them: one level where they are the same or the weight is 0.
    #[inline]
    pub(super) fn sample_selected(
        &self,
        uv: [f32; 2],
        filter: FilterMode,
        [lo, hi]: [usize; 2],
        frac: f32,
        sampler: &Sampler,
    ) -> [f32; 4] {
        let a = self.sample_level(uv, lo, filter, sampler);
        if hi == lo || frac == 0.0 {
            return a;
        }
        let b = self.sample_level(uv, hi, filter, sampler);
        std::array::from_fn(|c| a[c] + (b[c] - a[c]) * frac)
    }

    /// Each lane's level of detail from the quad's fine derivatives of (s, t), in texels of level 0.
    #[must_use]
    pub fn lod_quad(&self, s: [f32; 4], t: [f32; 4]) -> [f32; 4] {
        let (w, h) = (self.width() as f32, self.height() as f32);
        let (dsdx, dtdx, dsdy, dtdy) = (dpdx_fine(s), dpdx_fine(t), dpdy_fine(s), dpdy_fine(t));
        std::array::from_fn(|i| lod_from_derivatives(dsdx[i] * w, dtdx[i] * h, dsdy[i] * w, dtdy[i] * h))
    }
}
