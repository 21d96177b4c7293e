//! Sampler state and level-of-detail selection, mirroring wgpu's `SamplerDescriptor` and the Vulkan
//! spec's "Level-of-Detail Operation" and "Texel Selection" rules.
//!
//! The level of detail comes from a quad's fine derivatives: `rho = max(|d(u,v)/dx|, |d(u,v)/dy|)` in
//! texels of level 0, `lambda = log2(rho)` (Vulkan's `rho_max`), then bias and clamp. `log2` is an
//! IEEE-only series here (no libm), accurate to about 1e-6.

use serde::Deserialize;

use crate::math::floor_lane;

/// How texture coordinates outside [0, 1) wrap (wgpu `AddressMode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AddressMode {
    /// Coordinates outside [0, 1] read the edge texel.
    #[default]
    ClampToEdge,
    /// The texture repeats.
    Repeat,
    /// The texture repeats, mirrored every other time.
    MirrorRepeat,
}

impl AddressMode {
    /// The texel index in `0..n` that integer coordinate `i` reads.
    #[inline]
    #[must_use]
    pub fn wrap(self, i: i64, n: i64) -> i64 {
        match self {
            AddressMode::ClampToEdge => i.clamp(0, n - 1),
            AddressMode::Repeat => modulo(i, n),
            AddressMode::MirrorRepeat => {
                let m = modulo(i, 2 * n);
                if m < n {
                    m
                } else {
                    2 * n - 1 - m
                }
            }
        }
    }
}

/// `i.rem_euclid(n)` for `n >= 1`, as a mask when `n` is a power of two (two's complement makes that
/// the same number, without a 64-bit division per tap).
#[inline]
fn modulo(i: i64, n: i64) -> i64 {
    if n & (n - 1) == 0 {
        i & (n - 1)
    } else {
        i.rem_euclid(n)
    }
}

/// Texture filter (wgpu `FilterMode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterMode {
    /// The nearest texel.
    Nearest,
    /// Bilinear between the four nearest texels.
    #[default]
    Linear,
}

/// Filtering between mip levels (wgpu `MipmapFilterMode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MipmapFilterMode {
    /// The nearest mip level.
    #[default]
    Nearest,
    /// Linear between the two nearest levels.
    Linear,
}

/// A sampler (wgpu `SamplerDescriptor`, without comparison and anisotropy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// Addressing along u.
    pub address_mode_u: AddressMode,
    /// Addressing along v.
    pub address_mode_v: AddressMode,
    /// The filter when magnifying (lambda <= 0).
    pub mag_filter: FilterMode,
    /// The filter when minifying.
    pub min_filter: FilterMode,
    /// How levels are chosen.
    pub mipmap_filter: MipmapFilterMode,
    /// The smallest level of detail used.
    pub lod_min_clamp: f32,
    /// The largest level of detail used.
    pub lod_max_clamp: f32,
}

impl Sampler {
    /// One filter for magnification and minification, clamped addressing, no mip filtering.
    #[must_use]
    pub fn new(filter: FilterMode, mipmap_filter: MipmapFilterMode) -> Self {
        Self {
            address_mode_u: AddressMode::ClampToEdge,
            address_mode_v: AddressMode::ClampToEdge,
            mag_filter: filter,
            min_filter: filter,
            mipmap_filter,
            lod_min_clamp: 0.0,
            lod_max_clamp: 32.0,
        }
    }

    /// Which levels to read and how: Vulkan's texel selection for `levels` mip levels. Returns the
    /// filter (magnification when lambda <= 0) and up to two levels with the weight of the second.
    #[must_use]
    pub fn select(&self, lambda: f32, levels: usize) -> (FilterMode, usize, usize, f32) {
        let (minified, lo, hi, frac) = self.select_lane(lambda, (levels.max(1) - 1) as f32);
        (self.filter(minified), lo as usize, hi as usize, frac)
    }

    /// The filter for a level of detail that minifies or not ([`select_lane`](Self::select_lane)'s
    /// first value).
    #[inline]
    #[must_use]
    pub(crate) fn filter(&self, minified: bool) -> FilterMode {
        if minified {
            self.min_filter
        } else {
            self.mag_filter
        }
    }

    /// [`select`](Self::select) with no branches on `lambda`, for lane loops the compiler
    /// vectorises: whether the minification filter applies, the two levels (whole numbers in
    /// `0..=q`, `q` the last level) and the second's weight.
    #[inline(always)]
    #[must_use]
    pub(crate) fn select_lane(&self, lambda: f32, q: f32) -> (bool, f32, f32, f32) {
        let minified = lambda > 0.0;
        // NaN lambda (degenerate derivatives) reads level 0.
        let l = if lambda > self.lod_min_clamp { lambda.min(self.lod_max_clamp) } else { self.lod_min_clamp };
        let l = if l > 0.0 { l.min(q) } else { 0.0 };
        match self.mipmap_filter {
            MipmapFilterMode::Nearest => {
                // Vulkan: d = ceil(lambda + 1/2) - 1, i.e. round half down.
                let d = -floor_lane(-(l + 0.5)) - 1.0;
                let d = if d > 0.0 { d.min(q) } else { 0.0 };
                (minified, d, d, 0.0)
            }
            MipmapFilterMode::Linear => {
                let lo = floor_lane(l);
                let hi = (lo + 1.0).min(q);
                (minified, lo, hi, l - lo)
            }
        }
    }
}

/// log2(x) for finite x > 0 without libm: exponent bits plus `2 atanh(z) / ln 2` on the mantissa,
/// `z = (m - 1) / (m + 1)`, five terms of its series (|z| <= 0.172: truncation below 1e-8). Zero, negative
/// and NaN inputs give -inf, infinity gives +inf.
#[must_use]
pub fn log2(x: f32) -> f32 {
    if !(x > 0.0) {
        return f32::NEG_INFINITY;
    }
    if x == f32::INFINITY {
        return f32::INFINITY;
    }
    // Scale subnormals into the normal range.
    let (x, bias) = if x < f32::MIN_POSITIVE { (x * 16_777_216.0, -24) } else { (x, 0) };
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127 + bias;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Centre the mantissa on 1 (m in [sqrt(1/2), sqrt(2))) so |z| <= 0.172 and the series converges fast.
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    let series = z * (1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (1.0 / 9.0)))));
    e as f32 + series * (2.0 / std::f32::consts::LN_2)
}

/// [`log2`] of four values, bit for bit: both of its branches computed and selected, so the lanes
/// run side by side (the selected path's operations are the scalar ones).
#[must_use]
#[inline]
pub fn log2_x4(x: [f32; 4]) -> [f32; 4] {
    x.map(log2_lane)
}

/// [`log2`] without branches, for loops over lanes that the compiler vectorises: both of its paths
/// computed and the right one selected, so the value is `log2`'s bit for bit.
#[must_use]
#[inline(always)]
pub(crate) fn log2_lane(v: f32) -> f32 {
    let sub = v < f32::MIN_POSITIVE;
    let s = if sub { v * 16_777_216.0 } else { v };
    let bits = s.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127 - if sub { 24 } else { 0 };
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    let m = if big { m * 0.5 } else { m };
    let e = e + i32::from(big);
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    let series = z * (1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (1.0 / 9.0)))));
    let r = e as f32 + series * (2.0 / std::f32::consts::LN_2);
    let r = if v == f32::INFINITY { f32::INFINITY } else { r };
    if v > 0.0 {
        r
    } else {
        f32::NEG_INFINITY
    }
}

/// Vulkan's scale factor from texel-space derivatives: `log2(max(|(du, dv)/dx|, |(du, dv)/dy|))`.
/// (Its log is [`log2_lane`], `log2` bit for bit, so that lane loops calling it vectorise.)
#[inline(always)]
#[must_use]
pub fn lod_from_derivatives(dudx: f32, dvdx: f32, dudy: f32, dvdy: f32) -> f32 {
    let rx = dudx * dudx + dvdx * dvdx;
    let ry = dudy * dudy + dvdy * dvdy;
    // log2(sqrt(r)) = log2(r) / 2: one log instead of two square roots.
    0.5 * log2_lane(rx.max(ry))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mask is rem_euclid for powers of two, and every size still wraps as rem_euclid does.
    #[test]
    fn modulo_is_rem_euclid() {
        let big = 1i64 << 40;
        for n in (1..=130).chain([255, 256, 4096, 8191, 8192, 1 << 20]) {
            for i in (-600..600).chain([-big, big, -big - 1, big + 1, i64::from(i32::MIN), i64::from(i32::MAX)]) {
                assert_eq!(modulo(i, n), i.rem_euclid(n), "{i} mod {n}");
            }
        }
    }

    #[test]
    fn log2_is_accurate() {
        for i in 1..20000 {
            let x = i as f32 * 0.37;
            assert!((log2(x) as f64 - (x as f64).log2()).abs() < 2e-6, "log2({x})");
        }
        for k in -140..=127 {
            let x = if k >= -126 { f32::from_bits(((k + 127) as u32) << 23) } else { f32::from_bits(1 << (k + 149)) };
            assert_eq!(log2(x), k as f32, "exact powers of two");
        }
        assert_eq!(log2(0.0), f32::NEG_INFINITY);
        assert_eq!(log2(f32::NAN), f32::NEG_INFINITY);
    }

    /// The four-wide log is the scalar one, bit for bit, on normals, subnormals and specials.
    #[test]
    fn log2_x4_is_log2() {
        let mut bits = 0u32;
        let mut xs = vec![0.0, -0.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MIN_POSITIVE, f32::MAX];
        while let Some(b) = bits.checked_add(0x0000_9e37) {
            xs.push(f32::from_bits(b));
            bits = b;
        }
        for c in xs.chunks(4) {
            let mut q = [1.0f32; 4];
            q[..c.len()].copy_from_slice(c);
            let got = log2_x4(q);
            for l in 0..4 {
                assert_eq!(got[l].to_bits(), log2(q[l]).to_bits(), "log2({:e})", q[l]);
            }
        }
    }

    #[test]
    fn address_modes_wrap_like_wgpu() {
        let n = 4;
        let clamp: Vec<i64> = (-3..8).map(|i| AddressMode::ClampToEdge.wrap(i, n)).collect();
        assert_eq!(clamp, [0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3]);
        let repeat: Vec<i64> = (-3..8).map(|i| AddressMode::Repeat.wrap(i, n)).collect();
        assert_eq!(repeat, [1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]);
        let mirror: Vec<i64> = (-3..8).map(|i| AddressMode::MirrorRepeat.wrap(i, n)).collect();
        assert_eq!(mirror, [2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0]);
    }

    #[test]
    fn level_selection_follows_vulkan() {
        let s = Sampler::new(FilterMode::Linear, MipmapFilterMode::Nearest);
        assert_eq!(s.select(-1.0, 5), (FilterMode::Linear, 0, 0, 0.0));
        assert_eq!(s.select(0.5, 5).1, 0, "ceil(1.0) - 1 = 0: round half down");
        assert_eq!(s.select(0.51, 5).1, 1);
        assert_eq!(s.select(1.49, 5).1, 1);
        assert_eq!(s.select(9.0, 5).1, 4, "clamped to the last level");
        assert_eq!(s.select(f32::NAN, 5).1, 0);
        let l = Sampler::new(FilterMode::Nearest, MipmapFilterMode::Linear);
        assert_eq!(l.select(1.25, 5), (FilterMode::Nearest, 1, 2, 0.25));
        assert_eq!(l.select(7.0, 3), (FilterMode::Nearest, 2, 2, 0.0));
        let mag =
            Sampler { mag_filter: FilterMode::Nearest, ..Sampler::new(FilterMode::Linear, MipmapFilterMode::Nearest) };
        assert_eq!(mag.select(-0.5, 3).0, FilterMode::Nearest);
        // Vulkan magnifies when lambda <= 0: exactly 0 is still magnification.
        assert_eq!(mag.select(0.0, 3).0, FilterMode::Nearest);
        assert_eq!(mag.select(f32::MIN_POSITIVE, 3).0, FilterMode::Linear);
        assert_eq!(mag.select(0.5, 3).0, FilterMode::Linear);
    }

    #[test]
    fn lod_is_log2_of_the_larger_footprint() {
        assert_eq!(lod_from_derivatives(1.0, 0.0, 0.0, 1.0), 0.0);
        assert_eq!(lod_from_derivatives(4.0, 0.0, 0.0, 1.0), 2.0);
        assert!((lod_from_derivatives(3.0, 4.0, 0.5, 0.0) - 5f32.log2()).abs() < 1e-6);
    }
}
