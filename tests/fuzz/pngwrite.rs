//! A minimal PNG writer for the seeds the `image` crate cannot write (palettes, bit depths below 8,
//! Adam7 interlacing), and the chunk walker that recomputes CRCs after a mutation.
//!
//! Image data is stored uncompressed (deflate "stored" blocks), so a mutation of the body lands in
//! filter bytes and samples instead of breaking the zlib stream; rows cycle through the five filter
//! types so the decoder's unfiltering is exercised.

/// The CRC-32 (ISO 3309, as PNG uses it) table.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut n = 0;
    while n < 256 {
        let mut c = n as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        table[n] = c;
        n += 1;
    }
    table
};

pub fn crc32(parts: &[&[u8]]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for part in parts {
        for &b in *part {
            c = CRC_TABLE[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8);
        }
    }
    c ^ 0xffff_ffff
}

fn adler32(data: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in data {
        a = (a + u32::from(x)) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// A zlib stream of stored (uncompressed) deflate blocks.
fn zlib_stored(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let mut blocks = data.chunks(65535).peekable();
    if blocks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(block) = blocks.next() {
        out.push(u8::from(blocks.peek().is_none()));
        let len = block.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(block);
    }
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

/// LSB-first bit packing, as deflate writes.
struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn put(&mut self, value: u32, bits: u32) {
        self.acc |= u64::from(value) << self.n;
        self.n += bits;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    /// Huffman codes go most significant bit first.
    fn code(&mut self, code: u32, bits: u32) {
        let reversed = code.reverse_bits() >> (32 - bits);
        self.put(reversed, bits);
    }

    fn literal(&mut self, b: u8) {
        if b < 144 {
            self.code(0x30 + u32::from(b), 8);
        } else {
            self.code(0x190 + u32::from(b) - 144, 9);
        }
    }
}

/// A zlib stream of one fixed-Huffman block that codes runs of a repeated byte as matches at
/// distance 1: about 160:1 on constant rows, for decompression-bomb probes.
fn zlib_runs(data: &[u8]) -> Vec<u8> {
    // Length codes 257..=285: (code, base length, extra bits).
    const LENGTHS: [(u32, u32, u32); 29] = [
        (257, 3, 0),
        (258, 4, 0),
        (259, 5, 0),
        (260, 6, 0),
        (261, 7, 0),
        (262, 8, 0),
        (263, 9, 0),
        (264, 10, 0),
        (265, 11, 1),
        (266, 13, 1),
        (267, 15, 1),
        (268, 17, 1),
        (269, 19, 2),
        (270, 23, 2),
        (271, 27, 2),
        (272, 31, 2),
        (273, 35, 3),
        (274, 43, 3),
        (275, 51, 3),
        (276, 59, 3),
        (277, 67, 4),
        (278, 83, 4),
        (279, 99, 4),
        (280, 115, 4),
        (281, 131, 5),
        (282, 163, 5),
        (283, 195, 5),
        (284, 227, 5),
        (285, 258, 0),
    ];
    let mut bits = Bits { out: vec![0x78, 0x01], acc: 0, n: 0 };
    bits.put(1, 1); // final block
    bits.put(1, 2); // fixed Huffman
    let mut i = 0;
    while i < data.len() {
        let mut run = 0;
        while i > 0 && i + run < data.len() && data[i + run] == data[i - 1] && run < 258 {
            run += 1;
        }
        if run < 3 {
            bits.literal(data[i]);
            i += 1;
            continue;
        }
        let &(code, base, extra) = LENGTHS.iter().rev().find(|l| l.1 as usize <= run).expect("a length code");
        let run = if code == 285 { 258 } else { run.min(base as usize + (1 << extra) - 1) };
        if code < 280 {
            bits.code(code - 256, 7);
        } else {
            bits.code(0xc0 + code - 280, 8);
        }
        bits.put(run as u32 - base, extra);
        bits.code(0, 5); // distance 1
        i += run;
    }
    bits.code(0, 7); // end of block
    if bits.n > 0 {
        bits.put(0, 8 - bits.n);
    }
    let mut out = bits.out;
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

/// A grey 8-bit PNG of one value: small on disk, `w * h` bytes decoded.
pub fn constant_gray(w: u32, h: u32, value: u8) -> Vec<u8> {
    let row: Vec<u8> = std::iter::once(0).chain(std::iter::repeat_n(value, w as usize)).collect();
    let raw = row.repeat(h as usize);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &zlib_runs(&raw));
    chunk(&mut out, b"IEND", &[]);
    out
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    out.extend_from_slice(&crc32(&[kind, data]).to_be_bytes());
}

/// What to write: `samples(x, y)` gives the pixel's samples (palette index, or 1-4 channels) at the
/// bit depth.
pub struct PngSpec {
    pub width: u32,
    pub height: u32,
    pub bit_depth: u8,
    /// PNG colour type: 0 grey, 2 RGB, 3 palette, 4 grey+alpha, 6 RGBA.
    pub color_type: u8,
    pub interlace: bool,
    pub palette: Vec<[u8; 3]>,
    pub trns: Vec<u8>,
}

impl PngSpec {
    fn channels(&self) -> usize {
        match self.color_type {
            0 | 3 => 1,
            2 => 3,
            4 => 2,
            _ => 4,
        }
    }
}

/// Adam7: (x0, y0, dx, dy) of the seven passes.
const ADAM7: [(u32, u32, u32, u32); 7] =
    [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)];

fn pack_row(spec: &PngSpec, xs: &[u32], y: u32, samples: &impl Fn(u32, u32) -> Vec<u16>) -> Vec<u8> {
    let bits = usize::from(spec.bit_depth);
    let mut row = vec![0u8; (xs.len() * spec.channels() * bits).div_ceil(8)];
    let mut bit = 0usize;
    for &x in xs {
        for s in samples(x, y) {
            if bits == 16 {
                row[bit / 8..bit / 8 + 2].copy_from_slice(&s.to_be_bytes());
            } else {
                let v = (s as u8) & ((1u16 << bits) - 1) as u8;
                row[bit / 8] |= v << (8 - bits - bit % 8);
            }
            bit += bits;
        }
    }
    row
}

/// Appends `row` filtered with filter type `kind` (0-4) against `prev`.
fn filter_row(out: &mut Vec<u8>, kind: u8, row: &[u8], prev: &[u8], bpp: usize) {
    out.push(kind);
    for i in 0..row.len() {
        let a = if i >= bpp { row[i - bpp] } else { 0 };
        let b = prev.get(i).copied().unwrap_or(0);
        let c = if i >= bpp { prev.get(i - bpp).copied().unwrap_or(0) } else { 0 };
        let predictor = match kind {
            0 => 0,
            1 => a,
            2 => b,
            3 => ((u16::from(a) + u16::from(b)) / 2) as u8,
            _ => {
                let p = i16::from(a) + i16::from(b) - i16::from(c);
                let (pa, pb, pc) = ((p - i16::from(a)).abs(), (p - i16::from(b)).abs(), (p - i16::from(c)).abs());
                if pa <= pb && pa <= pc {
                    a
                } else if pb <= pc {
                    b
                } else {
                    c
                }
            }
        };
        out.push(row[i].wrapping_sub(predictor));
    }
}

pub fn encode(spec: &PngSpec, samples: impl Fn(u32, u32) -> Vec<u16>) -> Vec<u8> {
    let bpp = (spec.channels() * usize::from(spec.bit_depth)).div_ceil(8);
    let passes: Vec<(u32, u32, u32, u32)> = if spec.interlace { ADAM7.to_vec() } else { vec![(0, 0, 1, 1)] };
    let mut raw = Vec::new();
    let mut kind = 0u8;
    for (x0, y0, dx, dy) in passes {
        let xs: Vec<u32> = (x0..spec.width).step_by(dx as usize).collect();
        if xs.is_empty() {
            continue;
        }
        let mut prev: Vec<u8> = Vec::new();
        for y in (y0..spec.height).step_by(dy as usize) {
            let row = pack_row(spec, &xs, y, &samples);
            filter_row(&mut raw, kind, &row, &prev, bpp);
            kind = (kind + 1) % 5;
            prev = row;
        }
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&spec.width.to_be_bytes());
    ihdr.extend_from_slice(&spec.height.to_be_bytes());
    ihdr.extend_from_slice(&[spec.bit_depth, spec.color_type, 0, 0, u8::from(spec.interlace)]);
    chunk(&mut out, b"IHDR", &ihdr);
    if !spec.palette.is_empty() {
        chunk(&mut out, b"PLTE", &spec.palette.concat());
    }
    if !spec.trns.is_empty() {
        chunk(&mut out, b"tRNS", &spec.trns);
    }
    chunk(&mut out, b"IDAT", &zlib_stored(&raw));
    chunk(&mut out, b"IEND", &[]);
    out
}

/// Recomputes the CRC of every chunk whose length fits in `png`, so that a mutation inside a chunk
/// reaches the decoder instead of failing the checksum.
pub fn fix_crcs(png: &mut [u8]) {
    let mut at = 8usize;
    while at + 12 <= png.len() {
        let len = u32::from_be_bytes(png[at..at + 4].try_into().expect("4 bytes")) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|&e| e + 4 <= png.len()) else { return };
        let crc = crc32(&[&png[at + 4..end]]);
        png[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}
