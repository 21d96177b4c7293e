//! EAC R11 (Khronos Data Format Specification 1.3 §21.3, "Format R11 EAC"), the one block format
//! decoded here by hand: the crates at hand round its 11-bit result to 8 bits, and skyrast keeps
//! all 11 (see `mod.rs`). RG11 is two R11 blocks, red first (§21.5).

/// §21.3's modifier table (the same as ETC2's alpha table, Table 104), indexed by the table codeword.
const MODIFIERS: [[i32; 8]; 16] = [
    [-3, -6, -9, -15, 2, 5, 8, 14],
    [-3, -7, -10, -13, 2, 6, 9, 12],
    [-2, -5, -8, -13, 1, 4, 7, 12],
    [-2, -4, -6, -13, 1, 3, 5, 12],
    [-3, -6, -8, -12, 2, 5, 7, 11],
    [-3, -7, -9, -11, 2, 6, 8, 10],
    [-4, -7, -8, -11, 3, 6, 7, 10],
    [-3, -5, -8, -11, 2, 4, 7, 10],
    [-2, -6, -8, -10, 1, 5, 7, 9],
    [-2, -5, -8, -10, 1, 4, 7, 9],
    [-2, -4, -8, -10, 1, 3, 7, 9],
    [-2, -5, -7, -10, 1, 4, 6, 9],
    [-3, -4, -7, -10, 2, 3, 6, 9],
    [-1, -2, -3, -10, 0, 1, 2, 9],
    [-4, -6, -8, -9, 3, 5, 7, 8],
    [-3, -5, -7, -9, 2, 4, 6, 8],
];

/// The sixteen 11-bit values (0..=2047) of one unsigned R11 block, row-major (`y * 4 + x`).
///
/// Byte 0 is the base codeword, byte 1 the multiplier (high nibble) and table index (low), then 48
/// bits of 3-bit indices, most significant first, in the specification's pixel order a, b, c, ...
/// which runs down the columns (pixel `i` is at x = i / 4, y = i % 4).
pub(super) fn r11(block: &[u8; 8]) -> [u16; 16] {
    let base = i32::from(block[0]);
    let multiplier = i32::from(block[1] >> 4);
    let table = &MODIFIERS[usize::from(block[1] & 15)];
    let bits = u64::from_be_bytes(*block);
    let mut out = [0u16; 16];
    for i in 0..16 {
        let modifier = table[((bits >> (45 - 3 * i)) & 7) as usize];
        // A zero multiplier is not an error in R11: the modifier is then used as it is, unscaled.
        let step = if multiplier == 0 { modifier } else { modifier * multiplier * 8 };
        let v = (base * 8 + 4 + step).clamp(0, 2047);
        out[(i % 4) * 4 + i / 4] = v as u16;
    }
    out
}

/// The sixteen values (-1023..=1023) of one signed R11 block (§21.4, "Format Signed R11 EAC"),
/// row-major: the base codeword is a signed byte (-128 read as -127), no `+ 4`, a zero multiplier
/// uses the modifier unscaled, and the result is clamped to [-1023, 1023]. Pixel order as [`r11`].
#[cfg(feature = "backend")]
pub(crate) fn s11(block: &[u8; 8]) -> [i16; 16] {
    let base = i32::from((block[0] as i8).max(-127));
    let multiplier = i32::from(block[1] >> 4);
    let table = &MODIFIERS[usize::from(block[1] & 15)];
    let bits = u64::from_be_bytes(*block);
    let mut out = [0i16; 16];
    for i in 0..16 {
        let modifier = table[((bits >> (45 - 3 * i)) & 7) as usize];
        let step = if multiplier == 0 { modifier } else { modifier * multiplier * 8 };
        let v = (base * 8 + step).clamp(-1023, 1023);
        out[(i % 4) * 4 + i / 4] = v as i16;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::r11;

    #[test]
    fn values_follow_the_specification_formula() {
        // Base 100, multiplier 2, table 0, every index 7 (modifier +14): 100 * 8 + 4 + 14 * 2 * 8.
        let mut b = [100u8, 0x20, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff];
        assert_eq!(r11(&b), [1028; 16]);
        // Multiplier 0: the modifier unscaled. Index 3 of table 0 is -15.
        b[1] = 0x00;
        b[2..].copy_from_slice(&[0b0110_1101, 0b1011_0110, 0xdb, 0x6d, 0xb6, 0xdb]);
        assert_eq!(r11(&b), [100 * 8 + 4 - 15; 16]);
        // Clamped at both ends.
        assert_eq!(r11(&[255, 0xf0, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff]), [2047; 16]);
        assert_eq!(r11(&[0, 0xf0, 0x6d, 0xb6, 0xdb, 0x6d, 0xb6, 0xdb]), [0; 16]);
    }

    /// `n` blocks of random bytes (xorshift64 from `seed`).
    fn random_blocks(mut seed: u64, n: usize) -> impl Iterator<Item = [u8; 8]> {
        (0..n).map(move |_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed.to_be_bytes()
        })
    }

    /// §21.3's value is ETC2's alpha (§21.2, the same modifier table) at eight times the precision:
    /// with a multiplier of 1 or more, an unclamped 8-bit alpha `u = base + modifier * multiplier`
    /// is `8u + 4` in 11 bits, and both clamp to their range. texture2ddecoder's ETC2 alpha
    /// decoder is the reference: every table entry at every pixel, then random blocks.
    #[test]
    fn values_are_etc2_alpha_at_eleven_bits() {
        let check = |alpha_block: [u8; 8]| {
            let mut block = [0u8; 16];
            block[..8].copy_from_slice(&alpha_block);
            let mut px = [0u32; 16];
            texture2ddecoder::decode_etc2_rgba8_block(&block, &mut px);
            let alpha = px.map(|p| (p >> 24) as i32);
            let from_r11 = r11(&alpha_block).map(|v| ((i32::from(v) - 4).div_euclid(8)).clamp(0, 255));
            assert_eq!(from_r11, alpha, "{alpha_block:02x?}");
        };
        for table in 0..16u8 {
            for index in 0..8u64 {
                // Every pixel with this index: 16 copies of 3 bits.
                let indices = (0..16).fold(0u64, |bits, _| bits << 3 | index);
                let mut block = [128, 0x10 | table, 0, 0, 0, 0, 0, 0];
                block[2..].copy_from_slice(&indices.to_be_bytes()[2..]);
                check(block);
            }
        }
        for mut block in random_blocks(0x1234_5678, 2000) {
            if block[1] >> 4 == 0 {
                // Multiplier 1: ETC2 alpha keeps the base for 0, R11 scales the modifier by 1/8.
                block[1] |= 0x10;
            }
            check(block);
        }
    }

    /// §21.4: a signed block is an unsigned one whose base is 128 higher, less 1028 (no `+ 4`),
    /// clamped to [-1023, 1023] instead; a base of -128 is read as -127.
    #[cfg(feature = "backend")]
    #[test]
    fn signed_values_follow_the_unsigned_ones() {
        use super::s11;
        for (k, mut signed) in random_blocks(0x0bad_cafe, 4000).enumerate() {
            if k % 50 == 0 {
                signed[0] = 0x80;
            }
            let base = (signed[0] as i8).max(-127);
            let mut unsigned = signed;
            unsigned[0] = (i16::from(base) + 128) as u8;
            let (s, u) = (s11(&signed), r11(&unsigned));
            for (&s, &u) in s.iter().zip(&u) {
                let (s, u) = (i32::from(s), i32::from(u));
                match u {
                    2047 => assert!(s >= 1019, "{signed:02x?}: {s} {u}"),
                    0 => assert_eq!(s, -1023, "{signed:02x?}"),
                    _ => assert_eq!(s, (u - 1028).clamp(-1023, 1023), "{signed:02x?}"),
                }
            }
        }
    }

    #[test]
    fn pixels_run_down_the_columns() {
        // Only pixel b (the second index, x 0 y 1) has index 4 (+2); the rest index 0 (-3).
        let b = [64u8, 0x10, 0b0001_0000, 0, 0, 0, 0, 0];
        let v = r11(&b);
        assert_eq!(v[4], 64 * 8 + 4 + 2 * 8);
        assert!(v.iter().enumerate().all(|(i, &x)| i == 4 || x == 64 * 8 + 4 - 3 * 8), "{v:?}");
    }
}
