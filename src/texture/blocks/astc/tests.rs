//! The vendored decoder against texture2ddecoder's, an independent port of another decoder
//! (Ishotihadus' mikunyan), over random blocks of every LDR footprint. texture2ddecoder rounds the
//! UNORM16 result of linear endpoint expansion to 8 bits, `(v * 255 + 32768) >> 16`, and reads a
//! void extent's colour as its top 8 bits; it does not detect every illegal encoding and decodes
//! HDR endpoint modes, so only blocks this decoder finds legal are compared, and only their texels
//! that are not the error colour. `tests/oracle/blocks.rs` holds the error colour itself, and the
//! exact values, to astcenc.

use super::{astc_decode_block, Footprint};
use crate::texture::blocks::ASTC_FOOTPRINTS;

fn random_block(seed: &mut u64) -> [u8; 16] {
    let mut b = [0u8; 16];
    for c in b.chunks_exact_mut(8) {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        c.copy_from_slice(&seed.to_le_bytes());
    }
    b
}

#[test]
fn random_blocks_match_texture2ddecoder() {
    let error = [0xFFFF, 0, 0xFFFF, 0xFFFF];
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let (mut legal, mut compared) = (0, 0);
    for (w, h) in ASTC_FOOTPRINTS.map(|(w, h)| (u32::from(w), u32::from(h))) {
        for _ in 0..2000 {
            let b = random_block(&mut seed);
            let mut ours = vec![[0u16; 4]; (w * h) as usize];
            if !astc_decode_block(&b, Footprint::new(w, h), false, |x, y, c| ours[(y * w + x) as usize] = c) {
                assert!(ours.iter().all(|c| *c == error), "{w}x{h} {b:02x?}: an illegal block is the error colour");
                continue;
            }
            legal += 1;
            let mut theirs = vec![0u32; (w * h) as usize];
            texture2ddecoder::decode_astc_block(&b, w as usize, h as usize, &mut theirs);
            let void = u16::from_le_bytes([b[0], b[1]]) & 0x1FF == 0x1FC;
            for (k, (o, t)) in ours.iter().zip(&theirs).enumerate() {
                if *o == error {
                    continue;
                }
                // texture2ddecoder packs B, G, R, A little-endian.
                let [tb, tg, tr, ta] = t.to_le_bytes();
                let eight = o.map(|v| if void { (v >> 8) as u8 } else { ((u32::from(v) * 255 + 32768) >> 16) as u8 });
                assert_eq!(eight, [tr, tg, tb, ta], "{w}x{h} block {b:02x?} texel {k}");
                compared += 1;
            }
        }
    }
    // Of 28000 random blocks about 1 in 8 is legal; most of their texels are compared.
    assert!(legal > 2500 && compared > 100_000, "{legal} legal blocks, {compared} texels compared");
}

/// A footprint of no texels is refused, either way round (the decoders' formats never make one).
#[test]
fn a_footprint_without_texels_is_refused() {
    for (w, h) in [(0, 4), (4, 0)] {
        assert!(std::panic::catch_unwind(|| Footprint::new(w, h)).is_err(), "{w}x{h}");
    }
}
