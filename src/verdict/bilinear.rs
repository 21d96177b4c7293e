//! The bilinear filter's range over a box of weights (docs/DESIGN.md §11.2): per channel the
//! extremes at the box's corners, for taps that are ranges and for a texture's own texels
//! (points), and a cell's weight range along one axis.

use super::interval::I;
use super::lookup::{Range4, EMPTY};

/// The weights of the weight box `a` x `b`'s four corners (a's ends by b's), each as the four
/// taps' weights (00, 10, 01, 11).
#[inline(always)]
fn corner_weights(a: [f64; 2], b: [f64; 2]) -> [[f64; 4]; 4] {
    std::array::from_fn(|k| {
        let (aa, bb) = (a[k / 2], b[k % 2]);
        [(1.0 - aa) * (1.0 - bb), aa * (1.0 - bb), (1.0 - aa) * bb, aa * bb]
    })
}

/// Channel `c` of the taps `v` (tap-major, channel-minor) weighted by `w`: the products added in
/// tap order (as a float sum from -0 does: its first term is exact).
#[inline(always)]
fn weighted(w: &[f64; 4], v: &[[f64; 4]; 4], c: usize) -> f64 {
    w[0] * v[0][c] + w[1] * v[1][c] + w[2] * v[2][c] + w[3] * v[3][c]
}

/// Bilinear over the weight box `a` x `b` (each [lo, hi] in [0, 1]) of taps `t` (00, 10, 01, 11):
/// per channel the extremes at the box's corners, texel lows for the minimum and highs for the
/// maximum (the weights are non-negative and the form is affine in each weight).
pub(crate) fn bilinear(t: &[Range4; 4], a: [f64; 2], b: [f64; 2]) -> Range4 {
    let corners = corner_weights(a, b);
    // The ends per tap, a channel to a lane, so that each sum runs over the four channels at once.
    let lo: [[f64; 4]; 4] = std::array::from_fn(|k| std::array::from_fn(|c| t[k][c].lo));
    let hi: [[f64; 4]; 4] = std::array::from_fn(|k| std::array::from_fn(|c| t[k][c].hi));
    let mut out = EMPTY;
    for w in &corners {
        for (c, o) in out.iter_mut().enumerate() {
            *o = o.hull(I { lo: weighted(w, &lo, c), hi: weighted(w, &hi, c) });
        }
    }
    out
}

/// [`bilinear`] of taps that are points (a texture's own texels), without making them ranges: one
/// sum per corner and channel gives both ends, so the same range.
///
/// The sky's verdict calls it for nearly every pixel: its loops over the four channels are
/// compiled for the SIMD level (the same operations in the same order at every level).
pub(crate) fn bilinear_points(t: &[[f32; 4]; 4], a: [f64; 2], b: [f64; 2]) -> Range4 {
    bilinear_points_at(crate::simd::level(), t, a, b)
}

/// [`bilinear_points`] at SIMD level `level` (tests hold every level to the same bits).
fn bilinear_points_at(level: crate::simd::Level, t: &[[f32; 4]; 4], a: [f64; 2], b: [f64; 2]) -> Range4 {
    crate::simd::dispatch!(@ level, bilinear_points_in(t, a, b))
}

#[inline(always)]
fn bilinear_points_in(t: &[[f32; 4]; 4], a: [f64; 2], b: [f64; 2]) -> Range4 {
    let corners = corner_weights(a, b);
    let v: [[f64; 4]; 4] = std::array::from_fn(|k| std::array::from_fn(|c| f64::from(t[k][c])));
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    for w in &corners {
        // `weighted`'s sum a term at a time over the four channels, the form LLVM vectorises.
        let mut s = [0.0f64; 4];
        for c in 0..4 {
            s[c] = w[0] * v[0][c];
        }
        for k in 1..4 {
            for c in 0..4 {
                s[c] += w[k] * v[k][c];
            }
        }
        for c in 0..4 {
            lo[c] = lo[c].min(s[c]);
            hi[c] = hi[c].max(s[c]);
        }
    }
    std::array::from_fn(|c| I { lo: lo[c], hi: hi[c] })
}

/// A bilinear cell's weight range along one axis: coordinate range `x` (in texels) against the
/// cell whose first tap is `k`.
pub(crate) fn cell_weights(x: [f64; 2], k: i64) -> [f64; 2] {
    [(x[0] - 0.5 - k as f64).clamp(0.0, 1.0), (x[1] - 0.5 - k as f64).clamp(0.0, 1.0)]
}

#[cfg(test)]
mod tests {
    use super::super::lookup::{point, widen_for_filter};
    use super::*;

    /// Bilinear's extremes as the two sums per corner, the form before taps that are points
    /// shared one: the same bits over taps of points, of ranges and of both, zeros of either sign
    /// included.
    #[test]
    fn bilinear_of_points_is_the_two_sums() {
        let two_sums = |t: &[Range4; 4], a: [f64; 2], b: [f64; 2]| {
            let corners: [[f64; 4]; 4] = std::array::from_fn(|k| {
                let (aa, bb) = (a[k / 2], b[k % 2]);
                [(1.0 - aa) * (1.0 - bb), aa * (1.0 - bb), (1.0 - aa) * bb, aa * bb]
            });
            let mut out = EMPTY;
            for c in 0..4 {
                for w in &corners {
                    let lo: f64 = (0..4).map(|k| w[k] * t[k][c].lo).sum();
                    let hi: f64 = (0..4).map(|k| w[k] * t[k][c].hi).sum();
                    out[c] = out[c].hull(I { lo, hi });
                }
            }
            out
        };
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let values = [0.0, -0.0, 0.25, -1.5, 1.0, 3.0e-300];
        // Zeros of both signs: -0 to +0 is a range whose ends are equal but not the same bits.
        let zeros = [I { lo: -0.0, hi: 0.0 }, I::point(0.0), I::point(-0.0), I { lo: -0.0, hi: 0.0 }];
        for k in 0..5 {
            let t = if k == 4 {
                [[zeros[0]; 4]; 4]
            } else {
                [[zeros[k]; 4], [zeros[(k + 1) % 4]; 4], [zeros[(k + 2) % 4]; 4], [zeros[(k + 3) % 4]; 4]]
            };
            for (a, b) in [([0.0, 0.0], [0.0, 0.0]), ([0.0, 1.0], [0.5, 0.5]), ([1.0, 1.0], [1.0, 1.0])] {
                let (got, want) = (bilinear(&t, a, b), two_sums(&t, a, b));
                assert_eq!(got.map(|c| c.ends().map(f64::to_bits)), want.map(|c| c.ends().map(f64::to_bits)), "{t:?}");
            }
        }
        for case in 0..20_000 {
            let t: [Range4; 4] = std::array::from_fn(|_| {
                std::array::from_fn(|_| {
                    let r = rnd();
                    let lo =
                        if r % 3 == 0 { values[(r >> 8) as usize % values.len()] } else { (r >> 11) as f64 / 9e15 };
                    // A point, or a range above it (by channel and tap).
                    let hi = if (r >> 4) % 4 == 0 { lo + ((r >> 20) % 1000) as f64 / 997.0 } else { lo };
                    I { lo, hi }
                })
            });
            let w = |r: u64| {
                let x = ((r >> 12) % 4097) as f64 / 4096.0;
                if r.is_multiple_of(5) {
                    [x, x]
                } else {
                    [x * 0.5, x]
                }
            };
            let (a, b) = (w(rnd()), w(rnd()));
            let (got, want) = (bilinear(&t, a, b), two_sums(&t, a, b));
            assert_eq!(
                got.map(|c| c.ends().map(f64::to_bits)),
                want.map(|c| c.ends().map(f64::to_bits)),
                "case {case}"
            );
        }
    }

    /// Taps that are points give `bilinear`'s range without being made ranges: the same bits over
    /// values of every kind (zeros of both signs, subnormals, infinities and NaN included), at
    /// every SIMD level.
    #[test]
    fn bilinear_of_texels_is_bilinear_of_their_points() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let special = [0.0, -0.0, 1.0, 0.5, f32::MIN_POSITIVE / 4.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN];
        let levels = crate::simd::levels_under_test();
        for case in 0..20_000 {
            let t: [[f32; 4]; 4] = std::array::from_fn(|_| {
                std::array::from_fn(|_| {
                    let r = rnd();
                    match r % 4 {
                        0 => special[(r >> 8) as usize % special.len()],
                        1 => f32::from_bits((r >> 16) as u32),
                        _ => ((r >> 16) % 256) as f32 / 255.0,
                    }
                })
            });
            let w = |r: u64| {
                let x = ((r >> 12) % 4097) as f64 / 4096.0;
                [x * [0.0, 0.5, 1.0][(r % 3) as usize], x]
            };
            let (a, b) = (w(rnd()), w(rnd()));
            let want = bilinear(&t.map(point), a, b);
            for &level in &levels {
                let got = bilinear_points_at(level, &t, a, b);
                assert_eq!(
                    got.map(|c| c.ends().map(f64::to_bits)),
                    want.map(|c| c.ends().map(f64::to_bits)),
                    "case {case} at {level:?}"
                );
            }
        }
    }

    /// A texture unit filters in f32 and rounds: the f64 extremes of the weights' box do not hold
    /// its result, the range widened for the filter's arithmetic does (Vulkan "Floating-Point
    /// Computation").
    #[test]
    fn the_filters_own_rounding_is_allowed() {
        // Unit values, and HDR values a thousand times larger (the error grows with the value).
        for scale in [1.0f32, 1000.0] {
            filter_rounding_is_inside(scale);
        }
    }

    fn filter_rounding_is_inside(scale: f32) {
        let taps = [[0.1, 0.2, 0.3, 0.4], [0.9, 0.7, 0.6, 0.5], [0.35, 0.8, 0.15, 0.45], [0.6, 0.05, 0.95, 0.25f32]]
            .map(|t| t.map(|v| v * scale));
        let t = taps.map(point);
        let (a, b) = (1.0f32 / 3.0, 2.0f32 / 7.0);
        let exact = bilinear(&t, [f64::from(a); 2], [f64::from(b); 2]);
        let mut widened = exact;
        widen_for_filter(&mut widened);
        let mut outside = 0;
        for c in 0..4 {
            let w = [(1.0 - a) * (1.0 - b), a * (1.0 - b), (1.0 - a) * b, a * b];
            let v = f64::from(w[0] * taps[0][c] + w[1] * taps[1][c] + w[2] * taps[2][c] + w[3] * taps[3][c]);
            outside += usize::from(!(exact[c].lo <= v && v <= exact[c].hi));
            assert!(widened[c].lo <= v && v <= widened[c].hi, "channel {c}: {v} outside {:?}", widened[c]);
        }
        assert!(outside > 0, "the f32 filter rounds away from the exact extremes");
    }
}
