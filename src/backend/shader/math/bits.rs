//! WGSL's integer bit builtins (`countOneBits`, `firstLeadingBit`, `extractBits`, `insertBits`, ...).

// ---------------------------------------------------------------------------------------------------
// Bit functions (WGSL § Bit Reinterpretation / Integer Built-in Functions). The i32 forms of
// countOneBits, countLeadingZeros, countTrailingZeros, reverseBits and insertBits are these on the
// bit-cast value (`x as u32`, result `as i32`).
// ---------------------------------------------------------------------------------------------------

/// WGSL `countOneBits`.
#[must_use]
#[inline]
pub(crate) fn count_one_bits(e: u32) -> u32 {
    e.count_ones()
}

/// WGSL `countLeadingZeros` (32 for 0).
#[must_use]
#[inline]
pub(crate) fn count_leading_zeros(e: u32) -> u32 {
    e.leading_zeros()
}

/// WGSL `countTrailingZeros` (32 for 0).
#[must_use]
#[inline]
pub(crate) fn count_trailing_zeros(e: u32) -> u32 {
    e.trailing_zeros()
}

/// WGSL `reverseBits`.
#[must_use]
#[inline]
pub(crate) fn reverse_bits(e: u32) -> u32 {
    e.reverse_bits()
}

/// WGSL `firstLeadingBit` on u32: the index of the most significant 1 bit; `0xFFFF_FFFF` (-1) for 0.
#[must_use]
#[inline]
pub(crate) fn first_leading_bit_u32(e: u32) -> u32 {
    if e == 0 {
        u32::MAX
    } else {
        31 - e.leading_zeros()
    }
}

/// WGSL `firstLeadingBit` on i32: the index of the most significant bit that differs from the sign bit
/// (the highest 1 for positive, the highest 0 for negative); -1 for 0 and -1.
#[must_use]
#[inline]
pub(crate) fn first_leading_bit_i32(e: i32) -> i32 {
    let u = if e < 0 { !e as u32 } else { e as u32 };
    if u == 0 {
        -1
    } else {
        31 - u.leading_zeros() as i32
    }
}

/// WGSL `firstTrailingBit` on u32: the index of the least significant 1 bit; `0xFFFF_FFFF` for 0.
#[must_use]
#[inline]
pub(crate) fn first_trailing_bit_u32(e: u32) -> u32 {
    if e == 0 {
        u32::MAX
    } else {
        e.trailing_zeros()
    }
}

/// WGSL's clamping of `offset` and `count`: `o = min(offset, 32)`, `c = min(count, 32 - o)`.
#[inline]
fn bit_range(offset: u32, count: u32) -> (u32, u32) {
    let o = offset.min(32);
    (o, count.min(32 - o))
}

/// The low `c` bits set (`c` ≤ 32).
#[inline]
fn low_mask(c: u32) -> u32 {
    if c >= 32 {
        u32::MAX
    } else {
        (1 << c) - 1
    }
}

/// WGSL `extractBits` on u32: bits `o..o+c` of `e`, zero-extended; 0 when `c` is 0.
#[must_use]
pub(crate) fn extract_bits_u32(e: u32, offset: u32, count: u32) -> u32 {
    let (o, c) = bit_range(offset, count);
    if c == 0 {
        return 0;
    }
    // c ≥ 1 implies o ≤ 31: the shift is in range.
    (e >> o) & low_mask(c)
}

/// WGSL `extractBits` on i32: bits `o..o+c` of `e`, sign-extended from bit `c - 1`; 0 when `c` is 0.
#[must_use]
pub(crate) fn extract_bits_i32(e: i32, offset: u32, count: u32) -> i32 {
    let (o, c) = bit_range(offset, count);
    if c == 0 {
        return 0;
    }
    // Move the field to the top, then shift it down arithmetically: both shifts are in 0..=31.
    (e << (32 - o - c)) >> (32 - c)
}

/// WGSL `insertBits`: `e` with bits `o..o+c` replaced by the low `c` bits of `newbits`; `e` when `c` is 0.
#[must_use]
pub(crate) fn insert_bits(e: u32, newbits: u32, offset: u32, count: u32) -> u32 {
    let (o, c) = bit_range(offset, count);
    if c == 0 {
        return e;
    }
    let mask = low_mask(c) << o;
    (e & !mask) | ((newbits << o) & mask)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    #[test]
    fn bit_functions() {
        let mut rng = Rng(40);
        for i in 0..N / 10 {
            let e = match i % 4 {
                0 => (rng.next() >> 32) as u32,
                1 => 1 << (rng.next() % 32),
                2 => u32::MAX << (rng.next() % 32),
                _ => [0, 1, u32::MAX, 0x8000_0000, 0x7fff_ffff][i % 5],
            };
            let n = |f: &dyn Fn(u32) -> bool| (0..32).filter(|&b| f(b)).collect::<Vec<u32>>();
            let ones = n(&|b| e >> b & 1 == 1);
            assert_eq!(count_one_bits(e), ones.len() as u32);
            assert_eq!(first_leading_bit_u32(e), ones.last().copied().unwrap_or(u32::MAX));
            assert_eq!(first_trailing_bit_u32(e), ones.first().copied().unwrap_or(u32::MAX));
            assert_eq!(count_leading_zeros(e), ones.last().map_or(32, |&b| 31 - b));
            assert_eq!(count_trailing_zeros(e), ones.first().copied().unwrap_or(32));
            let rev = (0..32).fold(0u32, |r, b| r | ((e >> b & 1) << (31 - b)));
            assert_eq!(reverse_bits(e), rev);
            let s = e as i32;
            let diff = n(&|b| (e >> b & 1) != (e >> 31));
            assert_eq!(first_leading_bit_i32(s), diff.last().map_or(-1, |&b| b as i32), "{e:#x}");
            let (offset, count) = ((rng.next() % 40) as u32, (rng.next() % 40) as u32);
            let (o, c) = (offset.min(32), count.min(32 - offset.min(32)));
            let field: Vec<u32> = (0..c).map(|j| e >> (o + j) & 1).collect();
            let want_u = field.iter().enumerate().fold(0u32, |r, (j, &bit)| r | (bit << j));
            assert_eq!(extract_bits_u32(e, offset, count), want_u, "{e:#x} {offset} {count}");
            let want_i = if c == 0 {
                0
            } else {
                let top = field[c as usize - 1];
                (c..32).fold(want_u, |r, j| r | (top << j)) as i32
            };
            assert_eq!(extract_bits_i32(s, offset, count), want_i, "{e:#x} {offset} {count}");
            let nb = (rng.next() >> 32) as u32;
            let want = (0..32).fold(0u32, |r, b| {
                let bit = if b >= o && b < o + c { nb >> (b - o) & 1 } else { e >> b & 1 };
                r | (bit << b)
            });
            assert_eq!(insert_bits(e, nb, offset, count), want, "{e:#x} {nb:#x} {offset} {count}");
        }
        assert_eq!(first_leading_bit_i32(-1), -1);
        assert_eq!(first_leading_bit_i32(0), -1);
        assert_eq!(first_leading_bit_i32(i32::MIN), 30);
        assert_eq!(extract_bits_u32(0xffff_ffff, 32, 5), 0);
        assert_eq!(extract_bits_i32(-1, 0, 32), -1);
        assert_eq!(insert_bits(0, 0xffff_ffff, 0, 32), 0xffff_ffff);
    }
}
