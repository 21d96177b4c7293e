//! WGSL's data packing and unpacking builtins (`pack4x8snorm`, `unpack2x16float`, `dot4I8Packed`, ...).

use super::round::{f16_bits_to_f32, f32_to_f16_bits, round};

// ---------------------------------------------------------------------------------------------------
// Packing (WGSL § Data Packing / Unpacking Built-in Functions).
// ---------------------------------------------------------------------------------------------------

/// `clamp(x, lo, hi)` with NaN taken as 0 (the project's choice; WGSL leaves it indeterminate).
#[inline]
fn clamp_nan0(x: f32, lo: f32, hi: f32) -> f32 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(lo, hi)
    }
}

/// WGSL `pack4x8snorm`: component i to bits 8i..8i+7 as the i8 `round(clamp(e, -1, 1) · 127)`.
#[must_use]
pub(crate) fn pack4x8snorm(e: [f32; 4]) -> u32 {
    let mut r = 0;
    for (i, v) in e.into_iter().enumerate() {
        let q = round(clamp_nan0(v, -1.0, 1.0) * 127.0) as i32;
        r |= ((q as u32) & 0xff) << (8 * i);
    }
    r
}

/// WGSL `pack4x8unorm`: component i to bits 8i..8i+7 as `round(clamp(e, 0, 1) · 255)`.
#[must_use]
pub(crate) fn pack4x8unorm(e: [f32; 4]) -> u32 {
    let mut r = 0;
    for (i, v) in e.into_iter().enumerate() {
        r |= (round(clamp_nan0(v, 0.0, 1.0) * 255.0) as u32) << (8 * i);
    }
    r
}

/// WGSL `pack2x16snorm`: component i to bits 16i..16i+15 as the i16 `round(clamp(e, -1, 1) · 32767)`.
#[must_use]
pub(crate) fn pack2x16snorm(e: [f32; 2]) -> u32 {
    let lo = round(clamp_nan0(e[0], -1.0, 1.0) * 32767.0) as i32;
    let hi = round(clamp_nan0(e[1], -1.0, 1.0) * 32767.0) as i32;
    ((lo as u32) & 0xffff) | ((hi as u32) << 16)
}

/// WGSL `pack2x16unorm`: component i to bits 16i..16i+15 as `round(clamp(e, 0, 1) · 65535)`.
#[must_use]
pub(crate) fn pack2x16unorm(e: [f32; 2]) -> u32 {
    let lo = round(clamp_nan0(e[0], 0.0, 1.0) * 65535.0) as u32;
    let hi = round(clamp_nan0(e[1], 0.0, 1.0) * 65535.0) as u32;
    lo | (hi << 16)
}

/// WGSL `pack2x16float`: each component as binary16 (nearest even; out of range gives ±inf, where WGSL
/// leaves the result indeterminate), component i in bits 16i..16i+15.
#[must_use]
pub(crate) fn pack2x16float(e: [f32; 2]) -> u32 {
    u32::from(f32_to_f16_bits(e[0])) | (u32::from(f32_to_f16_bits(e[1])) << 16)
}

/// WGSL `unpack4x8snorm`: byte i as i8 `v`, `max(v / 127, -1)`.
#[must_use]
pub(crate) fn unpack4x8snorm(e: u32) -> [f32; 4] {
    std::array::from_fn(|i| (f32::from((e >> (8 * i)) as u8 as i8) / 127.0).max(-1.0))
}

/// WGSL `unpack4x8unorm`: byte i as `v / 255`.
#[must_use]
pub(crate) fn unpack4x8unorm(e: u32) -> [f32; 4] {
    std::array::from_fn(|i| f32::from((e >> (8 * i)) as u8) / 255.0)
}

/// WGSL `unpack2x16snorm`: half i as i16 `v`, `max(v / 32767, -1)`.
#[must_use]
pub(crate) fn unpack2x16snorm(e: u32) -> [f32; 2] {
    std::array::from_fn(|i| (f32::from((e >> (16 * i)) as u16 as i16) / 32767.0).max(-1.0))
}

/// WGSL `unpack2x16unorm`: half i as `v / 65535`.
#[must_use]
pub(crate) fn unpack2x16unorm(e: u32) -> [f32; 2] {
    std::array::from_fn(|i| f32::from((e >> (16 * i)) as u16) / 65535.0)
}

/// WGSL `unpack2x16float`: half i as binary16, exactly (NaN payloads kept).
#[must_use]
pub(crate) fn unpack2x16float(e: u32) -> [f32; 2] {
    [f16_bits_to_f32(e as u16), f16_bits_to_f32((e >> 16) as u16)]
}

/// WGSL `pack4xI8`: the low 8 bits of component i to bits 8i..8i+7.
#[must_use]
pub(crate) fn pack4x_i8(e: [i32; 4]) -> u32 {
    pack4x_u8(e.map(|v| v as u32))
}

/// WGSL `pack4xU8`: the low 8 bits of component i to bits 8i..8i+7.
#[must_use]
pub(crate) fn pack4x_u8(e: [u32; 4]) -> u32 {
    e.iter().enumerate().fold(0, |r, (i, &v)| r | ((v & 0xff) << (8 * i)))
}

/// WGSL `pack4xI8Clamp`: component i clamped to [-128, 127], to bits 8i..8i+7.
#[must_use]
pub(crate) fn pack4x_i8_clamp(e: [i32; 4]) -> u32 {
    pack4x_i8(e.map(|v| v.clamp(-128, 127)))
}

/// WGSL `pack4xU8Clamp`: component i clamped to [0, 255], to bits 8i..8i+7.
#[must_use]
pub(crate) fn pack4x_u8_clamp(e: [u32; 4]) -> u32 {
    pack4x_u8(e.map(|v| v.min(255)))
}

/// WGSL `unpack4xI8`: byte i sign-extended.
#[must_use]
pub(crate) fn unpack4x_i8(e: u32) -> [i32; 4] {
    std::array::from_fn(|i| i32::from((e >> (8 * i)) as u8 as i8))
}

/// WGSL `unpack4xU8`: byte i zero-extended.
#[must_use]
pub(crate) fn unpack4x_u8(e: u32) -> [u32; 4] {
    std::array::from_fn(|i| (e >> (8 * i)) & 0xff)
}

/// WGSL `dot4I8Packed`: the dot product of the four signed bytes of each (|sum| ≤ 65536: no overflow).
#[must_use]
pub(crate) fn dot4_i8_packed(a: u32, b: u32) -> i32 {
    let (a, b) = (unpack4x_i8(a), unpack4x_i8(b));
    (0..4).map(|i| a[i] * b[i]).sum()
}

/// WGSL `dot4U8Packed`: the dot product of the four unsigned bytes of each (≤ 260100: no overflow).
#[must_use]
pub(crate) fn dot4_u8_packed(a: u32, b: u32) -> u32 {
    let (a, b) = (unpack4x_u8(a), unpack4x_u8(b));
    (0..4).map(|i| a[i] * b[i]).sum()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn float_packing() {
        assert_eq!(pack4x8unorm([0.0, 1.0, 0.5, -1.0]), 0x0080_ff00);
        assert_eq!(pack4x8unorm([f32::NAN, 2.0, 1.5 / 255.0, 2.5 / 255.0]), 0x0202_ff00);
        assert_eq!(pack4x8snorm([1.0, -1.0, 0.5, -2.0]), 0x8140_817f);
        assert_eq!(pack4x8snorm([f32::NAN, 0.5 / 127.0, -1.5 / 127.0, 0.0]), 0x00fe_0000);
        assert_eq!(pack2x16unorm([1.0, 0.5]), 0x8000_ffff);
        assert_eq!(pack2x16snorm([-1.0, 1.0]), 0x7fff_8001);
        assert_eq!(unpack4x8snorm(0x8081_7f00), [0.0, 1.0, -1.0, -1.0]);
        assert_eq!(unpack2x16snorm(0x8000_8001), [-1.0, -1.0]);
        assert_eq!(unpack4x8unorm(0xff00_80ff)[1], 128.0 / 255.0);
        for v in 0..=255u32 {
            let w = v * 0x0101_0101;
            assert_eq!(pack4x8unorm(unpack4x8unorm(w)), w);
            if v != 0x80 {
                assert_eq!(pack4x8snorm(unpack4x8snorm(w)), w);
            }
            let u = unpack4x8unorm(w);
            assert_eq!(u[0], (f64::from(v) / 255.0) as f32);
        }
        for v in 0..=0xffffu32 {
            let w = v | (v << 16);
            assert_eq!(pack2x16unorm(unpack2x16unorm(w)), w);
            if v != 0x8000 {
                assert_eq!(pack2x16snorm(unpack2x16snorm(w)), w);
            }
            assert!(same(f16_bits_to_f32(v as u16), unpack2x16float(w)[1]));
        }
        let mut rng = Rng(38);
        for _ in 0..N / 10 {
            // WGSL's formula in f32 (the product rounds before `round`).
            let e = [(rng.unit() * 3.0 - 1.5) as f32; 4].map(|x| x + (rng.unit() * 0.01) as f32);
            let want_u: u32 =
                (0..4).map(|i| ((e[i].clamp(0.0, 1.0) * 255.0).round_ties_even() as u32) << (8 * i)).sum();
            assert_eq!(pack4x8unorm(e), want_u);
            let want_s = (0..4).fold(0u32, |r, i| {
                let q = (e[i].clamp(-1.0, 1.0) * 127.0).round_ties_even() as i32;
                r | (((q as u32) & 0xff) << (8 * i))
            });
            assert_eq!(pack4x8snorm(e), want_s);
        }
    }

    #[test]
    fn integer_packing() {
        assert_eq!(pack4x_i8([1, -1, 127, -128]), 0x807f_ff01);
        assert_eq!(pack4x_i8([256, -129, 0, 0]), 0x0000_7f00);
        assert_eq!(pack4x_i8_clamp([1000, -1000, -1, 5]), 0x05ff_807f);
        assert_eq!(pack4x_u8([1, 2, 256 + 3, 0xffff_ffff]), 0xff03_0201);
        assert_eq!(pack4x_u8_clamp([1, 300, 255, u32::MAX]), 0xffff_ff01);
        assert_eq!(unpack4x_i8(0x807f_ff01), [1, -1, 127, -128]);
        assert_eq!(unpack4x_u8(0x807f_ff01), [1, 255, 127, 128]);
        assert_eq!(dot4_i8_packed(0x8080_8080, 0x8080_8080), 65536);
        assert_eq!(dot4_i8_packed(0x0102_03ff, 0x0101_0101), 1 + 2 + 3 - 1);
        assert_eq!(dot4_u8_packed(0xffff_ffff, 0xffff_ffff), 4 * 255 * 255);
        let mut rng = Rng(39);
        for _ in 0..N / 10 {
            let (a, b) = ((rng.next() >> 32) as u32, (rng.next() >> 32) as u32);
            assert_eq!(pack4x_i8(unpack4x_i8(a)), a);
            assert_eq!(pack4x_u8(unpack4x_u8(a)), a);
            let want: i32 = (0..4).map(|i| i32::from((a >> (8 * i)) as i8) * i32::from((b >> (8 * i)) as i8)).sum();
            assert_eq!(dot4_i8_packed(a, b), want);
            let want: u32 = (0..4).map(|i| ((a >> (8 * i)) & 0xff) * ((b >> (8 * i)) & 0xff)).sum();
            assert_eq!(dot4_u8_packed(a, b), want);
        }
    }
}
