//! Colour conversions: sRGB (IEC 61966-2-1) and the one place where f32 becomes unorm8.
//!
//! The sRGB curve needs `x^2.4`, which libm computes differently on different platforms. Here it is
//! evaluated once, in f64, by an exact procedure (`y^2.4 = y^2 * fifth_root(y^2)`, the root by a fixed
//! number of Newton steps) using only IEEE operations, and kept in two tables: the 256 decoded values
//! of an 8-bit code, and the 255 linear thresholds where encoding steps from one code to the next.
//! Encoding is then a search among thresholds, which is exactly "round 255 * srgb(x) to nearest".

use std::sync::OnceLock;

/// `y^(1/5)` for `y` in (0, 1], by Newton's method from 1.0 with a fixed step count (deterministic:
/// the same IEEE operations on every platform).
fn fifth_root(y: f64) -> f64 {
    let mut r = 1.0f64;
    for _ in 0..64 {
        let r2 = r * r;
        let r4 = r2 * r2;
        r = (4.0 * r + y / r4) / 5.0;
    }
    r
}

/// sRGB-encoded `c` in [0, 1] to linear, the exact IEC 61966-2-1 formula, in f64.
fn srgb_to_linear_f64(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        let y = (c + 0.055) / 1.055;
        let y2 = y * y;
        y2 * fifth_root(y2)
    }
}

struct Tables {
    decode: [f32; 256],
    /// `thresholds[k]`: the smallest linear value that encodes to code k + 1 (rounded to f32).
    thresholds: [f32; 255],
    unorm: [f32; 256],
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut decode = [0.0f32; 256];
        let mut unorm = [0.0f32; 256];
        for k in 0..256 {
            decode[k] = srgb_to_linear_f64(k as f64 / 255.0) as f32;
            unorm[k] = k as f32 / 255.0;
        }
        let mut thresholds = [0.0f32; 255];
        for (k, t) in thresholds.iter_mut().enumerate() {
            *t = srgb_to_linear_f64((k as f64 + 0.5) / 255.0) as f32;
        }
        Tables { decode, thresholds, unorm }
    })
}

/// Decodes an 8-bit sRGB code to linear.
#[inline]
#[must_use]
pub fn srgb8_to_linear(code: u8) -> f32 {
    tables().decode[code as usize]
}

/// Encodes linear `x` to the nearest 8-bit sRGB code; values outside [0, 1] clamp, NaN gives 0.
#[inline]
#[must_use]
pub fn linear_to_srgb8(x: f32) -> u8 {
    // Number of thresholds at or below x; NaN compares false everywhere, giving 0.
    tables().thresholds.partition_point(|&t| t <= x) as u8
}

/// An 8-bit unorm code to f32 (`code / 255`).
#[inline]
#[must_use]
pub fn unorm8_to_f32(code: u8) -> f32 {
    tables().unorm[code as usize]
}

/// f32 to unorm8: clamp to [0, 1] (NaN to 0), then round to nearest.
#[inline]
#[must_use]
pub fn f32_to_unorm8(x: f32) -> u8 {
    let c = if x > 0.0 { x.min(1.0) } else { 0.0 };
    (c * 255.0 + 0.5).floor() as u8
}

/// f32 to unorm16 (16-bit PNG output of float targets): clamp (NaN to 0), round to nearest.
#[inline]
#[must_use]
pub fn f32_to_unorm16(x: f32) -> u16 {
    let c = if x > 0.0 { x.min(1.0) } else { 0.0 };
    (c * 65535.0 + 0.5).floor() as u16
}

/// f32 to the nearest binary16 (ties to even) and back: what an `rgba16float` texel holds.
#[inline]
#[must_use]
pub fn round_to_f16(x: f32) -> f32 {
    half::f16::from_f32(x).to_f32()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_code() {
        for k in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb8_to_linear(k)), k, "code {k}");
        }
    }

    #[test]
    fn srgb_matches_reference_formula() {
        for k in 0..=255u8 {
            let c = k as f64 / 255.0;
            let reference = if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) };
            assert!((srgb8_to_linear(k) as f64 - reference).abs() < 1e-7, "code {k}");
        }
    }

    #[test]
    fn srgb_encode_is_nearest() {
        // Against the direct formula in f64 at many points away from the rounding boundaries.
        for i in 0..=10000 {
            let x = i as f32 / 10000.0;
            let xf = x as f64;
            let s = if xf <= 0.0031308 { xf * 12.92 } else { 1.055 * xf.powf(1.0 / 2.4) - 0.055 };
            let exact = s * 255.0;
            if (exact - exact.floor() - 0.5).abs() < 1e-4 {
                continue;
            }
            assert_eq!(linear_to_srgb8(x), exact.round() as u8, "x = {x}");
        }
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(2.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
    }

    #[test]
    fn unorm8_rounds_to_nearest_and_clamps() {
        for k in 0..=255u8 {
            assert_eq!(f32_to_unorm8(unorm8_to_f32(k)), k);
        }
        assert_eq!(f32_to_unorm8(0.5 / 255.0 - 1e-6), 0);
        assert_eq!(f32_to_unorm8(0.5 / 255.0 + 1e-6), 1);
        assert_eq!(f32_to_unorm8(-3.0), 0);
        assert_eq!(f32_to_unorm8(7.0), 255);
        assert_eq!(f32_to_unorm8(f32::NAN), 0);
        assert_eq!(f32_to_unorm8(f32::INFINITY), 255);
    }
}
