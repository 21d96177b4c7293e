//! What a colour target or depth attachment of a format may hold for a range of values: each end
//! rounded either way into the format (8-bit codes, sRGB through the exact table, binary16, binary32,
//! unorm depth), and depth tests of two ranges (docs/DESIGN.md §11.6, §11.9).

use crate::color;
use crate::pipeline::state::CompareFunction;
use crate::pipeline::target::{DepthFormat, TextureFormat};

use super::interval::I;
pub(crate) use super::lookup::Range4;

/// The decoded value of every sRGB code, increasing.
pub(crate) fn srgb_table() -> &'static [f64; 256] {
    static TABLE: std::sync::OnceLock<[f64; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| f64::from(color::srgb8_to_linear(k as u8))))
}

/// Buckets of [0, 1] for the sRGB search: bucket `b` holds `[b, b + 1) / BUCKETS`.
const BUCKETS: usize = 4096;

/// Per bucket, the number of decoded values below its start: where a search for a value in it
/// begins (a code's decoded value is rarely more than a bucket or two away).
fn srgb_buckets() -> &'static [u16; BUCKETS + 1] {
    static STARTS: std::sync::OnceLock<[u16; BUCKETS + 1]> = std::sync::OnceLock::new();
    STARTS.get_or_init(|| {
        let t = srgb_table();
        std::array::from_fn(|b| t.partition_point(|&d| d < b as f64 / BUCKETS as f64) as u16)
    })
}

/// The number of decoded values for which `below(d)` holds (`below` true on a prefix of the
/// increasing table): `partition_point`, started from `v`'s bucket.
fn srgb_count(v: f64, below: impl Fn(f64) -> bool) -> usize {
    let t = srgb_table();
    if !(0.0..1.0).contains(&v) {
        return t.partition_point(|&d| below(d));
    }
    // Every decoded value below the bucket's start is below v; those from the next bucket's end
    // on are not (they are at least the bucket's end, which is above v).
    let b = (v * BUCKETS as f64) as usize;
    let starts = srgb_buckets();
    let (lo, hi) = (usize::from(starts[b]), usize::from(starts[b + 1]));
    // A bucket is narrower than the closest two decoded values are apart, so it holds at most one
    // (`every_srgb_bucket_holds_at_most_one_code`): the partition point is `lo`, or `lo + 1` where
    // the value at `lo` is below, without a branch. (Where the bucket holds none, the value at
    // `lo` is past the bucket's end, so above `v`: not below. `lo` is at most 255.)
    debug_assert!(hi <= lo + 1);
    lo + usize::from(below(t[lo]))
}

/// The largest sRGB code whose decoded value is at most `v` (the floor of `255 * encode(v)`), from
/// the exact decode table: monotone, no libm.
pub(crate) fn srgb_floor(v: f64) -> f64 {
    (srgb_count(v, |d| d <= v).max(1) - 1) as f64
}

/// The smallest sRGB code whose decoded value is at least `v`.
pub(crate) fn srgb_ceil(v: f64) -> f64 {
    srgb_count(v, |d| d < v).min(255) as f64
}

/// `v` rounded down (`up` false) or up to a binary16 value.
pub(super) fn f16_dir(v: f64, up: bool) -> f64 {
    if v.is_nan() {
        return if up { f64::INFINITY } else { f64::NEG_INFINITY };
    }
    let h = half::f16::from_f64(v);
    let hv = h.to_f64();
    let ok = if up { hv >= v } else { hv <= v };
    if ok {
        return hv;
    }
    let b = h.to_bits();
    let step = |b: u16, away: bool| if away { b + 1 } else { b - 1 };
    // Away from zero on the side of the sign; towards it otherwise; across zero to the smallest.
    let nb = if b & 0x7fff == 0 {
        if up {
            0x0001
        } else {
            0x8001
        }
    } else {
        let negative = b & 0x8000 != 0;
        step(b, up != negative)
    };
    half::f16::from_bits(nb).to_f64()
}

/// `v` rounded down or up to a binary32 value.
pub(super) fn f32_dir(v: f64, up: bool) -> f64 {
    if v.is_nan() {
        return if up { f64::INFINITY } else { f64::NEG_INFINITY };
    }
    let f = v as f32;
    let fv = f64::from(f);
    let ok = if up { fv >= v } else { fv <= v };
    if ok || f.is_infinite() && (f > 0.0) == up {
        return fv;
    }
    let b = f.to_bits();
    let nb = if b & 0x7fff_ffff == 0 {
        if up {
            1
        } else {
            0x8000_0001
        }
    } else {
        let negative = b & 0x8000_0000 != 0;
        if up != negative {
            b + 1
        } else {
            b - 1
        }
    };
    f64::from(f32::from_bits(nb))
}

/// Linear values in `r` as the target may store them, in its own values: the neighbouring codes of
/// each end (clamped, V-FUND "Conversion from Floating-Point to Normalized Fixed-Point"; sRGB
/// through the exact decode table), or the binary16 / binary32 values either side of each end.
pub(crate) fn round_either_way(format: TextureFormat, r: &Range4) -> Range4 {
    let mut out = [I::ZERO; 4];
    for c in 0..4 {
        let (a, b) = (r[c].lo, r[c].hi);
        let [lo, hi] = match format {
            TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
                let (a, b) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
                if format == TextureFormat::Rgba8UnormSrgb && c < 3 {
                    [srgb_floor(a), srgb_ceil(b)]
                } else {
                    [(a * 255.0).floor(), (b * 255.0).ceil()]
                }
            }
            TextureFormat::Rgba16Float => [f16_dir(a, false), f16_dir(b, true)],
            TextureFormat::Rgba32Float => [f32_dir(a, false), f32_dir(b, true)],
        };
        out[c] = I { lo, hi };
    }
    out
}

/// Stored values back to linear (exact: what a blend or a later lookup reads).
pub(super) fn decode(format: TextureFormat, r: &Range4) -> Range4 {
    let mut out = *r;
    if format.is_unorm() {
        for c in 0..4 {
            let linear = |v: f64| {
                let k = v.clamp(0.0, 255.0);
                if format == TextureFormat::Rgba8UnormSrgb && c < 3 {
                    srgb_table()[k as usize]
                } else {
                    k / 255.0
                }
            };
            out[c] = I { lo: linear(r[c].lo), hi: linear(r[c].hi) };
        }
    }
    out
}

/// One step of the target's precision either side: a blend runs "at precision no lower than the
/// destination's" (V-FB "Blend Operations"), so its rounding before the write is one more LSB.
pub(super) fn widen_lsb(format: TextureFormat, r: &mut Range4) {
    for c in r.iter_mut() {
        match format {
            TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
                c.lo = (c.lo - 1.0).max(0.0);
                c.hi = (c.hi + 1.0).min(255.0);
            }
            // The ends are the format's values already: the nearest f64 past each, rounded on,
            // is the format's next value. (Subtracting a fixed tiny amount instead is absorbed by
            // any normal value and widens nothing.)
            TextureFormat::Rgba16Float => {
                c.lo = f16_dir(c.lo.next_down(), false);
                c.hi = f16_dir(c.hi.next_up(), true);
            }
            TextureFormat::Rgba32Float => {
                c.lo = f32_dir(c.lo.next_down(), false);
                c.hi = f32_dir(c.hi.next_up(), true);
            }
        }
    }
}

/// A fragment depth range as the depth attachment tests and stores it: clamped to the viewport's
/// [0, 1], then the format's neighbouring values either side.
pub(super) fn depth_either_way(format: DepthFormat, z: I) -> I {
    let (a, b) = (z.lo.clamp(0.0, 1.0), z.hi.clamp(0.0, 1.0));
    let unorm = |max: f64| I { lo: (a * max).floor() / max, hi: (b * max).ceil() / max };
    match format {
        DepthFormat::Depth32Float => I { lo: f32_dir(a, false), hi: f32_dir(b, true) },
        DepthFormat::Depth24Plus => unorm(16_777_215.0),
        DepthFormat::Depth16Unorm => unorm(65_535.0),
    }
}

/// Whether a depth in `new` passes `f` against a stored depth in `stored`: surely, and possibly
/// (Vulkan "Depth Test": the comparison of two values each known to within its precision).
pub(super) fn depth_test(f: CompareFunction, new: I, stored: I) -> (bool, bool) {
    let point = new.lo == new.hi && stored.lo == stored.hi && new.lo == stored.lo;
    let overlap = new.lo <= stored.hi && stored.lo <= new.hi;
    match f {
        CompareFunction::Never => (false, false),
        CompareFunction::Always => (true, true),
        CompareFunction::Less => (new.hi < stored.lo, new.lo < stored.hi),
        CompareFunction::LessEqual => (new.hi <= stored.lo, new.lo <= stored.hi),
        CompareFunction::Greater => (new.lo > stored.hi, new.hi > stored.lo),
        CompareFunction::GreaterEqual => (new.lo >= stored.hi, new.hi >= stored.lo),
        CompareFunction::Equal => (point, overlap),
        CompareFunction::NotEqual => (!overlap, !point),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sRGB code's own decoded value rounds to that code both ways, and a value between two
    /// codes' decoded values to the one below (floor) and the one above (ceil).
    #[test]
    fn srgb_floor_and_ceil_bracket_the_codes() {
        let t = srgb_table();
        for k in 0..256 {
            assert_eq!((srgb_floor(t[k]), srgb_ceil(t[k])), (k as f64, k as f64), "code {k}");
            if k < 255 {
                let mid = 0.5 * (t[k] + t[k + 1]);
                assert_eq!((srgb_floor(mid), srgb_ceil(mid)), (k as f64, (k + 1) as f64), "between {k} and {}", k + 1);
            }
        }
    }

    /// The bucketed search gives the whole table's answer: at every code's value and its f64
    /// neighbours, at every bucket's edges and their neighbours, and outside [0, 1] (NaN too).
    #[test]
    fn the_bucketed_srgb_search_is_the_tables() {
        let t = srgb_table();
        let floor = |v: f64| (t.partition_point(|&d| d <= v).max(1) - 1) as f64;
        let ceil = |v: f64| t.partition_point(|&d| d < v).min(255) as f64;
        let near = |v: f64| [v, v.next_down(), v.next_up()];
        let values = t
            .iter()
            .flat_map(|&d| near(d))
            .chain((0..=BUCKETS).flat_map(|b| near(b as f64 / BUCKETS as f64)))
            .chain([-1.0, -0.0, 2.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE]);
        for v in values {
            assert_eq!(srgb_floor(v).to_bits(), floor(v).to_bits(), "floor of {v:e}");
            assert_eq!(srgb_ceil(v).to_bits(), ceil(v).to_bits(), "ceil of {v:e}");
        }
    }

    /// The bucketed search's premise: no bucket holds two decoded values.
    #[test]
    fn every_srgb_bucket_holds_at_most_one_code() {
        let starts = srgb_buckets();
        for b in 0..BUCKETS {
            assert!(starts[b + 1] - starts[b] <= 1, "bucket {b} holds {} codes", starts[b + 1] - starts[b]);
        }
        assert!(starts.iter().all(|&s| s <= 255));
    }

    /// Directed rounding to binary16 and binary32: the nearest representable value on the asked
    /// side, for every finite binary16 (and values just off each, and the midpoints), both signs
    /// and zero included; NaN goes to the infinity on that side.
    #[test]
    fn directed_rounding_is_to_the_neighbour_on_that_side() {
        let mut values: Vec<f64> = Vec::new();
        for bits in 0..=0xffffu16 {
            let h = half::f16::from_bits(bits);
            if h.is_finite() {
                let v = h.to_f64();
                values.extend([v, v + v.abs() * 1e-6 + 1e-12, v - v.abs() * 1e-6 - 1e-12]);
            }
        }
        for v in values {
            let (down, up) = (f16_dir(v, false), f16_dir(v, true));
            assert!(down <= v && v <= up, "{v}: [{down}, {up}]");
            let representable = |x: f64| half::f16::from_f64(x).to_f64() == x;
            assert!(representable(down) && representable(up), "{v}: binary16 results");
            // Nothing representable lies strictly between the result and v.
            if down < v {
                assert!(f16_step(half::f16::from_f64(down), true).to_f64() > v, "{v}: down {down} is not the nearest");
            }
            if up > v {
                assert!(f16_step(half::f16::from_f64(up), false).to_f64() < v, "{v}: up {up} is not the nearest");
            }
            let (d32, u32_) = (f32_dir(v, false), f32_dir(v, true));
            assert!(d32 <= v && v <= u32_ && f64::from(d32 as f32) == d32 && f64::from(u32_ as f32) == u32_, "{v}");
        }
        assert_eq!(f16_dir(f64::NAN, true), f64::INFINITY);
        assert_eq!(f16_dir(f64::NAN, false), f64::NEG_INFINITY);
    }

    /// Directed rounding to binary32 gives the nearest binary32 on the asked side, not merely one
    /// on it, and past the largest finite value rounds down to it and up to infinity (or the
    /// reverse below the most negative). A survivor that stepped past the nearest value widened
    /// every float target's interval by an ULP; one that took infinity as the down side of a huge
    /// value accepted any frame there.
    #[test]
    fn directed_rounding_to_binary32_is_to_the_nearest_and_handles_overflow() {
        let step = |f: f32, up: bool| {
            let b = f.to_bits();
            let nb = if b & 0x7fff_ffff == 0 {
                if up {
                    1
                } else {
                    0x8000_0001
                }
            } else if up != (b & 0x8000_0000 != 0) {
                b + 1
            } else {
                b - 1
            };
            f64::from(f32::from_bits(nb))
        };
        let mut state = 0x1234_5678_9abc_def1u64;
        for k in 0..200_000u64 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let f = f32::from_bits(state as u32);
            if !f.is_finite() {
                continue;
            }
            let x = f64::from(f);
            // The value itself, and values strictly between it and its neighbours.
            let off = [x, x + (step(f, true) - x) * 0.25, x + (step(f, false) - x) * 0.75];
            let v = off[(k % 3) as usize];
            let (down, up) = (f32_dir(v, false), f32_dir(v, true));
            assert!(down <= v && v <= up, "{v:e}: [{down:e}, {up:e}]");
            if down < v && down.is_finite() {
                assert!(step(down as f32, true) > v, "{v:e}: down {down:e} is not the nearest");
            }
            if up > v && up.is_finite() {
                assert!(step(up as f32, false) < v, "{v:e}: up {up:e} is not the nearest");
            }
            if v == x {
                assert_eq!((down, up), (x, x), "a binary32 value is its own rounding");
            }
        }
        let max = f64::from(f32::MAX);
        for v in [1e39, max * (1.0 + 1e-9), 1e300] {
            assert_eq!((f32_dir(v, false), f32_dir(v, true)), (max, f64::INFINITY), "{v:e}");
            assert_eq!((f32_dir(-v, false), f32_dir(-v, true)), (f64::NEG_INFINITY, -max), "{:e}", -v);
        }
        assert_eq!((f32_dir(f64::NAN, false), f32_dir(f64::NAN, true)), (f64::NEG_INFINITY, f64::INFINITY));
    }

    /// An 8-bit unorm write may be either code around each end (V-FUND "Conversion from
    /// Floating-Point to Normalized Fixed-Point"), clamped to [0, 1] first: the floor of the low end
    /// times 255 and the ceiling of the high end, for the colour channels of `rgba8unorm` and for
    /// alpha in both 8-bit formats. A survivor that added 255 for the ceiling accepted every code
    /// above the low end.
    #[test]
    fn unorm_writes_round_to_the_neighbouring_codes() {
        let r = |lo: f64, hi: f64| [I { lo, hi }; 4];
        for format in [TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb] {
            let out = round_either_way(format, &r(0.5, 0.5));
            assert_eq!((out[3].lo, out[3].hi), (127.0, 128.0), "alpha of {format:?}");
            let out = round_either_way(format, &r(-0.25, 1.5));
            assert_eq!((out[3].lo, out[3].hi), (0.0, 255.0), "clamped alpha of {format:?}");
        }
        for k in 0..=255 {
            let v = f64::from(k) / 255.0;
            let out = round_either_way(TextureFormat::Rgba8Unorm, &r(v, v));
            let code = f64::from(k);
            // k / 255 times 255 lands on k or within an ULP of it; either way the codes hold it.
            assert!(out[0].lo <= code && code <= out[0].hi && out[0].hi - out[0].lo <= 1.0, "{k}: {:?}", out[0]);
            let between = round_either_way(TextureFormat::Rgba8Unorm, &r(v + 0.4 / 255.0, v + 0.4 / 255.0));
            if k < 255 {
                assert_eq!((between[1].lo, between[1].hi), (code, code + 1.0), "between {k} and {}", k + 1);
            }
        }
    }

    /// A blend's result may be one more LSB off either way before the write (V-FB "Blend
    /// Operations": precision no lower than the destination's): one code for the 8-bit formats
    /// (clamped to the codes), one binary16 or binary32 step for the float ones. Without it a
    /// right blended frame is rejected wherever the blend rounds the other way.
    #[test]
    fn a_blend_may_be_one_more_lsb_off() {
        let widened = |format, lo: f64, hi: f64| {
            let mut r = [I { lo, hi }; 4];
            widen_lsb(format, &mut r);
            (r[0].lo, r[0].hi)
        };
        assert_eq!(widened(TextureFormat::Rgba8Unorm, 10.0, 20.0), (9.0, 21.0));
        assert_eq!(widened(TextureFormat::Rgba8UnormSrgb, 0.0, 255.0), (0.0, 255.0));
        let f16_below_1 = 1.0 - 1.0 / 2048.0;
        let f16_above_1 = 1.0 + 1.0 / 1024.0;
        assert_eq!(widened(TextureFormat::Rgba16Float, 1.0, 1.0), (f16_below_1, f16_above_1));
        let (f32_below_1, f32_above_1) = (1.0 - 2f64.powi(-24), 1.0 + 2f64.powi(-23));
        assert_eq!(widened(TextureFormat::Rgba32Float, 1.0, 1.0), (f32_below_1, f32_above_1));
        assert_eq!(
            widened(TextureFormat::Rgba32Float, -2.0, 0.0),
            (-2.0 - 2f64.powi(-22), f64::from(f32::from_bits(1)))
        );
    }

    /// A unorm depth is stored as one of the codes either side of the value (Vulkan "Depth
    /// Test": the fixed-point conversion of V-FUND), clamped to [0, 1] first: each end's code
    /// divided back. A survivor that made either end looser (a low end of 0, a high end past
    /// 1) let a draw pass or fail its depth test where every conformant result is decided.
    #[test]
    fn unorm_depths_round_to_the_neighbouring_codes() {
        for (format, max) in [(DepthFormat::Depth16Unorm, 65_535.0), (DepthFormat::Depth24Plus, 16_777_215.0)] {
            for k in [0.0, 1.0, 1234.0, max / 2.0, max - 1.0, max] {
                let code: f64 = f64::floor(k);
                for z in [code / max, (code + 0.3) / max, (code + 0.7) / max].into_iter().filter(|&z| z <= 1.0) {
                    let d = depth_either_way(format, I { lo: z, hi: z });
                    assert!(d.lo <= z && z <= d.hi, "{format:?} {z}: {d:?}");
                    assert!(d.hi - d.lo <= 1.0 / max * (1.0 + 1e-9), "{format:?} {z}: {d:?} wider than a code");
                    for end in [d.lo, d.hi] {
                        let c = end * max;
                        assert!((c - c.round()).abs() < 1e-6, "{format:?} {z}: {end} is not a code");
                    }
                }
            }
            let d = depth_either_way(format, I { lo: -0.5, hi: 1.5 });
            assert_eq!((d.lo, d.hi), (0.0, 1.0), "{format:?} clamps");
        }
        let d = depth_either_way(DepthFormat::Depth32Float, I { lo: 0.1, hi: 0.1 });
        assert_eq!((d.lo, d.hi), (f32_dir(0.1, false), f32_dir(0.1, true)));
    }

    /// A depth test of two ranges passes surely when every pair of values passes and possibly when
    /// some pair does (Vulkan "Depth Test" on values known to within their precision), for every
    /// compare function: held to that definition by brute force over ranges with ends on a grid,
    /// sampled at half steps. For `equal` that means surely only for one and the same point, and
    /// possibly wherever the ranges overlap; for `not-equal` the reverse. The survivors of these
    /// rules decided `equal` and `not-equal` draws one way where the spec allows both, or both ways
    /// where it allows one.
    #[test]
    fn depth_tests_of_ranges_are_for_all_and_for_some_pairs() {
        use crate::pipeline::state::CompareFunction as F;
        let all = [F::Never, F::Less, F::Equal, F::LessEqual, F::Greater, F::NotEqual, F::GreaterEqual, F::Always];
        let ranges: Vec<I> =
            (0..5).flat_map(|lo| (lo..5).map(move |hi| I { lo: f64::from(lo), hi: f64::from(hi) })).collect();
        let samples = |r: I| (0..=((r.hi - r.lo) * 2.0) as i32).map(move |k| r.lo + f64::from(k) * 0.5);
        for f in all {
            for &new in &ranges {
                for &stored in &ranges {
                    let outcomes: Vec<bool> =
                        samples(new).flat_map(|a| samples(stored).map(move |b| f.passes(a as f32, b as f32))).collect();
                    let want = (outcomes.iter().all(|&o| o), outcomes.iter().any(|&o| o));
                    assert_eq!(depth_test(f, new, stored), want, "{f:?} new {new:?} stored {stored:?}");
                }
            }
        }
    }

    /// The binary16 one step up or down from `h` (towards +inf or -inf).
    fn f16_step(h: half::f16, up: bool) -> half::f16 {
        let b = h.to_bits();
        let negative = b & 0x8000 != 0;
        let nb = if b & 0x7fff == 0 {
            if up {
                0x0001
            } else {
                0x8001
            }
        } else if up != negative {
            b + 1
        } else {
            b - 1
        };
        half::f16::from_bits(nb)
    }
}
