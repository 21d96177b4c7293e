//! Step 2 of the lane kernel (`cube::lanes`): each lane's four taps read and filtered, for lanes
//! whose taps all lie on their face (docs/DESIGN.md §7).
//!
//! On AVX2 and AVX-512 the taps are gathered, 8 or 16 lanes an instruction: the texels from the
//! one array that holds all six faces, then, for 8-bit storage, each channel's linear value from
//! the exact decode table. Lanes whose taps lie in a few texels (a magnified sky) take them by
//! permutes from a window of texels read and decoded once instead. A gather only loads, so it reads
//! the same values a plain loop does; the filter is `lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)`
//! with `lerp(x, y, w) = x + (y - x) * w` per channel, `sample_linear`'s operations in its order,
//! as separate multiplies and adds (the compiler never fuses intrinsics into FMA). The plain loop
//! is the reference of both and runs on every other level.

use super::{CubeMap, Faces};
use crate::pipeline::shader::{ColorLanes, MAX_BATCH_LANES as MAX_LANES};
use crate::pipeline::target::TextureFormat;
use crate::simd::Level;

/// Lane loops run over whole vectors of the widest width (16 lanes); lanes past the last in use
/// compute on whatever they hold and are never read.
pub(super) const LANE_CHUNK: usize = 16;
const _: () = assert!(MAX_LANES.is_multiple_of(LANE_CHUNK));

/// Step 1's result: per lane, the storage index of its first tap (`t00`; 0 for a lane not
/// `inside`), that tap's row and column in the storage seen as one image of six faces stacked
/// (`face * N + j`, `i`), its weights, and whether all four taps lie on its face.
pub(super) struct Taps {
    pub(super) first: [i32; MAX_LANES],
    pub(super) row: [i32; MAX_LANES],
    pub(super) col: [i32; MAX_LANES],
    pub(super) a: [f32; MAX_LANES],
    pub(super) b: [f32; MAX_LANES],
    pub(super) inside: [bool; MAX_LANES],
}

impl Taps {
    pub(super) const fn new() -> Self {
        Self {
            first: [0; MAX_LANES],
            row: [0; MAX_LANES],
            col: [0; MAX_LANES],
            a: [0.0; MAX_LANES],
            b: [0.0; MAX_LANES],
            inside: [false; MAX_LANES],
        }
    }
}

/// Each channel's decode table of an 8-bit format: sRGB colour and linear alpha, or all linear.
fn decode_tables(format: TextureFormat) -> [&'static [f32; 256]; 4] {
    let (srgb, unorm, _) = crate::color::tables();
    if format == TextureFormat::Rgba8UnormSrgb {
        [srgb, srgb, srgb, unorm]
    } else {
        [unorm; 4]
    }
}

#[cfg(target_arch = "x86_64")]
/// Texels per segment of [`Decoded`].
const SEG: usize = 32;
#[cfg(target_arch = "x86_64")]
/// Texels a slot of [`Decoded`] holds: its segment's and the next 16 where the row has them, so
/// that every window (of 8 or 16 texels) starting in a segment lies in its slot.
const SPAN: usize = SEG + 16;
#[cfg(target_arch = "x86_64")]
/// Segments [`Decoded`] holds: 64 consecutive rows of 4 consecutive segments each, 192 KiB.
const SLOTS: usize = 256;

#[cfg(target_arch = "x86_64")]
/// Each thread's 8-bit texels decoded, kept between calls: segments of `SEG` texels of a row of
/// the stacked storage (`face * N + j`), each channel's linear values from the decode tables.
/// Neighbouring pixels read the same texels, and a window (`Rows`) read once per few groups of
/// lanes decoded each texel about eight times a frame by gathers from the tables; from here a
/// window is loads. Slot `(row % 64) * 4 + segment % 4`, tagged with the cube's id
/// ([`CubeMap::id`], fresh for every set of texels and format) and the row and segment, so a value
/// is found again only for the texels it was decoded from: the same loads and tables, the same
/// bits (docs/DESIGN.md §7).
pub(super) struct Decoded {
    tags: [(u64, u32); SLOTS],
    values: [[[f32; SPAN]; 4]; SLOTS],
}

#[cfg(target_arch = "x86_64")]
impl Decoded {
    fn new() -> Box<Self> {
        Box::new(Self { tags: [(0, 0); SLOTS], values: [[[0.0; SPAN]; 4]; SLOTS] })
    }
}

#[cfg(target_arch = "x86_64")]
thread_local! {
    static DECODED: std::cell::RefCell<Box<Decoded>> = std::cell::RefCell::new(Decoded::new());
}

/// Filters the first `n` lanes of `taps` (a multiple of [`LANE_CHUNK`]) into `out` at `level`;
/// lanes not `inside` get a value of texel 0 that the caller replaces.
pub(super) fn filter_taps(cube: &CubeMap, taps: &Taps, n: usize, out: &mut ColorLanes, level: Level) {
    debug_assert!(n.is_multiple_of(LANE_CHUNK) && n <= MAX_LANES);
    let size = cube.size as usize;
    // Every index read is t00 + {0, 1, N, N + 1} with t00 inside a face with room for all four,
    // or 0 + those, which six faces of N * N >= N + 2 texels also hold.
    debug_assert!(taps.first[..n].iter().all(|&i| i >= 0 && (i as usize) + size + 1 < 6 * size * size));
    match &cube.faces {
        Faces::Eight(texels) => {
            let tables = decode_tables(cube.format);
            match level {
                // SAFETY: the CPU has the level's features (`Level::available`); indices as above;
                // `decoded` is this thread's, holding only values of its ids' texels and tables.
                #[cfg(target_arch = "x86_64")]
                Level::Avx512 => DECODED.with_borrow_mut(|decoded| unsafe {
                    x86::eight_avx512(texels, size, taps, n, &tables, (&mut **decoded, cube.id), out)
                }),
                // SAFETY: as above.
                #[cfg(target_arch = "x86_64")]
                Level::Avx2 => DECODED.with_borrow_mut(|decoded| unsafe {
                    x86::eight_avx2(texels, size, taps, n, &tables, (&mut **decoded, cube.id), out)
                }),
                _ => eight_plain(texels, size, taps, n, &tables, out),
            }
        }
        Faces::Float(texels) => match level {
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => unsafe { x86::float_avx512(texels, size, taps, n, out) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => unsafe { x86::float_avx2(texels, size, taps, n, out) },
            _ => float_plain(texels, size, taps, n, out),
        },
    }
}

/// `x + (y - x) * w`.
#[inline(always)]
fn lerp(x: f32, y: f32, w: f32) -> f32 {
    x + (y - x) * w
}

/// The reference: 8-bit taps decoded through `tables`, lane by lane.
#[allow(clippy::needless_range_loop)] // a lane indexes five arrays
fn eight_plain(
    texels: &[[u8; 4]],
    size: usize,
    taps: &Taps,
    n: usize,
    tables: &[&[f32; 256]; 4],
    out: &mut ColorLanes,
) {
    for k in 0..n {
        let i = taps.first[k] as usize;
        let t = [texels[i], texels[i + 1], texels[i + size], texels[i + size + 1]];
        for (c, table) in tables.iter().enumerate() {
            let [t00, t10, t01, t11] = t.map(|texel| table[texel[c] as usize]);
            let (a, b) = (taps.a[k], taps.b[k]);
            out[c][k] = lerp(lerp(t00, t10, a), lerp(t01, t11, a), b);
        }
    }
}

/// The reference for float storage.
#[allow(clippy::needless_range_loop)] // a lane indexes five arrays
fn float_plain(texels: &[[f32; 4]], size: usize, taps: &Taps, n: usize, out: &mut ColorLanes) {
    for k in 0..n {
        let i = taps.first[k] as usize;
        let t = [texels[i], texels[i + 1], texels[i + size], texels[i + size + 1]];
        for (c, channel) in out.iter_mut().enumerate() {
            let (a, b) = (taps.a[k], taps.b[k]);
            channel[k] = lerp(lerp(t[0][c], t[1][c], a), lerp(t[2][c], t[3][c], a), b);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[path = "gather_x86.rs"]
mod x86;
