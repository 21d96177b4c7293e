//! Partition selection by the hash function (Khronos Data Format 1.3 §23.21), in 2D: skyrast
//! decodes the LDR profile, whose blocks are 2D only (§23.25), so upstream's z terms, 0 for every
//! 2D texel, are left out (with the seeds and shift only they read).
//! Part of the ASTC decoder vendored from `astc-decode` 0.3.1 (Apache-2.0; see `mod.rs`), split by
//! concept to keep files short; the code is upstream's.
#![allow(clippy::all, clippy::pedantic, unused_parens, dead_code, unused_imports)]

use std::convert::TryFrom;

pub(super) fn hash52(p: u32) -> u32 {
    let mut p = std::num::Wrapping(p);
    p ^= p >> 15;
    p -= p << 17;
    p += p << 7;
    p += p << 4;
    p ^= p >> 5;
    p += p << 16;
    p ^= p >> 7;
    p ^= p >> 3;
    p ^= p << 6;
    p ^= p >> 17;
    p.0
}

pub(super) fn select_partition(
    mut seed: u32,
    mut x: u32,
    mut y: u32,
    partition_count: usize,
    small_block: bool,
) -> usize {
    if 1 == partition_count {
        return 0;
    }

    if small_block {
        x <<= 1;
        y <<= 1;
    }

    seed += (partition_count as u32 - 1) * 1024;

    let rnum = hash52(seed);
    let mut seed1 = (rnum & 0xF) as u8;
    let mut seed2 = ((rnum >> 4) & 0xF) as u8;
    let mut seed3 = ((rnum >> 8) & 0xF) as u8;
    let mut seed4 = ((rnum >> 12) & 0xF) as u8;
    let mut seed5 = ((rnum >> 16) & 0xF) as u8;
    let mut seed6 = ((rnum >> 20) & 0xF) as u8;
    let mut seed7 = ((rnum >> 24) & 0xF) as u8;
    let mut seed8 = ((rnum >> 28) & 0xF) as u8;

    seed1 = seed1 * seed1;
    seed2 = seed2 * seed2;
    seed3 = seed3 * seed3;
    seed4 = seed4 * seed4;
    seed5 = seed5 * seed5;
    seed6 = seed6 * seed6;
    seed7 = seed7 * seed7;
    seed8 = seed8 * seed8;

    let sh1: i32;
    let sh2: i32;
    if seed & 1 != 0 {
        sh1 = if seed & 2 != 0 { 4 } else { 5 };
        sh2 = if partition_count == 3 { 6 } else { 5 };
    } else {
        sh1 = if partition_count == 3 { 6 } else { 5 };
        sh2 = if seed & 2 != 0 { 4 } else { 5 };
    }

    seed1 >>= sh1;
    seed2 >>= sh2;
    seed3 >>= sh1;
    seed4 >>= sh2;
    seed5 >>= sh1;
    seed6 >>= sh2;
    seed7 >>= sh1;
    seed8 >>= sh2;

    let mut a = seed1 as u32 * x + seed2 as u32 * y + (rnum >> 14);
    let mut b = seed3 as u32 * x + seed4 as u32 * y + (rnum >> 10);
    let mut c = seed5 as u32 * x + seed6 as u32 * y + (rnum >> 6);
    let mut d = seed7 as u32 * x + seed8 as u32 * y + (rnum >> 2);

    a &= 0x3F;
    b &= 0x3F;
    c &= 0x3F;
    d &= 0x3F;

    if partition_count < 4 {
        d = 0;
    }

    if partition_count < 3 {
        c = 0;
    }

    if a >= b && a >= c && a >= d {
        0
    } else if b >= c && b >= d {
        1
    } else if c >= d {
        2
    } else {
        3
    }
}

pub(super) fn select_2d_partition(seed: u32, x: u32, y: u32, partition_count: usize, small_block: bool) -> usize {
    select_partition(seed, x, y, partition_count, small_block)
}
