//! Vector helpers with a fixed order of IEEE operations.
//!
//! glam's reductions (`dot`, `length`, `Mat4 * Vec4`) may order their additions differently between
//! its SIMD and scalar backends. Per-vertex and per-pixel code calls these instead, so the oracle's
//! bytes depend only on the IEEE operations written here, left to right, with no fused multiply-add.

use glam::{Mat4, Vec3, Vec4};

/// `a.x*b.x + a.y*b.y + a.z*b.z`, summed left to right.
#[inline]
#[must_use]
pub fn dot3(a: Vec3, b: Vec3) -> f32 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `v / sqrt(dot3(v, v))`; the zero vector gives NaNs, as a shader's `normalize` may.
#[inline]
#[must_use]
pub fn normalize3(v: Vec3) -> Vec3 {
    let inv = 1.0 / dot3(v, v).sqrt();
    Vec3::new(v.x * inv, v.y * inv, v.z * inv)
}

/// `m * v` as columns: `c0*v.x + c1*v.y + c2*v.z + c3*v.w`, each row summed left to right.
#[inline]
#[must_use]
pub fn transform4(m: &Mat4, v: Vec4) -> Vec4 {
    let c = m.to_cols_array();
    let row = |r: usize| c[r] * v.x + c[4 + r] * v.y + c[8 + r] * v.z + c[12 + r] * v.w;
    Vec4::new(row(0), row(1), row(2), row(3))
}

/// The upper 3x3 of `m` applied to `v` (a direction: no translation), in the order of [`transform4`].
#[inline]
#[must_use]
pub fn transform3(m: &Mat4, v: Vec3) -> Vec3 {
    let c = m.to_cols_array();
    let row = |r: usize| c[r] * v.x + c[4 + r] * v.y + c[8 + r] * v.z;
    Vec3::new(row(0), row(1), row(2))
}

/// `m * v` for a rotation (the animated sky's): `c0*v.x + c1*v.y + c2*v.z`, each row summed left to
/// right, as [`transform3`].
#[inline]
#[must_use]
pub fn rotate3(m: &glam::Mat3, v: Vec3) -> Vec3 {
    let (a, b, c) = (m.x_axis, m.y_axis, m.z_axis);
    Vec3::new(a.x * v.x + b.x * v.y + c.x * v.z, a.y * v.x + b.y * v.y + c.y * v.z, a.z * v.x + b.z * v.y + c.z * v.z)
}

/// WGSL `reflect(i, n)`: `i - 2 * dot(n, i) * n`.
#[inline]
#[must_use]
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    let d = 2.0 * dot3(n, i);
    Vec3::new(i.x - d * n.x, i.y - d * n.y, i.z - d * n.z)
}

/// The filter weight `x - floor(x)` of a coordinate `x` with `fx = floor(x)`: in `[0, 1)` for every
/// finite `x`, and 0 where `x` is infinite or NaN, so a non-finite texture coordinate reads a texel, as
/// a GPU's does, instead of spreading NaN into the colour (docs/DESIGN.md §10). Finite inputs give
/// exactly `x - fx`: the bytes of every finite sample are unchanged.
#[inline]
#[must_use]
pub fn filter_weight(x: f32, fx: f32) -> f32 {
    let a = x - fx;
    if a >= 0.0 {
        a
    } else {
        0.0
    }
}

/// IEEE `floor`, bit for bit (including -0.0 and NaN), without a libm call: on baseline x86_64 (no
/// SSE4.1 `roundss`) `f32::floor` is a function call, too slow for per-texel code.
#[inline]
#[must_use]
pub fn floor(x: f32) -> f32 {
    // From 2^23 on every f32 is an integer; this also passes infinities and NaN through.
    if !(x.abs() < 8_388_608.0) || x == 0.0 {
        return x;
    }
    // SAFETY: |x| < 2^23 here: finite and in i32's range.
    let t = unsafe { x.to_int_unchecked::<i32>() } as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// [`floor`] without branches, for lane loops the compiler vectorises: the same value for every
/// input.
#[inline(always)]
pub(crate) fn floor_lane(x: f32) -> f32 {
    let small = x.abs() < 8_388_608.0;
    // SAFETY: 0 or a value below 2^23 in magnitude: finite and in i32's range (so no saturating
    // conversion, which does not vectorise well).
    let t = unsafe { (if small { x } else { 0.0 }).to_int_unchecked::<i32>() } as f32;
    let t = if t > x { t - 1.0 } else { t };
    if small && x != 0.0 {
        t
    } else {
        x
    }
}

/// [`floor_lane`], or with `ROUNDS` (a loop compiled for a level with SSE4.1's `roundps`: AVX2
/// and AVX-512, `simd::Level::rounds`) `f32::floor`, which is that one instruction there. Both
/// are IEEE 754's roundToIntegralTowardNegative, so the value is the same for every input
/// (`floor_lane_is_floor_bit_for_bit`). A const parameter, so that each loop has one or the other.
#[inline(always)]
pub(crate) fn floor_lane_at<const ROUNDS: bool>(x: f32) -> f32 {
    if ROUNDS {
        x.floor()
    } else {
        floor_lane(x)
    }
}

/// The largest magnitude [`i64_to_f32`] takes: 2^51.
pub const I64_TO_F32_LIMIT: i64 = 1 << 51;

/// `x as f32` for `|x| <= 2^51`, through f64: adding `x` to the bits of 2^52 + 2^51 and subtracting
/// that value gives `x` exactly as f64, whose one rounding to f32 is `x as f32`'s. The same value
/// in a form SSE2 and AVX2 vectorise (they have no i64-to-float conversion, so `as f32` in a lane
/// loop becomes one scalar conversion per lane).
#[inline(always)]
#[must_use]
pub fn i64_to_f32(x: i64) -> f32 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    debug_assert!(x.abs() <= I64_TO_F32_LIMIT);
    (f64::from_bits((x as u64).wrapping_add(MAGIC.to_bits())) - MAGIC) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_lane_is_floor_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
        ];
        let mut seed = 0x1234_5678u32;
        let more = (0..100_000).map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            f32::from_bits(seed)
        });
        for x in specials.into_iter().chain(more) {
            assert_eq!(floor_lane(x).to_bits(), floor(x).to_bits(), "{x:e}");
        }
    }

    #[test]
    fn floor_matches_std_bit_for_bit() {
        let mut cases =
            vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 8_388_607.5, -8_388_607.5, 8_388_608.0, 1e30, -1e30];
        cases.extend([f32::INFINITY, f32::NEG_INFINITY, f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, -1e-45]);
        cases.extend([f32::from_bits(0x3f7f_ffff), -f32::from_bits(0x3f7f_ffff), f32::MAX, f32::MIN]);
        // A sweep of bit patterns over the whole range.
        let mut b = 0u32;
        while b < u32::MAX - 7919 * 1013 {
            cases.push(f32::from_bits(b));
            b += 7919 * 1013;
        }
        for x in cases {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e})");
        }
        assert!(floor(f32::NAN).is_nan());
    }

    #[test]
    fn i64_to_f32_is_as_f32_bit_for_bit() {
        let limit = I64_TO_F32_LIMIT;
        let mut edges = vec![0, 1, -1, limit, -limit, limit - 1, 1 - limit, 1 << 24, (1 << 24) + 1, -(1 << 24) - 1];
        // Halfway cases of every exponent: the tie must go to even, as `as f32` does.
        for e in 24..51 {
            edges.extend([
                (1i64 << e) + (1 << (e - 24)),
                (1i64 << e) + 3 * (1 << (e - 24)),
                -(1i64 << e) - (1 << (e - 24)),
            ]);
        }
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let random = (0..1_000_000).map(|k| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            // Every magnitude up to the limit.
            let x = (seed >> (13 + k % 51)) as i64;
            if k % 2 == 0 {
                x
            } else {
                -x
            }
        });
        for x in edges.into_iter().chain(random) {
            assert_eq!(i64_to_f32(x).to_bits(), (x as f32).to_bits(), "{x}");
        }
    }
}
