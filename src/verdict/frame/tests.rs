//! [`super::reach`]'s rules, each at the size where the frame tests cannot see it
//! (`tests/oracle/verdict_snapping.rs` shows the snapping's share on whole frames): the f32
//! arithmetic's few ULPs where nothing varies, and the reach outside the triangle.

use glam::DVec2;

use super::{band_intervals, reach};
use crate::pipeline::target::TextureFormat;
use crate::verdict::geometry::{Tri, NV};
use crate::verdict::interval::{I, ULP};
use crate::verdict::precision::Precision;
use crate::verdict::state::{Cand, BIG};
use crate::verdict::{Bounds, Class};

/// A triangle with corners at `p`, depths `z` and every varying of vertex k equal to `var[k]`,
/// moving by `delta` pixels per axis.
fn tri(p: [(f64, f64); 3], z: [f64; 3], var: [f64; 3], delta: f64) -> Tri {
    let hull = |v: [f64; 3]| v.iter().fold(I::EMPTY, |h, &x| h.hull(I::point(x)));
    Tri {
        p: p.map(|(x, y)| DVec2::new(x, y)),
        z,
        inv_w: [1.0; 3],
        var: var.map(|v| [v; NV]),
        hull: [hull(var); NV],
        z_hull: hull(z),
        delta,
        optional: false,
    }
}

fn width(i: I) -> f64 {
    i.hi - i.lo
}

/// Nothing varies: the snapping moves nothing, but the vertex stage's f32 transform and the
/// interpolation still round. The varyings keep 16 ULPs of their magnitude each side, the depth
/// (whose hull is a point) the hull's 2 ULPs; each interval holds its exact value.
#[test]
fn where_nothing_varies_the_arithmetic_keeps_its_ulps() {
    let t = tri([(0.0, 0.0), (64.0, 0.0), (0.0, 64.0)], [0.5; 3], [4.0; 3], 1.0 / 16.0);
    let (z, var) = reach(&t, &t.neighbourhood(10, 10));
    for v in var {
        assert!(v.lo < 4.0 && 4.0 < v.hi, "{v:?}");
        let expect = 2.0 * 16.0 * ULP * 4.0;
        assert!((width(v) - expect).abs() <= 1e-9 * expect, "{} for {expect}", width(v));
    }
    assert!(z.lo < 0.5 && 0.5 < z.hi, "{z:?}");
    let expect = 2.0 * 2.0 * ULP * 0.5;
    assert!((width(z) - expect).abs() <= 1e-9 * expect, "{} for {expect}", width(z));
}

/// A depth that varies across a huge triangle by so little that the snapping's reach is below an
/// ULP: the depth keeps the arithmetic's 4 ULPs of its magnitude each side, and no more (its hull
/// is wider).
#[test]
fn a_nearly_flat_depth_keeps_four_ulps_of_its_magnitude() {
    let z = [0.75, 0.75, 0.750_1];
    let t = tri([(0.0, 0.0), (1.0e5, 0.0), (0.0, 1.0e5)], z, [1.0; 3], 1.0 / 16.0);
    // Well inside, so that the hull cuts neither end.
    let samples = t.neighbourhood(30_000, 30_000);
    let (zi, _) = reach(&t, &samples);
    let ulps = 2.0 * 4.0 * ULP * 0.750_1;
    // The snapping's share: 1.5 delta times the gradient (1e-4 over 1e5 pixels, along y).
    let snap = 2.0 * 1.5 / 16.0 * 1.0e-9;
    assert!(snap < 0.01 * ulps);
    assert!(width(zi) >= ulps && width(zi) <= (ulps + snap) * (1.0 + 1e-9), "{} for {ulps}", width(zi));
    assert!(zi.lo <= samples[4].z && samples[4].z <= zi.hi);
}

/// Outside the triangle (a helper lane's centre, or one the snapping may cover) the barycentrics
/// extrapolate: a vertex's movement moves the value there by its weight's magnitude, so the reach
/// grows with their sum (`spread`): 1.5 delta times it times the gradient.
#[test]
fn the_reach_grows_with_the_barycentrics_magnitude_outside() {
    // Varyings 0, 64 and 0 over a right triangle of side 64: a gradient of 1 per pixel along y.
    let t = tri([(0.0, 0.0), (64.0, 0.0), (0.0, 64.0)], [0.5; 3], [0.0, 0.0, 64.0], 1.0 / 16.0);
    for (x, y) in [(10, 10), (10, 100), (100, 100)] {
        let samples = t.neighbourhood(x, y);
        let spread = samples[4].spread;
        let (_, var) = reach(&t, &samples);
        let v = var[0];
        let snap = 2.0 * 1.5 / 16.0 * spread * 1.0;
        let ulps = 2.0 * 16.0 * ULP * 64.0;
        // (Narrower than the hull, or outside it: the hull cuts nothing.)
        let expect = snap + ulps;
        assert!(
            (width(v) - expect).abs() <= 1e-9 * expect,
            "at ({x}, {y}), spread {spread}: {} for {expect}",
            width(v)
        );
    }
    // (10, 100) and (100, 100) lie outside: their spreads are 2.4 and 4.1, not 1.
    assert!(t.neighbourhood(100, 100)[4].spread > 4.0);
}

/// One pixel of one candidate whose channels all span `lo..=hi`, as `band_intervals` gives it.
fn one_pixel(lo: f64, hi: f64, format: TextureFormat, p: &Precision) -> (Bounds, Class) {
    let c = Cand { color: [I { lo, hi }; 4], depth: I::point(0.5), applied: true, relaxed: false };
    let iv = band_intervals(&[vec![c]], 1, format, p);
    let (b, _, class) = iv.at(0, 0);
    (b, class)
}

/// A candidate whose colour reaches `BIG` (an overflowed shade) leaves its pixel unverifiable, at
/// either end alone and at the bound itself; short of it the pixel is judged.
#[test]
fn a_colour_reaching_big_is_unverifiable() {
    let p = Precision::VULKAN_2022;
    let judged = |lo: f64, hi: f64| one_pixel(lo, hi, TextureFormat::Rgba8Unorm, &p).1 != Class::Unverifiable;
    assert!(judged(10.0, 20.0));
    assert!(judged(-0.5 * BIG, 0.5 * BIG));
    for (lo, hi) in [(-BIG, 20.0), (10.0, BIG), (-2.0 * BIG, 20.0), (10.0, 2.0 * BIG), (-2.0 * BIG, 2.0 * BIG)] {
        assert!(!judged(lo, hi), "{lo:e}..{hi:e} judged");
    }
}

/// The profile's code slack widens each end by that many codes on 8-bit targets (clamped to the
/// codes), and by as many 255ths on float targets (the CTS's threshold as a linear value).
#[test]
fn the_code_slack_is_codes_or_255ths() {
    let p = Precision::VULKAN_CORE;
    assert_eq!(p.code_slack, 4);
    let ((lo, hi), _) = one_pixel(100.0, 101.0, TextureFormat::Rgba8Unorm, &p);
    assert_eq!((lo, hi), ([96.0; 4], [105.0; 4]));
    let ((lo, hi), _) = one_pixel(1.0, 254.0, TextureFormat::Rgba8Unorm, &p);
    assert_eq!((lo, hi), ([0.0; 4], [255.0; 4]));
    for f in [TextureFormat::Rgba16Float, TextureFormat::Rgba32Float] {
        let ((lo, hi), _) = one_pixel(0.5, 0.5, f, &p);
        let s = 4.0 / 255.0;
        for ch in 0..4 {
            assert!(lo[ch] <= (0.5 - s) as f32 && (0.5 - s - 1e-6) as f32 <= lo[ch], "{f:?} {lo:?}");
            assert!(hi[ch] >= (0.5 + s) as f32 && (0.5 + s + 1e-6) as f32 >= hi[ch], "{f:?} {hi:?}");
        }
    }
}
