//! `geometry`'s unit tests: its error bounds' formulas, the silhouette and the fragment search
//! against brute-force searches, and reused neighbourhoods.

use super::*;

/// The vertex stage's rounding scales with every term of the position, whatever their signs:
/// `(|x| + |y| + |w|) / w`.
#[test]
fn the_position_terms_are_the_magnitudes_over_w() {
    assert_eq!(position_terms(DVec4::new(2.0, -3.0, 0.7, 4.0), 0.25), 2.25);
    assert_eq!(position_terms(DVec4::new(-1.0, 0.5, 9.0, 2.0), 0.5), 1.75);
}

/// A triangle of window positions `p` (kept unless `optional`), for the coverage tests.
fn flat(p: [DVec2; 3], optional: bool) -> Tri {
    Tri {
        p,
        z: [0.5; 3],
        inv_w: [1.0; 3],
        var: [[0.0; NV]; 3],
        hull: [I::ALL; NV],
        z_hull: I::ALL,
        delta: 0.01,
        optional,
    }
}

/// Random triangles over a 24 x 18 grid and past its sides (edges of 3 px or more), random pairs
/// sharing an edge (folded onto one side of it or not), a quad of two triangles sharing its
/// diagonal, two overlapping triangles on one side of a shared edge, and three sharing one edge.
fn meshes() -> Vec<Vec<Tri>> {
    let mut seed = 0x2545_f491u32;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        f64::from(seed >> 8) / 16_777_216.0
    };
    let mut out = Vec::new();
    while out.len() < 60 {
        let p: [DVec2; 3] = std::array::from_fn(|_| DVec2::new(rnd() * 34.0 - 5.0, rnd() * 28.0 - 5.0));
        if (0..3).all(|k| (p[k] - p[(k + 1) % 3]).length() >= 3.0) {
            out.push(vec![flat(p, out.len() % 7 == 3)]);
        }
    }
    // Pairs sharing an edge, their third vertices on its two sides (a fold where the second
    // is on the first's side), the edge taken either way round.
    while out.len() < 100 {
        let (a, c) = (DVec2::new(rnd() * 30.0 - 3.0, rnd() * 24.0 - 3.0), DVec2::new(rnd() * 30.0, rnd() * 24.0));
        let normal = (c - a).perp().normalize_or_zero();
        let along = |t: f64| a + (c - a) * t;
        let b = along(rnd()) + normal * (2.0 + rnd() * 8.0);
        let fold = out.len() % 3 == 0;
        let d = along(rnd()) + normal * (2.0 + rnd() * 8.0) * if fold { 1.0 } else { -1.0 };
        if (c - a).length() >= 3.0 {
            let second = if out.len() % 2 == 0 { [a, c, d] } else { [c, a, d] };
            out.push(vec![flat([a, b, c], false), flat(second, false)]);
        }
    }
    let [a, b, c, d] = [(2.3, 3.6), (19.7, 2.2), (21.1, 15.4), (3.9, 14.8)].map(|(x, y)| DVec2::new(x, y));
    out.push(vec![flat([a, b, c], false), flat([a, c, d], false)]);
    out.push(vec![flat([a, b, c], false), flat([a, c, (a + b) * 0.5 + DVec2::new(0.0, 3.0)], false)]);
    out.push(vec![flat([a, b, c], false), flat([a, c, d], false), flat([c, a, b + DVec2::new(1.0, 0.5)], false)]);
    out
}

/// The distance from `q` to the segment `a`-`b`.
fn to_segment(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    (a + (b - a) * t - q).length()
}

/// Every pixel whose centre lies within the coverage error of a kept triangle's silhouette
/// edge (one not shared by exactly two kept triangles lying on its two sides) is marked, and no
/// other, whatever the error (up to the 0.45 px the search's margins allow).
#[test]
fn the_silhouette_is_every_centre_near_an_unshared_edge() {
    let (width, height) = (24u32, 18u32);
    for (m, tris) in meshes().into_iter().enumerate() {
        let eps = [0.01, 0.09, 0.2, 0.3, 0.45][m % 5];
        let kept: Vec<&Tri> = tris.iter().filter(|t| !t.optional).collect();
        let side = |t: &Tri, a: DVec2, b: DVec2| {
            let c = t.p.into_iter().find(|&v| v != a && v != b).unwrap();
            ((b - a).perp_dot(c - a)).signum()
        };
        let mut unshared = Vec::new();
        for t in &kept {
            for k in 0..3 {
                let (a, b) = (t.p[k], t.p[(k + 1) % 3]);
                let with: Vec<&&Tri> = kept.iter().filter(|u| u.p.contains(&a) && u.p.contains(&b)).collect();
                if !(with.len() == 2 && side(with[0], a, b) != side(with[1], a, b)) {
                    unshared.push((a, b));
                }
            }
        }
        let near = silhouette(&tris, width, height, eps);
        for y in 0..height {
            for x in 0..width {
                let q = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                let want = unshared.iter().any(|&(a, b)| to_segment(q, a, b) <= 2.0 * eps);
                assert_eq!(near[(y * width + x) as usize], want, "mesh {m} eps {eps} at ({x}, {y})");
            }
        }
    }
}

/// `each_fragment` visits every centre that lies within the coverage error of a triangle (the
/// least a snapped vertex can reach), as the coverage test classes it, and the same fragments
/// in the same order whichever rows it is asked for.
#[test]
fn each_fragment_reaches_every_centre_within_the_error() {
    let (width, height) = (24u32, 18u32);
    for (m, tris) in meshes().into_iter().enumerate() {
        // (Its margins hold for any error; the large ones show a margin a pixel short.)
        let eps = [0.01, 0.09, 0.3, 0.8, 1.5][m % 5];
        let near_silhouette = vec![false; (width * height) as usize];
        let g = Geometry { tris, near_silhouette, width, height, eps };
        let mut all = Vec::new();
        g.each_fragment(0..height, |x, y, c, ti| all.push((ti, y, x, c)));
        for (ti, t) in g.tris.iter().enumerate() {
            let edges = t.edges().unwrap();
            for y in 0..height {
                for x in 0..width {
                    let q = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let close = t.inside(q) || (0..3).any(|k| to_segment(q, t.p[k], t.p[(k + 1) % 3]) <= eps);
                    if close {
                        let c = edges.cover(q, eps, t.optional).unwrap();
                        assert!(all.contains(&(ti, y, x, c)), "mesh {m} eps {eps} triangle {ti} misses ({x}, {y})");
                    }
                }
            }
        }
        // Rows in three bands: the same fragments, each band's in order.
        let mut banded = Vec::new();
        for rows in [0..5, 5..6, 6..height] {
            g.each_fragment(rows, |x, y, c, ti| banded.push((ti, y, x, c)));
        }
        let key = |v: &(usize, u32, u32, Cover)| (v.1, v.0, v.2);
        let (mut a, mut b) = (all.clone(), banded);
        a.sort_by_key(key);
        b.sort_by_key(key);
        assert_eq!(a, b, "mesh {m}");
    }
}

/// The snapping allowance, the area's error and the coverage error, each at values where
/// every term shows: the sub-pixel step plus 8 ULPs of the position's magnitude across the
/// viewport; sqrt(2) delta per unit of perimeter plus 4 delta^2; sqrt(2) delta and 1%.
#[test]
fn the_error_bounds_are_their_formulas() {
    let ulp = super::super::interval::ULP;
    assert_eq!(snapping(0.0625, 3.0, 1920.0), 0.0625 + 8.0 * ulp * 3.0 * 1920.0);
    assert_eq!(snapping(0.25, 1e9, 1000.0), 0.25 + 8e12 * ulp);
    // A 3-4-5 triangle: perimeter 12.
    let p = [DVec2::new(1.0, 2.0), DVec2::new(4.0, 2.0), DVec2::new(4.0, 6.0)];
    assert_eq!(area_error(p, 0.5), std::f64::consts::SQRT_2 * 0.5 * 12.0 + 1.0);
    assert_eq!(area_error(p, 2.0), std::f64::consts::SQRT_2 * 24.0 + 16.0);
    assert_eq!(coverage_error(2.0), std::f64::consts::SQRT_2 * 2.0 * 1.01);
}

/// Neighbourhoods reused along a row are the ones made afresh: on the next pixel of a row, on
/// another triangle at the next pixel (the key is the triangle too), on the next row and after
/// a jump, bit for bit.
#[test]
fn a_reused_neighbourhood_is_the_fresh_one() {
    let tri = |k: f64| Tri {
        p: [DVec2::new(1.0 + k, 2.0), DVec2::new(40.0, 7.0 + k), DVec2::new(9.0, 30.0 - k)],
        z: [0.1, 0.5 + 0.1 * k, 0.9],
        inv_w: [1.0, 0.5 + k, 0.25],
        var: std::array::from_fn(|v| std::array::from_fn(|c| (v * NV + c) as f64 * (0.3 + k))),
        hull: [I::ALL; NV],
        z_hull: I::ALL,
        delta: 0.01,
        optional: false,
    };
    let tris = [tri(0.0), tri(1.5), tri(-0.75)];
    let bits = |g: &[Sample; 9]| g.map(|s| (s.var.map(f64::to_bits), s.z.to_bits(), s.spread.to_bits()));
    let mut around = Neighbourhoods::default();
    let calls = [(0, 5, 3), (0, 6, 3), (0, 7, 3), (1, 8, 3), (1, 9, 3), (0, 10, 3), (0, 10, 4), (0, 11, 4)];
    let more = [(2, 12, 4), (2, 20, 9), (2, 21, 9), (0, 22, 9), (0, 23, 10), (0, 0, 10), (0, 1, 10)];
    for (ti, x, y) in calls.into_iter().chain(more) {
        let got = bits(around.of(ti, &tris[ti], x, y));
        assert_eq!(got, bits(&tris[ti].neighbourhood(x, y)), "triangle {ti} at ({x}, {y})");
    }
}

/// The coverage test's claims hold for every snapping: a centre it calls covered is inside the
/// triangle with its vertices moved to every corner of their reach (`eps / (sqrt(2) 1.01)` per
/// axis), one it calls uncovered is outside all of them; and it is not vacuous: a centre inside
/// every corner of three times that reach is covered (outside, it may stay undecided: the error
/// grows past an edge's ends, where the edge turns about its nearer end).
#[test]
fn the_coverage_test_holds_for_every_snapping() {
    let corners = |t: &Tri, reach: f64| -> Vec<Tri> {
        let offsets = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)].map(|(x, y)| DVec2::new(x, y) * reach);
        let mut out = Vec::new();
        for i in 0..64 {
            let p = std::array::from_fn(|v| t.p[v] + offsets[(i >> (2 * v)) & 3]);
            out.push(flat(p, false));
        }
        out
    };
    let (mut covered, mut uncovered) = (0, 0);
    for (m, tris) in meshes().into_iter().enumerate() {
        let eps = [0.05, 0.09, 0.2, 0.35][m % 4];
        let reach = eps / (std::f64::consts::SQRT_2 * 1.01);
        for t in tris.iter().filter(|t| !t.optional) {
            let edges = t.edges().unwrap();
            let (near, far) = (corners(t, reach), corners(t, 3.0 * reach));
            for y in 0..18 {
                for x in 0..24 {
                    let q = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    let c = edges.cover(q, eps, false);
                    match c {
                        Some(Cover::In) => assert!(near.iter().all(|u| u.inside(q)), "mesh {m} ({x}, {y}) In"),
                        None => assert!(near.iter().all(|u| !u.inside(q)), "mesh {m} ({x}, {y}) None"),
                        Some(Cover::Maybe) => {}
                    }
                    if far.iter().all(|u| u.inside(q)) {
                        assert_eq!(c, Some(Cover::In), "mesh {m} ({x}, {y}) deep inside");
                        covered += 1;
                    }
                    if far.iter().all(|u| !u.inside(q)) && c.is_none() {
                        uncovered += 1;
                    }
                }
            }
        }
    }
    assert!(covered > 1_000 && uncovered > 10_000, "{covered} {uncovered}");
}
