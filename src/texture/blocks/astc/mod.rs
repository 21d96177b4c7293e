//! ASTC LDR block decoding (Khronos Data Format Specification 1.3 §23, "ASTC Compressed Texture
//! Image Formats"), vendored from the `astc-decode` crate 0.3.1 (Weiyi Wang, Apache-2.0, itself a
//! port of the UNC Chapel Hill decoder; both notices follow). skyrast changes only the last step:
//! the crate rounds every texel to 8 bits, while the specification's result is the UNORM16
//! interpolation `floor((C0 * (64 - w) + C1 * w + 32) / 64)` with sRGB endpoints expanded as
//! `(e << 8) | 0x80` (§23.19), and a void-extent block's UNORM16 colour as stored (§23.23). What
//! the callers make of that value (the top 8 bits for sRGB, FP16 for linear) is in `mod.rs`.
//! Vendored rather than depended on for those lines alone; upstream's lints are left as they are.
#![allow(clippy::all, clippy::pedantic, unused_parens, dead_code)]

mod block_mode;
mod endpoints;
mod ise;
mod partition;
#[cfg(test)]
mod tests;

use block_mode::*;
use endpoints::*;
use ise::*;
use partition::*;

// Copyright 2021 Weiyi Wang
//
// Licensed under the Apache License, Version 2.0 (the "License");
// you may not use this file except in compliance with the License.
// You may obtain a copy of the License at
//
//    http://www.apache.org/licenses/LICENSE-2.0
//
// Unless required by applicable law or agreed to in writing, software
// distributed under the License is distributed on an "AS IS" BASIS,
// WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
// See the License for the specific language governing permissions and
// limitations under the License.

// The code is ported from an ASTC decoder in C++ with a few bug fixes.
// Here is the copyright notice from the original code:
//
// Copyright 2016 The University of North Carolina at Chapel Hill
//
// Licensed under the Apache License, Version 2.0 (the "License");
// you may not use this file except in compliance with the License.
// You may obtain a copy of the License at
//
//    http://www.apache.org/licenses/LICENSE-2.0
//
// Unless required by applicable law or agreed to in writing, software
// distributed under the License is distributed on an "AS IS" BASIS,
// WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
// See the License for the specific language governing permissions and
// limitations under the License.
//
// Please send all BUG REPORTS to <pavel@cs.unc.edu>.
// <http://gamma.cs.unc.edu/FasTC/>

/// Configuration for ASTC block footprint size
///
/// This struct provides predefined constants for supported footprint in the specification,
/// as well as a constructor for custom footprint. It is recommended to use only the predefined constants.
/// The constructor can be used when you want to pass in dimensions defined numerically in other file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Footprint {
    block_width: u32,
    block_height: u32,
}

impl Footprint {
    pub const ASTC_4X4: Footprint = Footprint { block_width: 4, block_height: 4 };
    pub const ASTC_5X4: Footprint = Footprint { block_width: 5, block_height: 4 };
    pub const ASTC_5X5: Footprint = Footprint { block_width: 5, block_height: 5 };
    pub const ASTC_6X5: Footprint = Footprint { block_width: 6, block_height: 5 };
    pub const ASTC_6X6: Footprint = Footprint { block_width: 6, block_height: 6 };
    pub const ASTC_8X5: Footprint = Footprint { block_width: 8, block_height: 5 };
    pub const ASTC_8X6: Footprint = Footprint { block_width: 8, block_height: 6 };
    pub const ASTC_10X5: Footprint = Footprint { block_width: 10, block_height: 5 };
    pub const ASTC_10X6: Footprint = Footprint { block_width: 10, block_height: 6 };
    pub const ASTC_8X8: Footprint = Footprint { block_width: 8, block_height: 8 };
    pub const ASTC_10X8: Footprint = Footprint { block_width: 10, block_height: 8 };
    pub const ASTC_10X10: Footprint = Footprint { block_width: 10, block_height: 10 };
    pub const ASTC_12X10: Footprint = Footprint { block_width: 12, block_height: 10 };
    pub const ASTC_12X12: Footprint = Footprint { block_width: 12, block_height: 12 };

    /// Constructs custom footprint. Panic if any of the dimensions is zero.
    pub fn new(block_width: u32, block_height: u32) -> Footprint {
        if block_width == 0 || block_height == 0 {
            panic!("Invalid block size")
        }
        Footprint { block_width, block_height }
    }
}

/// Decode an ASTC block from a 16-byte buffer.
///
///  - `input` contains the raw ASTC data for one block.
///  - `footprint` specifies the footprint size.
///  - `writer` is a function with signature `FnMut(x: u32, y: u32, color: [u16; 4])` (skyrast: UNORM16).
///     It is used to output decoded pixels.
///     This function will be called once for each pixel `(x, y)` in the rectangle
///     `[0, footprint.width()) * [0, footprint.height())`.
///     Each element in `color` represents the R, G, B, and A channel, respectively.
///  - returns `true` if the block is successfully decoded; `false` if the block contains illegal encoding.
pub fn astc_decode_block<F: FnMut(u32, u32, [u16; 4])>(
    input: &[u8; 16],
    footprint: Footprint,
    srgb: bool,
    mut writer: F,
) -> bool {
    let block_width = footprint.block_width;
    let block_height = footprint.block_height;
    let mut strm = InputBitStream::new(u128::from_le_bytes(*input));
    let weight_params = decode_block_info(&mut strm);

    // Was there an error?
    if weight_params.is_error {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    if weight_params.void_extent_ldr {
        fill_void_extent_ldr(&mut strm, &mut writer, block_width, block_height);
        return true;
    }

    if weight_params.void_extent_hdr {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    if weight_params.width > block_width {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    if weight_params.height > block_height {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    if weight_params.get_num_weight_values() > 64 {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    let n_weight_bits = weight_params.get_packed_bit_size();

    if !(24..=96).contains(&n_weight_bits) {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    // Read num partitions
    let n_partitions = (strm.read_bits(2) + 1) as usize;
    assert!(n_partitions <= 4);

    if n_partitions == 4 && weight_params.is_dual_plane {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    // Based on the number of partitions, read the color endpoint32 mode for
    // each partition.

    // Determine partitions, partition index, and color endpoint32 modes
    let plane_idx;
    let partition_index;
    let mut endpoint_mods = [0, 0, 0, 0];
    let endpoint_mods = &mut endpoint_mods[0..n_partitions];

    // Read extra config data...
    let mut base_cem = 0;
    if n_partitions == 1 {
        endpoint_mods[0] = strm.read_bits(4);
        partition_index = 0;
    } else {
        partition_index = strm.read_bits(10);
        base_cem = strm.read_bits(6);
    }
    let base_mode = base_cem & 3;

    let mut non_color_bits = n_weight_bits + strm.get_bits_read();

    // Consider extra bits prior to texel data...
    let mut extra_cem_bits = 0;
    if base_mode != 0 {
        match n_partitions {
            2 => extra_cem_bits += 2,
            3 => extra_cem_bits += 5,
            4 => extra_cem_bits += 8,
            _ => unreachable!(),
        }
    }
    non_color_bits += extra_cem_bits;

    // Do we have a dual plane situation?
    let mut plane_selector_bits = 0;
    if weight_params.is_dual_plane {
        plane_selector_bits = 2;
    }
    non_color_bits += plane_selector_bits;

    if non_color_bits >= 128 {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    // Read color data...
    let color_data_bits = 128 - non_color_bits;
    let endpoint_data = strm.read_bits128(color_data_bits);

    // Read the plane selection bits
    plane_idx = strm.read_bits(plane_selector_bits);

    // Read the rest of the cem
    if base_mode != 0 {
        let extra_cem = strm.read_bits(extra_cem_bits);
        let mut cem = (extra_cem << 6) | base_cem;
        cem >>= 2;

        let mut c = [false; 4];
        for c in &mut c[0..n_partitions] {
            *c = (cem & 1) != 0;
            cem >>= 1;
        }

        let mut m = [0; 4];
        for m in &mut m[0..n_partitions] {
            *m = cem & 3;
            cem >>= 2;
        }

        for (i, endpoint_mod) in endpoint_mods.iter_mut().enumerate() {
            *endpoint_mod = base_mode;
            if !c[i] {
                *endpoint_mod -= 1;
            }
            *endpoint_mod <<= 2;
            *endpoint_mod |= m[i];
        }
    } else if n_partitions > 1 {
        let cem = base_cem >> 2;
        endpoint_mods[0..n_partitions].fill(cem);
    }

    // Make sure everything up till here is sane.
    for &endpoint_mod in endpoint_mods.iter() {
        assert!(endpoint_mod < 16);
    }
    assert!(strm.get_bits_read() + weight_params.get_packed_bit_size() == 128);

    // Figure out how many color values we have
    let n_values = endpoint_mods.iter().map(|m| ((m >> 2) + 1) << 1).sum();

    if n_values > 18 || (n_values * 13 + 4) / 5 > color_data_bits {
        fill_error(&mut writer, block_width, block_height);
        return false;
    }

    // Decode color data
    let color_values = decode_color_values(endpoint_data, n_values, color_data_bits);

    let mut endpoints = [[[0; 4]; 2]; 4];
    let mut color_values_ptr = &color_values[0..n_values as usize];
    for i in 0..n_partitions {
        endpoints[i] = compute_endpoints(&mut color_values_ptr, endpoint_mods[i]);
    }

    // Read the texel weight data
    let mut texel_weight_data = u128::from_le_bytes(*input).reverse_bits();

    // Make sure that higher non-texel bits are set to zero
    texel_weight_data &= (1 << weight_params.get_packed_bit_size()) - 1;

    // Decode weight data
    let mut weight_stream = InputBitStream::new(texel_weight_data);
    let weights = unquantize_texel_weights(&mut weight_stream, &weight_params, block_width, block_height);

    // Now that we have endpoints and weights, we can interpolate and generate
    // the proper decoding...
    for j in 0..block_height {
        for i in 0..block_width {
            // skyrast: §23.21's small_block is "fewer than 31 texels" (upstream: < 32); no LDR
            // footprint has 31 or 32, so both read the same.
            let small = block_height * block_width < 31;
            let partition = select_2d_partition(partition_index, i, j, n_partitions, small);
            assert!(partition < n_partitions);

            let mut p = [0; 4];
            for (c, p) in p.iter_mut().enumerate() {
                // skyrast: §23.19's endpoint expansion. sRGB: (e << 8) | 0x80; otherwise bit
                // replication (e << 8) | e. Alpha is never sRGB.
                let expand = |e: u32| if srgb { (e << 8) | 0x80 } else { e * 0x101 };
                let c0 = expand(endpoints[partition][0][c] as u32);
                let c1 = expand(endpoints[partition][1][c] as u32);

                let mut plane = 0;
                if weight_params.is_dual_plane && (plane_idx & 3 == c as u32) {
                    plane = 1;
                }

                let weight = weights[plane][(j * block_width + i) as usize];
                *p = ((c0 * (64 - weight) + c1 * weight + 32) / 64) as u16;
            }

            writer(i, j, p);
        }
    }

    true
}

fn fill_void_extent_ldr<F: FnMut(u32, u32, [u16; 4])>(
    strm: &mut InputBitStream,
    writer: &mut F,
    block_width: u32,
    block_height: u32,
) {
    // Don't actually care about the void extent, just read the bits...
    for _ in 0..4 {
        strm.read_bits(13);
    }

    // skyrast: the constant colour is UNORM16 (Khronos Data Format 1.3 §23.23); the caller applies
    // the spec's sRGB or FP16 rule to it like to any interpolated value.
    let r = strm.read_bits(16);
    let g = strm.read_bits(16);
    let b = strm.read_bits(16);
    let a = strm.read_bits(16);

    for j in 0..block_height {
        for i in 0..block_width {
            writer(i, j, [r as u16, g as u16, b as u16, a as u16]);
        }
    }
}

fn fill_error<F: FnMut(u32, u32, [u16; 4])>(writer: &mut F, block_width: u32, block_height: u32) {
    for j in 0..block_height {
        for i in 0..block_width {
            writer(i, j, [0xFFFF, 0, 0xFFFF, 0xFFFF]);
        }
    }
}

// Replicates low num_bits such that [(to_bit - 1):(to_bit - num_bits)]
// is the same as [(num_bits - 1):0] and repeats all the way down.
