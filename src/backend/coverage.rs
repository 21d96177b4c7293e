//! Which pixels of a row a triangle covers, as a span (docs/DESIGN.md §13.4): the oracle's edge
//! rule (`e(x, y) = a x + b y + c >= threshold` for all three edges, fixed point, §2) solved for x
//! in exact integer arithmetic, once per row instead of three products a pixel. The span is exactly
//! the set of pixels the per-pixel test accepts (a test holds it to that test by brute force).

use crate::pipeline::setup::Edge;

/// The pixels `x` in `lo..=hi` of row `y` inside all three `edges`, as `(first, last)`; `None` where
/// there are none.
#[must_use]
pub(crate) fn row_span(edges: &[Edge; 3], y: i64, lo: i64, hi: i64) -> Option<(i64, i64)> {
    let (mut first, mut last) = (lo, hi);
    for e in edges {
        // a x >= r, with r the rest of the inequality at this row.
        let r = i128::from(e.threshold) - i128::from(e.b) * i128::from(y) - i128::from(e.c);
        let a = i128::from(e.a);
        if a > 0 {
            // x >= ceil(r / a)
            let least = -((-r).div_euclid(a));
            first = first.max(clamp_i64(least));
        } else if a < 0 {
            // x <= floor(r / a) = floor(-r / -a)
            let most = (-r).div_euclid(-a);
            last = last.min(clamp_i64(most));
        } else if r > 0 {
            return None;
        }
    }
    (first <= last).then_some((first, last))
}

fn clamp_i64(v: i128) -> i64 {
    v.clamp(i128::from(i64::MIN), i128::from(i64::MAX)) as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every span is exactly the pixels the per-pixel test accepts, for random edges of every sign
    /// (zero slopes included), both thresholds, and rows and ranges around them.
    #[test]
    fn spans_are_the_per_pixel_test() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move |m: i64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % (2 * m as u64 + 1)) as i64 - m
        };
        let mut nonempty = 0;
        for case in 0..20_000 {
            let scale = if case % 3 == 0 { 3 } else { 1 << 20 };
            let edges: [Edge; 3] = std::array::from_fn(|_| Edge {
                a: next(scale),
                b: next(scale),
                c: next(scale * 64),
                threshold: i64::from(next(1) > 0),
            });
            let y = next(40);
            let lo = next(40);
            let hi = lo + next(40).abs();
            let got = row_span(&edges, y, lo, hi);
            let inside: Vec<i64> =
                (lo..=hi).filter(|&x| edges.iter().all(|e| e.a * x + e.b * y + e.c >= e.threshold)).collect();
            let want = inside.first().map(|&f| (f, *inside.last().expect("non-empty")));
            assert_eq!(got, want, "{edges:?} row {y} in {lo}..={hi}");
            // Convex: the accepted pixels are one run.
            if let Some((f, l)) = want {
                assert_eq!(inside.len() as i64, l - f + 1);
                nonempty += 1;
            }
        }
        assert!(nonempty > 2_000, "only {nonempty} non-empty spans: the cases test little");
    }
}
