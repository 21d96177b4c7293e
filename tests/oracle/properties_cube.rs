//! Property tests of the cube-map math (docs/DESIGN.md §3): face selection and its inverse, constant maps,
//! bilinear continuity across face edges and corners, nearest sampling against an independent
//! reference of the Vulkan face table, `resolve_texel`'s edge adjacency, and no panics on any f32.

use glam::Vec3;
use proptest::prelude::*;
use skyrast::cube::{direction_to_face, face_to_direction, nearest_texel, resolve_texel, select_face};
use skyrast::{CubeFace, CubeMap, FilterMode, ProceduralSky, TextureFormat};

const FORMATS: [TextureFormat; 4] =
    [TextureFormat::Rgba8Unorm, TextureFormat::Rgba8UnormSrgb, TextureFormat::Rgba16Float, TextureFormat::Rgba32Float];

// ---------------------------------------------------------------------------------------------------
// Independent reference of docs/DESIGN.md §3's table, written from the text, not from src/cube/face.rs.
// ---------------------------------------------------------------------------------------------------

/// Layer index (+X -X +Y -Y +Z -Z = 0..6), sc, tc and |ma| per the Vulkan table, ties z over y over x.
fn reference_face(d: [f32; 3]) -> (usize, f32, f32, f32) {
    let [x, y, z] = d;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    // The major axis: z unless another is strictly larger; then y unless x is strictly larger.
    let axis = if az >= ax && az >= ay {
        2
    } else if ay >= ax {
        1
    } else {
        0
    };
    // The sign is decided by a comparison (so -0.0 counts as positive).
    let negative = d[axis] < 0.0;
    match (axis, negative) {
        (0, false) => (0, -z, -y, ax),
        (0, true) => (1, z, -y, ax),
        (1, false) => (2, x, z, ay),
        (1, true) => (3, x, -z, ay),
        (2, false) => (4, x, -y, az),
        _ => (5, -x, -y, az),
    }
}

/// The texel docs/DESIGN.md §3's nearest rule names: (layer, x, y).
fn reference_nearest(d: [f32; 3], n: u32) -> (usize, u32, u32) {
    let (face, sc, tc, ma) = reference_face(d);
    let s = (sc / ma) * 0.5 + 0.5;
    let t = (tc / ma) * 0.5 + 0.5;
    let nf = n as f32;
    let texel = |c: f32| -> u32 {
        let f = (c * nf).floor();
        // NaN (the zero vector) and anything below 0 go to 0; anything past the face to N - 1.
        if f >= (n - 1) as f32 {
            n - 1
        } else if f >= 0.0 {
            f as u32
        } else {
            0
        }
    };
    (face, texel(s), texel(t))
}

fn face_axis(face: CubeFace) -> usize {
    face.index() / 2
}

fn v3(d: [f32; 3]) -> Vec3 {
    Vec3::from_array(d)
}

fn normalized_f64(v: Vec3) -> [f64; 3] {
    let (x, y, z) = (v.x as f64, v.y as f64, v.z as f64);
    let l = (x * x + y * y + z * z).sqrt();
    [x / l, y / l, z / l]
}

/// A direction component: mostly ordinary, sometimes small integers (ties), zeros or tiny values.
fn component() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1.0e3f32..1.0e3,
        2 => (-3i32..=3).prop_map(|i| i as f32),
        1 => -1.0e-3f32..1.0e-3,
        1 => Just(-0.0f32),
    ]
}

fn direction() -> impl Strategy<Value = [f32; 3]> {
    [component(), component(), component()]
}

fn any_face() -> impl Strategy<Value = CubeFace> {
    (0usize..6).prop_map(CubeFace::from_index)
}

// ---------------------------------------------------------------------------------------------------
// 1. Direction <-> (face, s, t)
// ---------------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// direction -> (face, s, t) -> direction is parallel to the input, s and t lie in [0, 1], and
    /// away from face boundaries the reconstruction selects the same face.
    #[test]
    fn face_mapping_round_trips(d in direction()) {
        let v = v3(d);
        prop_assume!(v.abs().max_element() > 0.0);
        let (face, s, t) = direction_to_face(v);
        prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t), "s {s} t {t} for {d:?}");
        let r = face_to_direction(face, s, t);
        // The major component of the reconstruction is exactly +-1 along the face's axis.
        let axis = face_axis(face);
        let sign = if face.index() % 2 == 0 { 1.0 } else { -1.0 };
        prop_assert_eq!(r.to_array()[axis], sign);
        let (a, b) = (normalized_f64(v), normalized_f64(r));
        for c in 0..3 {
            prop_assert!((a[c] - b[c]).abs() <= 1e-5, "{d:?} -> {face:?} ({s}, {t}) -> {r:?}");
        }
        // Away from a boundary (second-largest magnitude at most (1 - 1e-4) of the largest), the
        // reconstruction must select the same face.
        let mut m = d.map(|c| c.abs());
        m.sort_by(f32::total_cmp);
        if m[1] < m[2] * (1.0 - 1e-4) {
            prop_assert_eq!(direction_to_face(r).0, face);
        }
    }

    /// The face the library selects is the reference's, with the same (sc, tc) and |ma|.
    #[test]
    fn select_face_matches_the_vulkan_table(d in direction()) {
        let (face, ma, sc, tc) = select_face(v3(d));
        let (rf, rsc, rtc, rma) = reference_face(d);
        prop_assert_eq!(face.index(), rf);
        prop_assert_eq!(ma.to_bits(), rma.to_bits());
        prop_assert_eq!(sc.to_bits(), rsc.to_bits());
        prop_assert_eq!(tc.to_bits(), rtc.to_bits());
    }

    /// Exact ties between equal magnitudes, with any signs and scale: z wins over y wins over x.
    #[test]
    fn face_ties_prefer_z_then_y(m in 1.0e-30f32..1.0e30, signs in [any::<bool>(), any::<bool>(), any::<bool>()],
                                 small in 0.0f32..1.0) {
        let sgn = |b: bool| if b { -1.0f32 } else { 1.0 };
        let (sx, sy, sz) = (sgn(signs[0]), sgn(signs[1]), sgn(signs[2]));
        let face_of = |d: [f32; 3]| direction_to_face(v3(d)).0;
        let z_face = if signs[2] { CubeFace::NegativeZ } else { CubeFace::PositiveZ };
        let y_face = if signs[1] { CubeFace::NegativeY } else { CubeFace::PositiveY };
        let k = small * m; // strictly smaller than m (or zero)
        prop_assert_eq!(face_of([sx * m, sy * m, sz * m]), z_face);
        prop_assert_eq!(face_of([sx * m, sy * k, sz * m]), z_face);
        prop_assert_eq!(face_of([sx * k, sy * m, sz * m]), z_face);
        prop_assert_eq!(face_of([sx * m, sy * m, sz * k]), y_face);
    }
}

#[test]
fn face_tie_rule_spot_checks() {
    use CubeFace::*;
    let cases: [([f32; 3], CubeFace); 14] = [
        ([1.0, 1.0, 1.0], PositiveZ),
        ([1.0, 1.0, 0.0], PositiveY),
        ([-1.0, 0.0, -1.0], NegativeZ),
        ([1.0, 0.0, 1.0], PositiveZ),
        ([1.0, -1.0, -1.0], NegativeZ),
        ([-1.0, -1.0, 0.0], NegativeY),
        ([-1.0, 1.0, 0.0], PositiveY),
        ([-2.0, 2.0, -2.0], NegativeZ),
        ([3.0, -3.0, 2.0], NegativeY),
        ([1.0, 0.0, 0.0], PositiveX),
        ([-1.0, 0.0, 0.0], NegativeX),
        ([-1.0, 0.5, -0.5], NegativeX),
        // Zero and negative-zero majors: comparisons, not sign bits, pick the face.
        ([0.0, 0.0, 0.0], PositiveZ),
        ([-0.0, -0.0, -0.0], PositiveZ),
    ];
    for (d, expected) in cases {
        assert_eq!(direction_to_face(v3(d)).0, expected, "{d:?}");
        assert_eq!(select_face(v3(d)).0, expected, "{d:?}");
    }
    // Each face's centre direction maps to (0.5, 0.5) and back.
    for face in CubeFace::ALL {
        let d = face_to_direction(face, 0.5, 0.5);
        assert_eq!(direction_to_face(d), (face, 0.5, 0.5));
    }
}

// ---------------------------------------------------------------------------------------------------
// 2. Constant maps sample exactly constant
// ---------------------------------------------------------------------------------------------------

fn constant_map(size: u32, format: TextureFormat, c: [f32; 4]) -> CubeMap {
    CubeMap::try_from_fn(size, format, |_, _, _| c).unwrap()
}

/// Directions at exact edges, corners, axes and texel boundaries, plus random ones.
fn special_directions() -> Vec<[f32; 3]> {
    let mut v = Vec::new();
    let vals = [-1.0f32, -0.5, -0.0, 0.0, 0.25, 0.5, 1.0, 0.999_999, -0.999_999];
    for &x in &vals {
        for &y in &vals {
            for &z in &vals {
                v.push([x, y, z]);
            }
        }
    }
    v
}

fn size_strategy() -> impl Strategy<Value = u32> {
    prop_oneof![3 => 1u32..=8, 1 => prop::sample::select(vec![13u32, 16, 31, 64, 128])]
}

fn color_strategy() -> impl Strategy<Value = [f32; 4]> {
    [0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0]
}

fn constant_case() -> impl Strategy<Value = (u32, TextureFormat, [f32; 4], Vec<[f32; 3]>)> {
    (size_strategy(), prop::sample::select(FORMATS.to_vec()), color_strategy(), prop::collection::vec(direction(), 32))
}

/// Every direction of a constant-map case: the special ones and the random ones, without the zero
/// vector (it has no direction: NaN weights; see `never_panics_on_any_direction`).
fn constant_case_directions(dirs: Vec<[f32; 3]>) -> impl Iterator<Item = [f32; 3]> {
    special_directions().into_iter().chain(dirs).filter(|d| d.iter().any(|c| *c != 0.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Nearest sampling of a constant cube map is bit-equal to the stored texel in every direction.
    #[test]
    fn constant_map_nearest_is_exactly_constant((size, format, c, dirs) in constant_case()) {
        let map = constant_map(size, format, c);
        let stored = map.texel(CubeFace::PositiveX, 0, 0);
        for d in constant_case_directions(dirs) {
            let got = map.sample(v3(d), FilterMode::Nearest);
            prop_assert_eq!(got.map(f32::to_bits), stored.map(f32::to_bits), "size {} {:?} dir {:?}", size, format, d);
        }
    }

    /// Linear sampling of a constant cube map is bit-equal to the stored texel in every direction,
    /// including exact edges and corners: the edge taps and the corner rule must not lose or gain
    /// weight.
    #[test]
    fn constant_map_linear_is_exactly_constant((size, format, c, dirs) in constant_case()) {
        let map = constant_map(size, format, c);
        let stored = map.texel(CubeFace::PositiveX, 0, 0);
        for d in constant_case_directions(dirs) {
            let got = map.sample(v3(d), FilterMode::Linear);
            prop_assert_eq!(got.map(f32::to_bits), stored.map(f32::to_bits),
                "size {} {:?} dir {:?}: {:?} != {:?}", size, format, d, got, stored);
        }
    }

    /// What does hold today: linear sampling of a constant map is within a few ulps of the texel
    /// everywhere (a lost or doubled tap at an edge or corner would be off by a quarter or more).
    #[test]
    fn constant_map_linear_is_constant_within_rounding((size, format, c, dirs) in constant_case()) {
        let map = constant_map(size, format, c);
        let stored = map.texel(CubeFace::PositiveX, 0, 0);
        for d in constant_case_directions(dirs) {
            let got = map.sample(v3(d), FilterMode::Linear);
            for k in 0..4 {
                prop_assert!((got[k] - stored[k]).abs() <= 4.0 * f32::EPSILON * stored[k],
                    "size {} {:?} dir {:?}: {:?} vs {:?}", size, format, d, got, stored);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// 3. Bilinear continuity across face edges and corners; no wrap or clamp inside a face
// ---------------------------------------------------------------------------------------------------

/// The largest channel difference between a texel and any of its four neighbours (across edges too).
fn max_adjacent_difference(map: &CubeMap) -> f32 {
    let n = map.size() as i64;
    let mut worst = 0.0f32;
    for face in CubeFace::ALL {
        for j in 0..n {
            for i in 0..n {
                let a = map.texel(face, i as u32, j as u32);
                for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let (f, x, y) = resolve_texel(face, i + di, j + dj, n).expect("one step is never a corner");
                    let b = map.texel(f, x as u32, y as u32);
                    for c in 0..4 {
                        worst = worst.max((a[c] - b[c]).abs());
                    }
                }
            }
        }
    }
    worst
}

fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// A map of unrelated texel values: continuity at an edge must hold for any content.
fn noise_map(size: u32, seed: u32) -> CubeMap {
    CubeMap::try_from_fn(size, TextureFormat::Rgba32Float, |f, x, y| {
        let k = hash(seed ^ hash((f.index() as u32 * 0x1000_0000) ^ (y * 0x1_0000) ^ x));
        std::array::from_fn(|c| (hash(k.wrapping_add(c as u32)) >> 8) as f32 / (1u32 << 24) as f32)
    })
    .unwrap()
}

/// A point on one of the 12 cube edges: axes `i` and `j` at +-1, the third coordinate `c`.
#[derive(Clone, Copy, Debug)]
struct EdgePoint {
    i: usize,
    j: usize,
    si: f32,
    sj: f32,
    c: f32,
}

fn edge_point() -> impl Strategy<Value = EdgePoint> {
    let along = prop_oneof![
        3 => -0.9999f32..0.9999,
        // Near a cube corner: within a few texels of it, where the corner rule applies.
        2 => (1.0e-4f32..0.1, any::<bool>()).prop_map(|(d, neg)| if neg { d - 1.0 } else { 1.0 - d }),
        1 => prop::sample::select(vec![-1.0f32, 1.0]),
    ];
    (0usize..3, 1usize..3, any::<bool>(), any::<bool>(), along).prop_map(|(i, k, ni, nj, c)| EdgePoint {
        i,
        j: (i + k) % 3,
        si: if ni { -1.0 } else { 1.0 },
        sj: if nj { -1.0 } else { 1.0 },
        c,
    })
}

const NUDGE: f32 = 1.0e-5;

/// The exact edge direction and its nudges just into each adjacent face (and the third face at a
/// corner), each with the face it must select.
fn around_edge(p: EdgePoint) -> Vec<(Vec3, Option<usize>)> {
    let k = 3 - p.i - p.j;
    let mut d = [0.0f32; 3];
    d[p.i] = p.si;
    d[p.j] = p.sj;
    d[k] = p.c;
    let face = |axis: usize, s: f32| 2 * axis + usize::from(s < 0.0);
    let nudge = |axis: usize| {
        let mut e = d;
        e[axis] *= 1.0 + NUDGE;
        v3(e)
    };
    let mut out = vec![(v3(d), None), (nudge(p.i), Some(face(p.i, p.si))), (nudge(p.j), Some(face(p.j, p.sj)))];
    if p.c.abs() == 1.0 {
        out.push((nudge(k), Some(face(k, p.c))));
    }
    out
}

fn check_continuity(map: &CubeMap, p: EdgePoint, factor: f32) -> Result<(), TestCaseError> {
    let bound = factor * max_adjacent_difference(map) + 1.0e-5;
    let pts = around_edge(p);
    for &(d, face) in &pts {
        if let Some(f) = face {
            prop_assert_eq!(direction_to_face(d).0.index(), f, "nudged {:?} selects the wrong face", d);
        }
    }
    let samples: Vec<[f32; 4]> = pts.iter().map(|(d, _)| map.sample_linear(*d)).collect();
    for a in 0..samples.len() {
        for b in a + 1..samples.len() {
            for c in 0..4 {
                let diff = (samples[a][c] - samples[b][c]).abs();
                prop_assert!(
                    diff <= bound,
                    "size {}: {:?} at {:?} = {:?} vs {:?} at {:?} = {:?} (diff {} > {})",
                    map.size(),
                    p,
                    pts[a].0,
                    samples[a],
                    pts[b].0,
                    pts[b].0,
                    samples[b],
                    diff,
                    bound
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    /// The direction-as-colour sky is continuous over every edge and near every corner: samples just
    /// either side of an edge differ by far less than one texel step.
    #[test]
    fn linear_is_continuous_across_edges_smooth_map(size in size_strategy(), p in edge_point()) {
        let map = ProceduralSky::Direction.build(size, TextureFormat::Rgba32Float).unwrap();
        check_continuity(&map, p, 0.05)?;
    }

    /// Same for unrelated texel values: any mismatch of the neighbour face, row or orientation shows.
    #[test]
    fn linear_is_continuous_across_edges_noise_map(size in 1u32..=9, seed in any::<u32>(), p in edge_point()) {
        let map = noise_map(size, seed);
        check_continuity(&map, p, 0.05)?;
    }
}

/// Size-2 map whose texel (x, y) of layer f holds id = 100 (f + 1) + 10 y + x, and f, x, y.
fn id_map() -> CubeMap {
    CubeMap::try_from_fn(2, TextureFormat::Rgba32Float, |f, x, y| {
        let f = f.index() as f32;
        [100.0 * (f + 1.0) + 10.0 * y as f32 + x as f32, f, x as f32, y as f32]
    })
    .unwrap()
}

fn id(face: CubeFace, x: u32, y: u32) -> [f32; 4] {
    let f = face.index() as f32;
    [100.0 * (f + 1.0) + 10.0 * y as f32 + x as f32, f, x as f32, y as f32]
}

fn weighted(taps: &[([f32; 4], f64)]) -> [f64; 4] {
    std::array::from_fn(|c| taps.iter().map(|(t, w)| t[c] as f64 * w).sum())
}

fn assert_close(got: [f32; 4], expected: [f64; 4], tol: f64, what: &str) {
    for c in 0..4 {
        assert!((got[c] as f64 - expected[c]).abs() <= tol, "{what}: got {got:?}, expected {expected:?}");
    }
}

/// Hand-computed bilinear samples of a size-2 map at face edges: the tap beyond the edge comes from
/// the adjacent face's texel (no clamp, no wrap). Weights are dyadic, so these are exact.
#[test]
fn linear_edge_taps_come_from_the_neighbour_face() {
    use CubeFace::*;
    let map = id_map();
    // (1, 0.5, 1): a tie, so +Z; s = 1, t = 0.25: u = 1.5 (i0 = 1, a = 0.5), v = 0 (j0 = 0, b = 0).
    // Taps +Z(1,0) and +Z(2,0) = +X(0,0) (the +X column z = +1, row y > 0), half each.
    // A clamp would give +Z(1,0) = 501 alone, a wrap 0.5 (+Z(1,0) + +Z(0,0)).
    let got = map.sample_linear(Vec3::new(1.0, 0.5, 1.0));
    assert_eq!(got, [300.5, 2.0, 0.5, 0.0]);
    assert_eq!(got[0], 0.5 * id(PositiveZ, 1, 0)[0] + 0.5 * id(PositiveX, 0, 0)[0]);

    // (0.75, 0.5, 1) on +Z: s = 0.875, u = 1.25, a = 0.25: 0.75 +Z(1,0) + 0.25 +X(0,0).
    let got = map.sample_linear(Vec3::new(0.75, 0.5, 1.0));
    assert_eq!(got, [0.75 * 501.0 + 0.25 * 100.0, 0.75 * 4.0, 0.75, 0.0]);

    // The same edge from the +X side, (1, 0.5, 0.75): sc = -z, s = 0.125, u = -0.25, i0 = -1, a = 0.75:
    // 0.25 +X(-1,0) = +Z(1,0) and 0.75 +X(0,0).
    let got = map.sample_linear(Vec3::new(1.0, 0.5, 0.75));
    assert_eq!(got, [0.25 * 501.0 + 0.75 * 100.0, 0.25 * 4.0, 0.25, 0.0]);

    // +Z's top edge (t = 0) meets +Y's row z > 0 (row 1). (0.25, 0.75, 1): s = 0.625, u = 0.75
    // (i0 = 0, a = 0.75); t = 0.125, v = -0.25 (j0 = -1, b = 0.75). Taps in order
    // +Z(0,-1) = +Y(0,1), +Z(1,-1) = +Y(1,1), +Z(0,0), +Z(1,0), weights 1/16, 3/16, 3/16, 9/16.
    let got = map.sample_linear(Vec3::new(0.25, 0.75, 1.0));
    let expected = weighted(&[
        (id(PositiveY, 0, 1), 0.0625),
        (id(PositiveY, 1, 1), 0.1875),
        (id(PositiveZ, 0, 0), 0.1875),
        (id(PositiveZ, 1, 0), 0.5625),
    ]);
    assert_eq!(expected[0], 453.25);
    assert_close(got, expected, 0.0, "+Z/+Y edge");

    // -Z's bottom edge (t = 1) meets -Y's row z < 0 (row 1), with s flipped (-Z: sc = -x; -Y: sc = +x).
    // (-0.25, -0.75, -1): s = 0.625, u = 0.75 (i0 = 0, a = 0.75); t = 0.875, v = 1.25 (j0 = 1, b = 0.25).
    // Taps -Z(0,1), -Z(1,1), -Z(0,2) = -Y(1,1), -Z(1,2) = -Y(0,1); weights 3/16, 9/16, 1/16, 3/16.
    let got = map.sample_linear(Vec3::new(-0.25, -0.75, -1.0));
    let expected = weighted(&[
        (id(NegativeZ, 0, 1), 0.1875),
        (id(NegativeZ, 1, 1), 0.5625),
        (id(NegativeY, 1, 1), 0.0625),
        (id(NegativeY, 0, 1), 0.1875),
    ]);
    assert_eq!(expected[0], 560.625);
    assert_close(got, expected, 0.0, "-Z/-Y edge");
}

/// Hand-computed samples at cube corners: the tap outside the face in both coordinates is dropped and
/// each of the other three taps gets a third of its weight.
#[test]
fn linear_corner_rule_splits_the_dropped_weight() {
    use CubeFace::*;
    let map = id_map();
    // Exactly at the (+X, +Y, +Z) corner, (1, 1, 1) -> +Z, s = 1, t = 0: u = 1.5, v = -0.5, a = b = 0.5.
    // Taps +Z(1,-1) = +Y(1,1), +Z(2,-1) (corner, dropped), +Z(1,0), +Z(2,0) = +X(0,0): 1/4 + 1/12 each.
    let third = 1.0 / 3.0;
    let expected =
        weighted(&[(id(PositiveY, 1, 1), third), (id(PositiveZ, 1, 0), third), (id(PositiveX, 0, 0), third)]);
    assert!((expected[0] - 304.0).abs() < 1e-9);
    assert_close(map.sample_linear(Vec3::new(1.0, 1.0, 1.0)), expected, 1e-4, "corner (1,1,1)");

    // Off-centre in the corner region: (0.75, 0.75, 1) on +Z: s = 0.875 (u = 1.25, a = 0.25),
    // t = 0.125 (v = -0.25, b = 0.75). Weights 3/16, 1/16 (dropped), 9/16, 3/16; a third of 1/16 each.
    let share = 0.0625 / 3.0;
    let expected = weighted(&[
        (id(PositiveY, 1, 1), 0.1875 + share),
        (id(PositiveZ, 1, 0), 0.5625 + share),
        (id(PositiveX, 0, 0), 0.1875 + share),
    ]);
    assert!((expected[0] - 377.875).abs() < 1e-9);
    assert_close(map.sample_linear(Vec3::new(0.75, 0.75, 1.0)), expected, 1e-4, "corner region (0.75,0.75,1)");

    // The opposite corner, (-1, -1, -1) -> -Z, s = t = 1: taps -Z(1,1), -Z(2,1) = -X(0,1),
    // -Z(1,2) = -Y(0,1), -Z(2,2) dropped.
    let expected =
        weighted(&[(id(NegativeZ, 1, 1), third), (id(NegativeX, 0, 1), third), (id(NegativeY, 0, 1), third)]);
    assert_close(map.sample_linear(Vec3::new(-1.0, -1.0, -1.0)), expected, 1e-4, "corner (-1,-1,-1)");
}

// ---------------------------------------------------------------------------------------------------
// 4. Nearest sampling reads the texel the Vulkan table names
// ---------------------------------------------------------------------------------------------------

/// Texel (x, y) of layer f holds (f, x, y, 1).
fn coordinate_map(size: u32) -> CubeMap {
    CubeMap::try_from_fn(size, TextureFormat::Rgba32Float, |f, x, y| [f.index() as f32, x as f32, y as f32, 1.0])
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn nearest_reads_the_reference_texel(size in size_strategy(), dirs in prop::collection::vec(direction(), 8)) {
        let map = coordinate_map(size);
        for d in dirs {
            let (f, x, y) = reference_nearest(d, size);
            let got = map.sample_nearest(v3(d));
            prop_assert_eq!(got, [f as f32, x as f32, y as f32, 1.0], "size {} dir {:?}", size, d);
            prop_assert_eq!(map.sample(v3(d), FilterMode::Nearest), got);
            let (nf, nx, ny) = nearest_texel(v3(d), size);
            prop_assert_eq!((nf.index(), nx, ny), (f, x, y));
        }
    }
}

#[test]
fn nearest_spot_checks() {
    // Size 4: texel boundaries at s = 0.25, 0.5, 0.75; floor(s * 4).
    let map = coordinate_map(4);
    let at = |d: [f32; 3]| map.sample_nearest(v3(d));
    // +X centre (1, 0, 0): s = t = 0.5 -> texel (2, 2).
    assert_eq!(at([1.0, 0.0, 0.0]), [0.0, 2.0, 2.0, 1.0]);
    // +X, sc = -z = -1 + tiny, tc = -y: (1, 1, 0.999) -> s ~ 0, t = 0 -> (0, 0).
    assert_eq!(at([1.0, 0.999, 0.999]), [0.0, 0.0, 0.0, 1.0]);
    // -X, sc = +z: z = 0.9 -> s = 0.95 -> 3; tc = -y, y = -0.9 -> t = 0.95 -> 3.
    assert_eq!(at([-1.0, -0.9, 0.9]), [1.0, 3.0, 3.0, 1.0]);
    // +Y, sc = x, tc = z: (0.6, 1, -0.6) -> s = 0.8 (3), t = 0.2 (0).
    assert_eq!(at([0.6, 1.0, -0.6]), [2.0, 3.0, 0.0, 1.0]);
    // -Y, sc = x, tc = -z: (0.6, -1, -0.6) -> s = 0.8 (3), t = 0.8 (3).
    assert_eq!(at([0.6, -1.0, -0.6]), [3.0, 3.0, 3.0, 1.0]);
    // +Z, sc = x, tc = -y: (-0.6, 0.6, 1) -> s = 0.2 (0), t = 0.2 (0).
    assert_eq!(at([-0.6, 0.6, 1.0]), [4.0, 0.0, 0.0, 1.0]);
    // -Z, sc = -x, tc = -y: (-0.6, 0.6, -1) -> s = 0.8 (3), t = 0.2 (0).
    assert_eq!(at([-0.6, 0.6, -1.0]), [5.0, 3.0, 0.0, 1.0]);
    // s = 1 exactly (an edge) clamps to N - 1: (1, 0, 1) -> +Z, s = 1, t = 0.5.
    assert_eq!(at([1.0, 0.0, 1.0]), [4.0, 3.0, 2.0, 1.0]);
    // s = 0.5 exactly goes to texel 2 (floor), not 1.
    assert_eq!(at([0.0, 0.0, 1.0]), [4.0, 2.0, 2.0, 1.0]);
}

// ---------------------------------------------------------------------------------------------------
// 5. resolve_texel: edge adjacency
// ---------------------------------------------------------------------------------------------------

const STEPS: [(i64, i64); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];

fn on_border(i: i64, j: i64, n: i64) -> bool {
    i == 0 || j == 0 || i == n - 1 || j == n - 1
}

fn inside(i: i64, j: i64, n: i64) -> bool {
    (0..n).contains(&i) && (0..n).contains(&j)
}

/// The texel across the edge found geometrically: the out-of-face texel's centre, extrapolated on
/// the face's plane, seen as a direction; its nearest texel (by the reference) is on the neighbour.
fn geometric_neighbour(face: CubeFace, i: i64, j: i64, n: i64) -> (usize, u32, u32) {
    let nf = n as f32;
    let d = face_to_direction(face, (i as f32 + 0.5) / nf, (j as f32 + 0.5) / nf);
    reference_nearest(d.to_array(), n as u32)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// One step out of any edge texel lands on an edge texel of an adjacent (not the same, not the
    /// opposite) face, the one geometry says; from there, exactly one step leads back, to the start.
    #[test]
    fn resolve_texel_steps_out_and_back(n in 1i64..=64, face in any_face(), side in 0usize..4, k in 0i64..64) {
        let k = k % n;
        // A texel on the chosen side, and the step that leaves the face through that side.
        let (i, j, step) = match side {
            0 => (0, k, (-1, 0)),
            1 => (n - 1, k, (1, 0)),
            2 => (k, 0, (0, -1)),
            _ => (k, n - 1, (0, 1)),
        };
        let (oi, oj) = (i + step.0, j + step.1);
        let (f2, i2, j2) = resolve_texel(face, oi, oj, n).expect("one step out is never a corner");
        prop_assert_ne!(f2, face);
        prop_assert_ne!(face_axis(f2), face_axis(face), "{:?} -> {:?} is the opposite face", face, f2);
        prop_assert!(inside(i2, j2, n) && on_border(i2, j2, n), "{:?} ({}, {}) -> ({}, {})", f2, i2, j2, oi, oj);
        prop_assert_eq!(geometric_neighbour(face, oi, oj, n), (f2.index(), i2 as u32, j2 as u32));
        // Back: among the steps that leave f2 from (i2, j2), exactly one returns to `face`, at (i, j).
        let back: Vec<_> = STEPS
            .iter()
            .filter(|s| !inside(i2 + s.0, j2 + s.1, n))
            .filter_map(|s| resolve_texel(f2, i2 + s.0, j2 + s.1, n))
            .filter(|r| r.0 == face)
            .collect();
        prop_assert_eq!(back, vec![(face, i, j)]);
    }

    /// Inside a face a texel resolves to itself; outside in both coordinates (a cube corner), None.
    #[test]
    fn resolve_texel_identity_and_corners(n in 1i64..=64, face in any_face(), i in 0i64..64, j in 0i64..64,
                                          ci in any::<bool>(), cj in any::<bool>()) {
        let (i, j) = (i % n, j % n);
        prop_assert_eq!(resolve_texel(face, i, j, n), Some((face, i, j)));
        let x = if ci { -1 } else { n };
        let y = if cj { -1 } else { n };
        prop_assert_eq!(resolve_texel(face, x, y, n), None);
    }
}

/// For every pair of adjacent faces, stepping out of A into B maps A's n texels along that edge onto
/// B's n texels along the matching edge one to one, and stepping back from B is its inverse.
#[test]
fn resolve_texel_is_a_bijection_between_edge_rows() {
    type Texel = (i64, i64);
    for n in 1i64..=9 {
        // (A, B) -> (A's edge texels facing B, the B texels they step into), in the same order.
        let mut edges: std::collections::HashMap<(CubeFace, CubeFace), (Vec<Texel>, Vec<Texel>)> =
            std::collections::HashMap::new();
        for face in CubeFace::ALL {
            for (side, step) in STEPS.iter().enumerate() {
                let sources: Vec<Texel> = (0..n)
                    .map(|k| match side {
                        0 => (0, k),
                        1 => (n - 1, k),
                        2 => (k, 0),
                        _ => (k, n - 1),
                    })
                    .collect();
                let images: Vec<(CubeFace, i64, i64)> = sources
                    .iter()
                    .map(|&(i, j)| resolve_texel(face, i + step.0, j + step.1, n).expect("not a corner"))
                    .collect();
                let target = images[0].0;
                assert!(images.iter().all(|r| r.0 == target), "n {n} {face:?} side {side}: {images:?}");
                assert_ne!(face_axis(target), face_axis(face));
                let images: Vec<Texel> = images.iter().map(|r| (r.1, r.2)).collect();
                // The images are distinct and all on one edge row or column of the target face.
                let set: std::collections::HashSet<_> = images.iter().collect();
                assert_eq!(set.len(), n as usize, "n {n} {face:?} side {side}: {images:?}");
                let same_col = images.iter().all(|r| r.0 == images[0].0) && (images[0].0 == 0 || images[0].0 == n - 1);
                let same_row = images.iter().all(|r| r.1 == images[0].1) && (images[0].1 == 0 || images[0].1 == n - 1);
                assert!(same_col || same_row, "n {n} {face:?} side {side}: {images:?}");
                // Neighbouring texels along A's edge stay neighbours along B's edge (no shuffling).
                for w in images.windows(2) {
                    assert_eq!((w[0].0 - w[1].0).abs() + (w[0].1 - w[1].1).abs(), 1, "n {n} {face:?}: {images:?}");
                }
                assert!(
                    edges.insert((face, target), (sources, images)).is_none(),
                    "{face:?} has two edges to {target:?}"
                );
            }
        }
        // Each face has 4 distinct neighbours: 24 directed adjacencies.
        assert_eq!(edges.len(), 24);
        for ((a, b), (sources, images)) in &edges {
            let (back_sources, back_images) = &edges[&(*b, *a)];
            for (src, img) in sources.iter().zip(images) {
                // B's texel `img` is on B's edge facing A, and stepping back from it returns to `src`.
                let k = back_sources.iter().position(|t| t == img).unwrap_or_else(|| {
                    panic!("n {n}: {a:?}{src:?} -> {b:?}{img:?}, which is not on {b:?}'s edge to {a:?}")
                });
                assert_eq!(&back_images[k], src, "n {n}: {a:?} -> {b:?} -> {a:?} does not return");
            }
        }
        for face in CubeFace::ALL {
            for (x, y) in [(-1, -1), (n, -1), (-1, n), (n, n)] {
                assert_eq!(resolve_texel(face, x, y, n), None, "n {n} {face:?} ({x}, {y})");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// 6. Never a panic for any f32 direction
// ---------------------------------------------------------------------------------------------------

fn any_component() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => proptest::num::f32::ANY,
        1 => prop::sample::select(vec![
            0.0f32, -0.0, 1.0, -1.0, f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1.0e-45, -1.0e-45, f32::MAX,
            f32::MIN, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, f32::EPSILON,
        ]),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    /// Any direction, including NaN, infinities, zeros, subnormals and huge values: no panic with
    /// either filter; nearest returns a stored texel; and for finite, non-zero directions linear is a
    /// convex combination of texel values (within rounding).
    #[test]
    fn never_panics_on_any_direction(size in 1u32..=5, seed in any::<u32>(),
                                     d in [any_component(), any_component(), any_component()]) {
        let map = noise_map(size, seed);
        let v = v3(d);
        let (face, s, t) = direction_to_face(v);
        let _ = face_to_direction(face, s, t);
        let _ = select_face(v);
        let (nf, nx, ny) = nearest_texel(v, size);
        prop_assert!(nx < size && ny < size);
        prop_assert_eq!(map.sample_nearest(v).map(f32::to_bits), map.texel(nf, nx, ny).map(f32::to_bits));
        let lin = map.sample(v, FilterMode::Linear);
        let finite_nonzero = d.iter().all(|c| c.is_finite()) && d.iter().any(|c| *c != 0.0);
        if finite_nonzero {
            prop_assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t), "s {s} t {t} for {d:?}");
            for c in lin {
                prop_assert!((-1e-5..=1.0 + 1e-5).contains(&c), "linear sample {lin:?} of {d:?} is out of range");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Nearest mip selection at exact half levels (Vulkan 16.6.5: d = ceil(lambda + 1/2) - 1)
// ---------------------------------------------------------------------------------------------------

/// A cube texture whose level k is the constant colour k / 8 in red: a sample names its level.
fn level_coded_cube(levels: u32) -> skyrast::CubeTexture {
    let chain = (0..levels)
        .map(|k| {
            CubeMap::try_from_fn(1 << (levels - 1 - k), TextureFormat::Rgba32Float, |_, _, _| {
                [k as f32 / 8.0, 0.0, 0.0, 1.0]
            })
            .unwrap()
        })
        .collect();
    skyrast::CubeTexture::from_levels(chain).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// With mipmap filter nearest, lambda exactly k + 1/2 rounds down to level k (Vulkan's
    /// `ceil(lambda + 1/2) - 1`, not round-half-up), a little above it reads level k + 1, and
    /// lambda exactly k reads level k; through the cube texture's sampling, with either filter.
    #[test]
    fn nearest_mip_selection_rounds_half_levels_down(
        levels in 2u32..=7,
        k_raw in 0u32..6,
        linear in any::<bool>(),
        d in [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
    ) {
        let dir = Vec3::from_array(d);
        prop_assume!(dir.abs().max_element() > 1e-3);
        let k = k_raw % (levels - 1);
        let cube = level_coded_cube(levels);
        let filter = if linear { FilterMode::Linear } else { FilterMode::Nearest };
        let sampler = skyrast::Sampler::new(filter, skyrast::MipmapFilterMode::Nearest);
        let level_of = |lambda: f32| (cube.sample(dir, lambda, &sampler)[0] * 8.0) as u32;
        let half = k as f32 + 0.5;
        prop_assert_eq!(level_of(half), k, "lambda = {} reads level {}", half, k);
        // Just above (by more than the rounding of lambda + 1/2 in f32) reads the next level.
        prop_assert_eq!(level_of(half + 1.0 / 1024.0), k + 1);
        prop_assert_eq!(level_of(half - 1.0 / 1024.0), k);
        prop_assert_eq!(level_of(k as f32), k);
        prop_assert_eq!(sampler.select(half, levels as usize).1, k as usize);
    }
}

/// An explicit mip chain must halve its size at every level and keep one format: either mistake
/// alone is refused, naming the level.
#[test]
fn explicit_mip_chains_are_checked() {
    let map = |size: u32, format: TextureFormat| CubeMap::try_from_fn(size, format, |_, _, _| [0.5; 4]).unwrap();
    let f = TextureFormat::Rgba8Unorm;
    assert!(skyrast::CubeTexture::from_levels(vec![map(8, f), map(4, f), map(2, f), map(1, f)]).is_ok());
    assert!(skyrast::CubeTexture::from_levels(vec![]).is_err(), "no level");
    let wrong_size = skyrast::CubeTexture::from_levels(vec![map(8, f), map(2, f)]).unwrap_err().to_string();
    assert!(wrong_size.contains("cube level 1 is 2"), "{wrong_size}");
    let wrong_format =
        skyrast::CubeTexture::from_levels(vec![map(8, f), map(4, TextureFormat::Rgba16Float)]).unwrap_err().to_string();
    assert!(wrong_format.contains("rgba16float"), "{wrong_format}");
}
