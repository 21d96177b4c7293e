//! Property tests of the rasterizer (docs/DESIGN.md §2): watertight shared edges, coverage against tiny-skia's
//! non-antialiased fill, identical bytes for every thread count and tile size, no panics on any f32
//! vertex, the top-left rule, and culling.

use std::path::Path;

use glam::Vec4;
use proptest::prelude::*;
use skyrast::pipeline::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, CompareFunction, CullMode, DepthState, FrontFace,
    PipelineState, PrimitiveState, Quad, RenderPass, Shader,
};
use skyrast::{with_threads, ColorTarget, DepthTarget, PipelineStatistics, RasterConfig, Scene, TextureFormat};

// ---------------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------------

/// Writes one constant colour; the vertex input is the clip position. Varyings carry x and y so the
/// interpolation code runs (and must not panic) even though the colour ignores them.
struct Flat {
    color: [f32; 4],
}

impl Shader for Flat {
    type Vertex = [f32; 4];
    type Varyings = [f32; 2];

    fn vertex(&self, v: &[f32; 4]) -> (Vec4, [f32; 2]) {
        (Vec4::from_array(*v), [v[0], v[1]])
    }

    fn fragment(&self, _quad: &Quad<[f32; 2]>) -> [Vec4; 4] {
        [Vec4::from_array(self.color); 4]
    }
}

const ADD: BlendComponent =
    BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, operation: BlendOperation::Add };

/// Additive blending (One + One), no depth: each covered pixel gains 1 per triangle covering it.
fn additive(cull_mode: CullMode, front_face: FrontFace) -> PipelineState {
    PipelineState {
        primitive: PrimitiveState { front_face, cull_mode, unclipped_depth: false },
        depth: None,
        blend: Some(BlendState { color: ADD, alpha: ADD }),
        blend_constant: [0.0; 4],
    }
}

/// A point in window pixel coordinates (x right, y down).
type P = (f32, f32);

/// Clip position (w = 1) of a window point on a `w` x `h` target: the inverse of docs/DESIGN.md §1's viewport.
fn clip_of(p: P, w: u32, h: u32) -> [f32; 4] {
    [p.0 / (w as f32 * 0.5) - 1.0, 1.0 - p.1 / (h as f32 * 0.5), 0.5, 1.0]
}

/// Draws `tris` (window coordinates) additively into a cleared rgba32float target.
fn draw_count(w: u32, h: u32, tris: &[[P; 3]], pipeline: &PipelineState, tile: u32) -> (Vec<f32>, PipelineStatistics) {
    let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    color.clear([0.0; 4]);
    let vertices: Vec<[f32; 4]> = tris.iter().flatten().map(|&p| clip_of(p, w, h)).collect();
    let indices: Vec<u32> = (0..vertices.len() as u32).collect();
    let stats = {
        let mut pass = RenderPass::try_new(&mut color, None, RasterConfig::try_new(tile).unwrap()).unwrap();
        pass.draw(pipeline, &Flat { color: [1.0; 4] }, &vertices, &indices).unwrap()
    };
    (color.texels().iter().map(|t| t[0]).collect(), stats)
}

fn count_none(w: u32, h: u32, tris: &[[P; 3]]) -> (Vec<f32>, PipelineStatistics) {
    draw_count(w, h, tris, &additive(CullMode::None, FrontFace::Ccw), 16)
}

/// Exact geometry on the 1/256 grid (the rasterizer's n.8 fixed point), independent of src/.
type Q = (i64, i64);

fn fixed(p: P) -> Q {
    let q = ((p.0 * 256.0).round() as i64, (p.1 * 256.0).round() as i64);
    assert_eq!((q.0 as f32 / 256.0, q.1 as f32 / 256.0), p, "not on the 1/256 grid");
    q
}

fn orient(a: Q, b: Q, c: Q) -> i64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

fn in_closed_triangle(t: [Q; 3], q: Q) -> bool {
    let d = [orient(t[0], t[1], q), orient(t[1], t[2], q), orient(t[2], t[0], q)];
    d.iter().all(|&d| d >= 0) || d.iter().all(|&d| d <= 0)
}

fn on_segment(a: Q, b: Q, q: Q) -> bool {
    orient(a, b, q) == 0 && q.0 >= a.0.min(b.0) && q.0 <= a.0.max(b.0) && q.1 >= a.1.min(b.1) && q.1 <= a.1.max(b.1)
}

fn centre(x: u32, y: u32) -> Q {
    (256 * x as i64 + 128, 256 * y as i64 + 128)
}

/// Checks a tiling: the triangles have disjoint interiors and their union's boundary is `outer`.
/// Every pixel is covered 0 or 1 times; a pixel centre in the union and off its boundary exactly once
/// (shared edges and vertices inside the union included); one outside the union never; the count of
/// covered pixels equals `fragments_rasterized`.
fn check_tiling(
    w: u32,
    h: u32,
    tris: &[[Q; 3]],
    outer: &[(Q, Q)],
    counts: &[f32],
    stats: &PipelineStatistics,
) -> Result<(), TestCaseError> {
    let mut ones = 0u64;
    for y in 0..h {
        for x in 0..w {
            let c = counts[(y * w + x) as usize];
            prop_assert!(c == 0.0 || c == 1.0, "pixel ({}, {}) covered {} times", x, y, c);
            ones += (c == 1.0) as u64;
            let q = centre(x, y);
            let in_union = tris.iter().any(|t| in_closed_triangle(*t, q));
            let on_boundary = outer.iter().any(|&(a, b)| on_segment(a, b, q));
            if !in_union {
                prop_assert_eq!(c, 0.0, "pixel ({}, {}) outside the union is covered", x, y);
            } else if !on_boundary {
                prop_assert_eq!(c, 1.0, "pixel ({}, {}) inside the union is not covered (a crack)", x, y);
            }
        }
    }
    prop_assert_eq!(ones, stats.fragments_rasterized);
    Ok(())
}

/// Vertex order `k` (0..6) of a triangle: three rotations of each winding. Which edge is edge 0, 1
/// or 2 of the rasterizer (and so which edge a shared edge is) depends on it.
fn reorder<T: Copy>(t: [T; 3], k: usize) -> [T; 3] {
    let r = [t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]];
    if k >= 3 {
        [r[0], r[2], r[1]]
    } else {
        r
    }
}

/// Ways to pick a shared edge [a, b] and the two other vertices [c, d] from four points.
const SPLITS: [[usize; 4]; 6] = [[0, 2, 1, 3], [1, 3, 0, 2], [0, 1, 2, 3], [2, 3, 0, 1], [0, 3, 1, 2], [1, 2, 0, 3]];

const W: u32 = 64;
const H: u32 = 48;

/// A coordinate on the 1/256 grid (often on coarser grids, so edges pass exactly through pixel
/// centres and corners), within `lo..hi` pixels.
fn grid_coord(lo: f32, hi: f32) -> impl Strategy<Value = f32> {
    let (l, h) = ((lo * 256.0) as i32, (hi * 256.0) as i32);
    prop_oneof![
        2 => (l..=h).prop_map(|k| k as f32 / 256.0),
        1 => (l / 128..=h / 128).prop_map(|k| k as f32 / 2.0),
        1 => (l / 256..=h / 256).prop_map(|k| k as f32),
    ]
}

fn grid_point() -> impl Strategy<Value = P> {
    (grid_coord(-12.0, W as f32 + 12.0), grid_coord(-12.0, H as f32 + 12.0))
}

fn float_point() -> impl Strategy<Value = P> {
    (-12.0f32..W as f32 + 12.0, -12.0f32..H as f32 + 12.0)
}

// ---------------------------------------------------------------------------------------------------
// 1. Shared edges are watertight
// ---------------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Two triangles sharing an edge a-b, their third vertices c and d strictly on opposite sides of
    /// it (a quad split along a diagonal, convex or not): no pixel twice, no crack along the shared
    /// edge, nothing outside; any vertex order, several tile sizes.
    #[test]
    fn shared_edge_covers_each_pixel_once(
        p in [grid_point(), grid_point(), grid_point(), grid_point()],
        order in (0usize..6, 0usize..6),
        tile in prop::sample::select(vec![2u32, 8, 64]),
    ) {
        let q = p.map(fixed);
        let opposite =
            |[a, b, c, d]: [usize; 4]| orient(q[a], q[b], q[c]).signum() * orient(q[a], q[b], q[d]).signum() < 0;
        // Four points in general position always have such a split (a diagonal, or a line through
        // the point inside the others' triangle); prefer the quad's diagonal p0-p2.
        let split = SPLITS.into_iter().find(|&s| opposite(s));
        prop_assume!(split.is_some());
        let [a, b, c, d] = split.unwrap();
        let tris = [reorder([p[a], p[c], p[b]], order.0), reorder([p[a], p[b], p[d]], order.1)];
        let (counts, stats) = draw_count(W, H, &tris, &additive(CullMode::None, FrontFace::Ccw), tile);
        let outer = [(q[a], q[c]), (q[c], q[b]), (q[b], q[d]), (q[d], q[a])];
        check_tiling(W, H, &[[q[a], q[c], q[b]], [q[a], q[b], q[d]]], &outer, &counts, &stats)?;
    }

    /// The same with unsnapped float vertices: whatever they snap to, the shared edge is the same edge
    /// for both triangles, so every pixel is covered at most once; and the pair draws what it
    /// covers (a test of "at most once" alone passes a rasterizer that draws nothing): every pixel
    /// centre inside either triangle by more than snapping can move an edge is covered, every one
    /// outside both by as much is not.
    #[test]
    fn shared_edge_unsnapped_never_double_covers(
        p in [float_point(), float_point(), float_point(), float_point()],
        order in (0usize..6, 0usize..6),
    ) {
        // Opposite sides with a margin of 1/64 px, so snapping cannot move c or d across the edge.
        let side = |a: P, b: P, c: P| {
            (b.0 - a.0) as f64 * (c.1 - a.1) as f64 - (b.1 - a.1) as f64 * (c.0 - a.0) as f64
        };
        let opposite = |[a, b, c, d]: [usize; 4]| {
            let len = (((p[b].0 - p[a].0) as f64).powi(2) + ((p[b].1 - p[a].1) as f64).powi(2)).sqrt();
            let (sc, sd) = (side(p[a], p[b], p[c]), side(p[a], p[b], p[d]));
            len > 0.0 && sc * sd < 0.0 && sc.abs().min(sd.abs()) / len > 1.0 / 64.0
        };
        let split = SPLITS.into_iter().find(|&s| opposite(s));
        prop_assume!(split.is_some());
        let [a, b, c, d] = split.unwrap();
        let tris = [reorder([p[a], p[c], p[b]], order.0), reorder([p[a], p[b], p[d]], order.1)];
        let (counts, stats) = count_none(W, H, &tris);
        let mut ones = 0;
        for (i, &c) in counts.iter().enumerate() {
            prop_assert!(c == 0.0 || c == 1.0, "pixel {} covered {} times", i, c);
            ones += (c == 1.0) as u64;
        }
        prop_assert_eq!(ones, stats.fragments_rasterized);
        // Distances past 1/64 px: a snap moves a vertex by at most 1/512 px.
        let margin = 1.0 / 64.0;
        let depth = |t: &[P; 3], x: f64, y: f64| {
            let area = side(t[0], t[1], t[2]);
            (0..3)
                .map(|e| {
                    let (u, v) = (t[e], t[(e + 1) % 3]);
                    let len = (((v.0 - u.0) as f64).powi(2) + ((v.1 - u.1) as f64).powi(2)).sqrt();
                    let at = ((v.0 - u.0) as f64 * (y - u.1 as f64) - (v.1 - u.1) as f64 * (x - u.0 as f64)) * area.signum();
                    if len > 0.0 { at / len } else { f64::NEG_INFINITY }
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut inside = 0;
        for (i, &c) in counts.iter().enumerate() {
            let (x, y) = ((i as u32 % W) as f64 + 0.5, (i as u32 / W) as f64 + 0.5);
            let deepest = tris.iter().map(|t| depth(t, x, y)).fold(f64::NEG_INFINITY, f64::max);
            if deepest > margin {
                prop_assert_eq!(c, 1.0, "pixel ({}, {}) inside by {} not drawn", x, y, deepest);
                inside += 1;
            } else if deepest < -margin {
                prop_assert_eq!(c, 0.0, "pixel ({}, {}) outside by {} drawn", x, y, -deepest);
            }
        }
        prop_assert!(ones >= inside);
    }

    /// A fan of triangles around a centre vertex, closing a full (star-shaped) polygon: every pixel
    /// inside it exactly once, the centre vertex and the spokes included.
    #[test]
    fn fan_around_a_vertex_covers_each_pixel_once(
        centre_pt in (grid_coord(8.0, W as f32 - 8.0), grid_coord(8.0, H as f32 - 8.0)),
        spokes in prop::collection::vec((0.1f64..0.9, 2.0f64..40.0), 3..=12),
        snap_centre in any::<bool>(),
        orders in prop::collection::vec(0usize..6, 12),
    ) {
        // Snap the centre onto a pixel centre sometimes, so the shared vertex is itself a sample.
        let c = if snap_centre { (centre_pt.0.floor() + 0.5, centre_pt.1.floor() + 0.5) } else { centre_pt };
        let n = spokes.len();
        let outer: Vec<P> = spokes
            .iter()
            .enumerate()
            .map(|(i, &(jitter, r))| {
                let a = (i as f64 + jitter) / n as f64 * std::f64::consts::TAU;
                let snap = |v: f64| (v * 256.0).round() as f32 / 256.0;
                (snap(c.0 as f64 + r * a.cos()), snap(c.1 as f64 + r * a.sin()))
            })
            .collect();
        let cq = fixed(c);
        let oq: Vec<Q> = outer.iter().map(|&p| fixed(p)).collect();
        // Every fan triangle turns the same way (angles increase by less than pi each step).
        let turns: Vec<i64> = (0..n).map(|i| orient(cq, oq[i], oq[(i + 1) % n]).signum()).collect();
        prop_assume!(turns.iter().all(|&t| t == turns[0] && t != 0));
        let tris: Vec<[P; 3]> = (0..n).map(|i| reorder([c, outer[i], outer[(i + 1) % n]], orders[i])).collect();
        let qtris: Vec<[Q; 3]> = (0..n).map(|i| [cq, oq[i], oq[(i + 1) % n]]).collect();
        let edges: Vec<(Q, Q)> = (0..n).map(|i| (oq[i], oq[(i + 1) % n])).collect();
        let (counts, stats) = count_none(W, H, &tris);
        check_tiling(W, H, &qtris, &edges, &counts, &stats)?;
    }
}

// ---------------------------------------------------------------------------------------------------
// 2. Coverage agrees with tiny-skia's non-antialiased fill away from edges
// ---------------------------------------------------------------------------------------------------

fn tiny_skia_coverage(w: u32, h: u32, t: [P; 3]) -> Vec<bool> {
    let mut pixmap = tiny_skia::Pixmap::new(w, h).unwrap();
    let mut pb = tiny_skia::PathBuilder::new();
    pb.move_to(t[0].0, t[0].1);
    pb.line_to(t[1].0, t[1].1);
    pb.line_to(t[2].0, t[2].1);
    pb.close();
    if let Some(path) = pb.finish() {
        let mut paint = tiny_skia::Paint::default();
        paint.set_color_rgba8(255, 255, 255, 255);
        paint.anti_alias = false;
        pixmap.fill_path(&path, &paint, tiny_skia::FillRule::Winding, tiny_skia::Transform::identity(), None);
    }
    pixmap.pixels().iter().map(|p| p.alpha() > 0).collect()
}

/// Distance from (x, y) to the line through a and b, in pixels.
fn line_distance(a: P, b: P, x: f64, y: f64) -> f64 {
    let (ax, ay, bx, by) = (a.0 as f64, a.1 as f64, b.0 as f64, b.1 as f64);
    let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
    ((bx - ax) * (y - ay) - (by - ay) * (x - ax)).abs() / len
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    /// Pixel by pixel, skyrast and tiny-skia agree wherever the pixel centre is more than 1/32 px from
    /// every edge line (the edge rules and tiny-skia's 1/64 px precision differ only there); the
    /// vertex order (winding, starting vertex) changes nothing in skyrast's coverage.
    #[test]
    fn coverage_matches_tiny_skia(t in [grid_point(), grid_point(), grid_point()]) {
        let q = t.map(fixed);
        prop_assume!(orient(q[0], q[1], q[2]).abs() >= 256 * 256); // at least half a pixel of area
        let reference = tiny_skia_coverage(W, H, t);
        let (counts, stats) = count_none(W, H, &[t]);
        let mut checked = 0;
        for y in 0..H {
            for x in 0..W {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let near = (0..3).any(|i| line_distance(t[i], t[(i + 1) % 3], cx, cy) <= 1.0 / 32.0);
                if near {
                    continue;
                }
                checked += 1;
                let ours = counts[(y * W + x) as usize] == 1.0;
                prop_assert_eq!(ours, reference[(y * W + x) as usize], "pixel ({}, {}) of {:?}", x, y, t);
            }
        }
        prop_assert!(checked > 0);
        // Both windings and all three starting vertices: bit-identical coverage and counts.
        for perm in [[0, 2, 1], [1, 2, 0], [2, 0, 1], [1, 0, 2], [2, 1, 0]] {
            let (c2, s2) = count_none(W, H, &[perm.map(|i| t[i])]);
            prop_assert!(c2 == counts, "coverage of {:?} depends on the vertex order {:?}", t, perm);
            prop_assert_eq!(s2.fragments_rasterized, stats.fragments_rasterized);
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// 3. Identical bytes for every thread count and tile size
// ---------------------------------------------------------------------------------------------------

const TILES: [u32; 5] = [2, 8, 16, 64, 256];

fn scene_text(width: u32, height: u32, format: &str, camera: [f32; 3], order: &str, filter: &str) -> String {
    format!(
        r#"
[output]
width = {width}
height = {height}
format = "{format}"
clear_color = [0.1, 0.2, 0.3, 1.0]

[camera]
position = [{}, {}, {}]
target = [0.0, 0.4, 0.0]
up = [0.0, 1.0, 0.0]
fov_y_degrees = 65.0
near = 0.1
far = 50.0

[sky]
procedural = "direction"
size = 32
format = "rgba16float"
filter = "{filter}"
order = "{order}"

[[object]]
mesh = "plane"
scale = [6.0, 1.0, 6.0]
color = [0.35, 0.38, 0.32, 1.0]

[[object]]
mesh = "sphere"
position = [-0.9, 0.6, 0.1]
scale = 1.2
color = [0.8, 0.15, 0.12, 1.0]

[[object]]
mesh = "cube"
position = [0.9, 0.5, -0.4]
rotation_degrees = [10.0, 35.0, 5.0]
color = [0.15, 0.3, 0.8, 1.0]

[[object]]
mesh = "sphere"
position = [0.2, 0.3, 1.0]
scale = 0.6
color = [0.9, 0.8, 0.2, 1.0]
material = "unlit"

[[object]]
mesh = "cube"
position = [-0.2, 0.9, -1.5]
scale = [2.5, 0.3, 0.4]
color = [0.5, 0.5, 0.5, 1.0]
cull = "none"
"#,
        camera[0], camera[1], camera[2]
    )
}

/// Renders `text` with 1 and 2 threads and every tile size; all must equal the first, bit for bit.
/// With `real`, the frame must also show both the sky and some object (so the comparison means
/// something).
fn check_deterministic(text: &str, real: bool) -> Result<(), TestCaseError> {
    let scene = Scene::from_toml(text, Path::new("properties.toml"), Path::new(".")).unwrap();
    let mut reference: Option<(Vec<u8>, Vec<u32>, Vec<skyrast::DrawStats>)> = None;
    for threads in [1, 2] {
        for tile in TILES {
            let frame = with_threads(threads, || scene.render(RasterConfig::try_new(tile).unwrap())).unwrap().unwrap();
            let got = (
                frame.color.to_bytes(),
                frame.depth.texels().iter().map(|d| d.to_bits()).collect::<Vec<u32>>(),
                frame.draws.clone(),
            );
            match &reference {
                None => {
                    if real {
                        prop_assert!(frame.stats_of(skyrast::DrawItem::Sky).fragments_shaded > 0);
                        prop_assert!(frame.pass_stats(skyrast::Pass::Opaque).fragments_shaded > 0);
                    }
                    reference = Some(got);
                }
                Some(r) => {
                    prop_assert!(got.0 == r.0, "colour bytes differ with {} threads, tile {}", threads, tile);
                    prop_assert!(got.1 == r.1, "depth differs with {} threads, tile {}", threads, tile);
                    prop_assert_eq!(&got.2, &r.2, "statistics differ with {} threads, tile {}", threads, tile);
                }
            }
        }
    }
    Ok(())
}

#[test]
fn bytes_identical_for_threads_and_tiles() {
    for (format, order, filter) in
        [("rgba32float", "last", "linear"), ("rgba8unorm-srgb", "first", "nearest"), ("rgba16float", "last", "linear")]
    {
        check_deterministic(&scene_text(97, 61, format, [0.3, 1.1, 3.7], order, filter), true).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The same over random odd and even sizes and camera positions.
    #[test]
    fn bytes_identical_for_random_frames(width in 1u32..=150, height in 1u32..=110,
                                         cam in (-3.0f32..3.0, 0.3f32..3.0, 2.0f32..5.0)) {
        let text = scene_text(width, height, "rgba32float", [cam.0, cam.1, cam.2], "last", "linear");
        check_deterministic(&text, false)?;
    }
}

// ---------------------------------------------------------------------------------------------------
// 4. No panic for any f32 vertex input
// ---------------------------------------------------------------------------------------------------

fn any_coord() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => proptest::num::f32::ANY,
        3 => -3.0f32..3.0,
        1 => prop::sample::select(vec![
            0.0f32, -0.0, 1.0, -1.0, 1.0e-45, -1.0e-45, f32::MIN_POSITIVE, f32::MAX, f32::MIN, 1.0e30, -1.0e30,
            f32::INFINITY, f32::NEG_INFINITY, f32::NAN,
        ]),
    ]
}

fn any_vertex() -> impl Strategy<Value = [f32; 4]> {
    [any_coord(), any_coord(), any_coord(), any_coord()]
}

fn cull_modes() -> impl Strategy<Value = CullMode> {
    prop::sample::select(vec![CullMode::None, CullMode::Front, CullMode::Back])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    /// Any f32 clip coordinates (NaN, infinities, huge, subnormal, w of any sign) with every cull
    /// mode, clipped or unclipped depth and a depth test: the draw returns (never panics) and its
    /// statistics are consistent.
    #[test]
    fn draw_never_panics_on_any_vertex(
        vertices in prop::collection::vec(any_vertex(), 3..=9),
        cull_mode in cull_modes(),
        ccw in any::<bool>(),
        unclipped_depth in any::<bool>(),
        compare in prop::sample::select(CompareFunction::ALL.to_vec()),
        write in any::<bool>(),
        blend in any::<bool>(),
        tile in prop::sample::select(vec![2u32, 16]),
    ) {
        let (w, h) = (23, 17);
        let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba16Float).unwrap();
        let mut depth = DepthTarget::try_new(w, h, 1.0).unwrap();
        let pipeline = PipelineState {
            primitive: PrimitiveState {
                front_face: if ccw { FrontFace::Ccw } else { FrontFace::Cw },
                cull_mode,
                unclipped_depth,
            },
            depth: Some(DepthState { depth_compare: compare, depth_write_enabled: write }),
            blend: if blend { Some(BlendState::ALPHA_BLENDING) } else { None },
            blend_constant: [0.0; 4],
        };
        let indices: Vec<u32> = (0..(vertices.len() / 3 * 3) as u32).collect();
        let result = {
            let config = RasterConfig::try_new(tile).unwrap();
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), config).unwrap();
            pass.draw(&pipeline, &Flat { color: [0.5, 0.25, 1.0, 0.75] }, &vertices, &indices)
        };
        let stats = result.expect("a valid draw of any vertex data succeeds");
        let tris = (indices.len() / 3) as u64;
        prop_assert_eq!(stats.primitives_in, tris);
        prop_assert_eq!(stats.vertex_shader_invocations, vertices.len() as u64);
        prop_assert!(stats.fragments_shaded <= stats.fragments_rasterized);
        prop_assert_eq!(stats.depth_passed + stats.depth_failed, stats.fragments_rasterized);
        prop_assert_eq!(stats.fragments_shaded, stats.depth_passed);
        prop_assert!(stats.primitives_clipped <= tris);
        // A clipped triangle is at most a 28-gon under rounding (clip.rs, MAX_POLY): 26 triangles.
        prop_assert!(stats.primitives_rasterized + stats.primitives_culled <= 26 * tris);
        prop_assert!(stats.fragments_rasterized <= stats.primitives_rasterized * (w * h) as u64);
        prop_assert_eq!((stats.fragments_shaded + stats.helper_invocations) % 4, 0);
    }

    /// Whatever the vertices, the depth buffer only ever holds values in [0, 1] (docs/DESIGN.md §2.2: depth is
    /// clamped to [0, 1]), and colour stays what the shader can produce.
    #[test]
    fn depth_stays_in_range_for_any_vertex(
        vertices in prop::collection::vec(any_vertex(), 3..=9),
        unclipped_depth in any::<bool>(),
        compare in prop::sample::select(vec![
            CompareFunction::Always,
            CompareFunction::NotEqual,
            CompareFunction::Less,
        ]),
    ) {
        let (w, h) = (23, 17);
        let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
        let mut depth = DepthTarget::try_new(w, h, 1.0).unwrap();
        let pipeline = PipelineState {
            primitive: PrimitiveState { front_face: FrontFace::Ccw, cull_mode: CullMode::None, unclipped_depth },
            depth: Some(DepthState { depth_compare: compare, depth_write_enabled: true }),
            blend: None,
            blend_constant: [0.0; 4],
        };
        let indices: Vec<u32> = (0..(vertices.len() / 3 * 3) as u32).collect();
        {
            let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
            pass.draw(&pipeline, &Flat { color: [0.5, 0.25, 1.0, 0.75] }, &vertices, &indices).unwrap();
        }
        for (i, d) in depth.texels().iter().enumerate() {
            prop_assert!((0.0..=1.0).contains(d), "depth texel {} is {} after {:?}", i, d, vertices);
        }
        for t in color.texels() {
            prop_assert!(t == [0.0; 4] || t == [0.5, 0.25, 1.0, 0.75]);
        }
    }
}

/// The two properties above on one input, as a fixed test: the draw returns, depth stays in [0, 1].
fn draw_extreme(vertices: &[[f32; 4]], unclipped_depth: bool) -> (PipelineStatistics, DepthTarget) {
    let (w, h) = (23, 17);
    let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    let mut depth = DepthTarget::try_new(w, h, 1.0).unwrap();
    let pipeline = PipelineState {
        primitive: PrimitiveState { front_face: FrontFace::Ccw, cull_mode: CullMode::None, unclipped_depth },
        depth: Some(DepthState { depth_compare: CompareFunction::Always, depth_write_enabled: true }),
        blend: None,
        blend_constant: [0.0; 4],
    };
    let indices: Vec<u32> = (0..vertices.len() as u32).collect();
    let stats = {
        let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
        pass.draw(&pipeline, &Flat { color: [0.5, 0.25, 1.0, 0.75] }, vertices, &indices).unwrap()
    };
    assert!(depth.texels().iter().all(|d| (0.0..=1.0).contains(d)));
    (stats, depth)
}

/// Issue 13's shrunk input (found by both properties above, about 4 runs in 100 before the fix):
/// rounding in the new vertices made the clipped polygon outgrow a nine-vertex buffer and panic.
#[test]
fn clipper_regression_polygon_outgrowing_the_exact_bound() {
    let v = [
        [-2.1477203e-7, -8.204986e33, 3.4028235e38, 1e-45],
        [0.0, 0.0, -2.5612442, 2.5986462],
        [1e-45, -5.9742225e-15, 1.0, 0.0],
    ];
    for unclipped in [false, true] {
        let (stats, _) = draw_extreme(&v, unclipped);
        assert_eq!(stats.primitives_in, 1);
        assert!(stats.primitives_rasterized + stats.primitives_culled <= 26);
    }
}

/// Regression for the case the property above rarely finds: with unclipped depth, z / w values of
/// opposite sign near f32::MAX make the depth plane's deltas overflow to infinity, and a covered
/// pixel exactly on the edge opposite that vertex (barycentric 0) computes 0 * inf = NaN.
#[test]
fn unclipped_depth_with_overflowing_plane_stays_in_range() {
    let (w, h) = (10, 10);
    let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    let mut depth = DepthTarget::try_new(w, h, 1.0).unwrap();
    let pipeline = PipelineState {
        primitive: PrimitiveState { front_face: FrontFace::Ccw, cull_mode: CullMode::None, unclipped_depth: true },
        depth: Some(DepthState { depth_compare: CompareFunction::Always, depth_write_enabled: true }),
        blend: None,
        blend_constant: [0.0; 4],
    };
    // Clockwise on screen, so setup keeps the order; the left edge V2 -> V0 (x = 1.5, opposite V1)
    // runs through the centres of column 1, rows 1..=6, which the top-left rule includes.
    let mut v = [clip_of((1.5, 1.0), w, h), clip_of((7.5, 1.0), w, h), clip_of((1.5, 7.0), w, h)];
    v[0][2] = 3.0e38;
    v[1][2] = -3.0e38;
    v[2][2] = 0.5;
    let stats = {
        let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
        pass.draw(&pipeline, &Flat { color: [1.0; 4] }, &v, &[0, 1, 2]).unwrap()
    };
    assert_eq!(stats.fragments_rasterized, 21);
    for y in 0..h {
        for x in 0..w {
            let d = depth.depth(x, y);
            assert!((0.0..=1.0).contains(&d), "depth ({x}, {y}) = {d}");
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// 5. The top-left rule, hand-computed
// ---------------------------------------------------------------------------------------------------

fn covered_set(w: u32, counts: &[f32]) -> Vec<(u32, u32)> {
    counts.iter().enumerate().filter(|(_, c)| **c != 0.0).map(|(i, _)| (i as u32 % w, i as u32 / w)).collect()
}

fn reversed(t: [P; 3]) -> [P; 3] {
    [t[0], t[2], t[1]]
}

#[test]
fn top_left_rule_horizontal_shared_edge_goes_to_the_triangle_below() {
    // The shared edge y = 4.5 runs through the centres of row 4, from x = 0 to x = 8.
    let up = [(0.0, 4.5), (8.0, 4.5), (4.0, 0.5)];
    let down = [(0.0, 4.5), (8.0, 4.5), (4.0, 8.5)];
    for (u, d) in [(up, down), (reversed(up), reversed(down))] {
        let (cu, _) = count_none(8, 9, &[u]);
        let (cd, _) = count_none(8, 9, &[d]);
        for x in 0..8 {
            assert_eq!(cu[(4 * 8 + x) as usize], 0.0, "row 4 is the upper triangle's bottom edge: pixel {x}");
            assert_eq!(cd[(4 * 8 + x) as usize], 1.0, "row 4 is the lower triangle's top edge: pixel {x}");
        }
        // Clearly inside each.
        assert_eq!(cu[(3 * 8 + 4) as usize], 1.0);
        assert_eq!(cd[(5 * 8 + 4) as usize], 1.0);
        let (both, stats) = count_none(8, 9, &[u, d]);
        assert!(both.iter().all(|&c| c <= 1.0));
        assert!((0..8).all(|x| both[(4 * 8 + x) as usize] == 1.0));
        assert_eq!(stats.fragments_rasterized, both.iter().filter(|&&c| c == 1.0).count() as u64);
    }
}

#[test]
fn top_left_rule_vertical_shared_edge_goes_to_the_triangle_on_the_right() {
    // The shared edge x = 4.5 runs through the centres of column 4, from y = 0 to y = 8.
    let left = [(4.5, 0.0), (4.5, 8.0), (0.5, 4.0)];
    let right = [(4.5, 0.0), (4.5, 8.0), (8.5, 4.0)];
    for (l, r) in [(left, right), (reversed(left), reversed(right))] {
        let (cl, _) = count_none(9, 8, &[l]);
        let (cr, _) = count_none(9, 8, &[r]);
        for y in 0..8 {
            assert_eq!(cl[(y * 9 + 4) as usize], 0.0, "column 4 is the left triangle's right edge: row {y}");
            assert_eq!(cr[(y * 9 + 4) as usize], 1.0, "column 4 is the right triangle's left edge: row {y}");
        }
        assert_eq!(cl[(4 * 9 + 3) as usize], 1.0);
        assert_eq!(cr[(4 * 9 + 5) as usize], 1.0);
    }
}

#[test]
fn axis_aligned_square_covers_exactly_sixteen_pixels() {
    // Corners (2, 3) and (6, 7) on pixel boundaries: pixels x 2..6, y 3..7, both diagonals, both windings.
    let (a, b, c, d) = ((2.0, 3.0), (6.0, 3.0), (6.0, 7.0), (2.0, 7.0));
    let expected: Vec<(u32, u32)> = (3..7).flat_map(|y| (2..6).map(move |x| (x, y))).collect();
    for tris in [[[a, b, c], [a, c, d]], [[a, b, d], [b, c, d]], [[a, c, b], [a, d, c]], [[b, a, d], [b, d, c]]] {
        for tile in [2, 4, 64] {
            let (counts, stats) = draw_count(10, 10, &tris, &additive(CullMode::None, FrontFace::Ccw), tile);
            assert_eq!(covered_set(10, &counts), expected, "{tris:?}");
            assert!(counts.iter().all(|&c| c <= 1.0));
            assert_eq!(stats.fragments_rasterized, 16);
        }
    }
}

#[test]
fn right_and_bottom_edges_through_pixel_centres_are_excluded() {
    // A vertical right edge x = 5.5 through the centres of column 5.
    let t = [(1.0, 0.0), (5.5, 0.0), (5.5, 8.0)];
    for t in [t, reversed(t)] {
        let (counts, _) = count_none(8, 8, &[t]);
        for y in 0..8 {
            assert_eq!(counts[(y * 8 + 5) as usize], 0.0, "pixel (5, {y}) is on the right edge");
        }
        assert_eq!(counts[(8 + 4) as usize], 1.0, "pixel (4, 1) is inside");
    }

    // A(2.5, 0.5), B(6.5, 4.5), C(0.5, 4.5): A-B is a right edge through centres (2,0) (3,1) (4,2)
    // (5,3) (6,4); B-C the bottom edge through row 4; C-A a left edge through (0,4) (1,2) (2,0).
    // Row 0 (y = 0.5): only A, on the right edge: none. Row 1: left x = 2.0, right x = 3.5: {2}.
    // Row 2: [1.5, 4.5): {1, 2, 3}. Row 3: [1.0, 5.5): {1, 2, 3, 4}. Row 4: the bottom edge: none.
    let t = [(2.5, 0.5), (6.5, 4.5), (0.5, 4.5)];
    let expected = vec![(2, 1), (1, 2), (2, 2), (3, 2), (1, 3), (2, 3), (3, 3), (4, 3)];
    for t in [t, reversed(t), [t[1], t[2], t[0]]] {
        let (counts, stats) = count_none(8, 8, &[t]);
        assert_eq!(covered_set(8, &counts), expected, "{t:?}");
        assert_eq!(stats.fragments_rasterized, 8);
    }
}

// ---------------------------------------------------------------------------------------------------
// 6. Culling
// ---------------------------------------------------------------------------------------------------

/// Draws `t` with each front face and cull mode; returns (fragments, culled) per combination.
fn cull_matrix(t: [P; 3]) -> Vec<((FrontFace, CullMode), (u64, u64))> {
    let mut out = Vec::new();
    for ff in [FrontFace::Ccw, FrontFace::Cw] {
        for cm in [CullMode::None, CullMode::Front, CullMode::Back] {
            let (_, s) = draw_count(16, 16, &[t], &additive(cm, ff), 8);
            out.push(((ff, cm), (s.fragments_rasterized, s.primitives_culled)));
        }
    }
    out
}

#[test]
fn culling_spot_checks() {
    // (1,1) -> (1,7) -> (7,7): down the left side, then right along the bottom: counter-clockwise as
    // seen on screen (y down).
    let ccw = [(1.0, 1.0), (1.0, 7.0), (7.0, 7.0)];
    let (_, none) = count_none(16, 16, &[ccw]);
    let n = none.fragments_rasterized;
    assert!(n > 0);
    let expect = |ff, cm, t: [P; 3]| {
        let (_, s) = draw_count(16, 16, &[t], &additive(cm, ff), 8);
        (s.fragments_rasterized, s.primitives_culled)
    };
    assert_eq!(expect(FrontFace::Ccw, CullMode::Front, ccw), (0, 1));
    assert_eq!(expect(FrontFace::Ccw, CullMode::Back, ccw), (n, 0));
    assert_eq!(expect(FrontFace::Cw, CullMode::Front, ccw), (n, 0));
    assert_eq!(expect(FrontFace::Cw, CullMode::Back, ccw), (0, 1));
    let cw = reversed(ccw);
    assert_eq!(expect(FrontFace::Ccw, CullMode::Front, cw), (n, 0));
    assert_eq!(expect(FrontFace::Ccw, CullMode::Back, cw), (0, 1));
    assert_eq!(expect(FrontFace::Cw, CullMode::Front, cw), (0, 1));
    assert_eq!(expect(FrontFace::Cw, CullMode::Back, cw), (n, 0));

    // Zero area after snapping: y = 1.001 snaps to 1 (256.256 -> 256), so all three are on y = 1.
    let flat = [(1.0, 1.0), (5.0, 1.001), (9.0, 1.0)];
    for (_, (frags, culled)) in cull_matrix(flat) {
        assert_eq!((frags, culled), (0, 1));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The facing of any triangle follows the sign of its area on screen: counter-clockwise (y down,
    /// negative cross product) is front with FrontFace::Ccw and back with Cw.
    #[test]
    fn culling_follows_the_screen_winding(t in [grid_point(), grid_point(), grid_point()]) {
        let q = t.map(fixed);
        let area = orient(q[0], q[1], q[2]);
        prop_assume!(area != 0);
        // With y down, a negative cross product (b - a) x (c - a) is counter-clockwise on screen.
        let ccw_on_screen = area < 0;
        let (_, none) = count_none(16, 16, &[t]);
        for ((ff, cm), (frags, culled)) in cull_matrix(t) {
            let front = match ff { FrontFace::Ccw => ccw_on_screen, FrontFace::Cw => !ccw_on_screen };
            let discard = match cm { CullMode::None => false, CullMode::Front => front, CullMode::Back => !front };
            if discard {
                prop_assert_eq!((frags, culled), (0, 1), "{:?} {:?} {:?}", ff, cm, t);
            } else {
                prop_assert_eq!((frags, culled), (none.fragments_rasterized, 0), "{:?} {:?} {:?}", ff, cm, t);
            }
        }
    }

    /// Zero-area triangles (collinear or repeated vertices, on the grid) draw nothing and count as
    /// culled, for every cull mode.
    #[test]
    fn zero_area_triangles_draw_nothing(
        p in grid_point(),
        d in (-64i32..=64, -64i32..=64),
        k in (-3i32..=3, -3i32..=3),
    ) {
        let at = |m: i32| (p.0 + (m * d.0) as f32 / 64.0, p.1 + (m * d.1) as f32 / 64.0);
        let t = [p, at(k.0), at(k.1)];
        prop_assert_eq!(orient(fixed(t[0]), fixed(t[1]), fixed(t[2])), 0);
        for ((ff, cm), (frags, culled)) in cull_matrix(t) {
            prop_assert_eq!((frags, culled), (0, 1), "{:?} {:?} {:?}", ff, cm, t);
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// 7. Perspective-correct varyings (docs/DESIGN.md §2.6)
// ---------------------------------------------------------------------------------------------------

/// The vertex input is a clip position and one attribute; the fragment writes the attribute to red.
struct Attribute;

impl Shader for Attribute {
    type Vertex = ([f32; 4], f32);
    type Varyings = [f32; 1];

    fn vertex(&self, v: &([f32; 4], f32)) -> (Vec4, [f32; 1]) {
        (Vec4::from_array(v.0), [v.1])
    }

    fn fragment(&self, quad: &Quad<[f32; 1]>) -> [Vec4; 4] {
        quad.varyings.map(|v| Vec4::new(v[0], 0.0, 0.0, 1.0))
    }
}

/// A triangle whose vertices have w = 1, 2 and 4: at every covered pixel the attribute is the
/// perspective-correct value `sum(b_i u_i / w_i) / sum(b_i / w_i)` (b_i the screen barycentrics),
/// computed here in f64 from the window positions, not the screen-linear `sum(b_i u_i)`.
#[test]
fn varyings_are_perspective_correct_for_unequal_w() {
    let (w, h) = (64u32, 48u32);
    // Window positions, attribute values and w; clip = ndc * w.
    let verts: [((f64, f64), f32, f32); 3] =
        [((4.0, 3.0), 0.0, 1.0), ((60.0, 10.0), 1.0, 2.0), ((20.0, 45.0), 0.5, 4.0)];
    let input: Vec<([f32; 4], f32)> = verts
        .iter()
        .map(|&((x, y), u, cw)| {
            let ndc_x = (x / (w as f64 * 0.5) - 1.0) as f32;
            let ndc_y = (1.0 - y / (h as f64 * 0.5)) as f32;
            ([ndc_x * cw, ndc_y * cw, 0.5 * cw, cw], u)
        })
        .collect();
    let mut color = ColorTarget::try_new(w, h, TextureFormat::Rgba32Float).unwrap();
    {
        let mut pass = RenderPass::try_new(&mut color, None, RasterConfig::default()).unwrap();
        let pipeline = PipelineState {
            primitive: PrimitiveState { cull_mode: CullMode::None, ..PrimitiveState::DEFAULT },
            depth: None,
            blend: None,
            blend_constant: [0.0; 4],
        };
        let stats = pass.draw(&pipeline, &Attribute, &input, &[0, 1, 2]).unwrap();
        assert!(stats.fragments_shaded > 500, "the triangle covers a good part of the target");
    }
    let area = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
    let (p0, p1, p2) = (verts[0].0, verts[1].0, verts[2].0);
    let total = area(p0, p1, p2);
    let (mut worst, mut linear_worst, mut checked) = (0.0f64, 0.0f64, 0);
    for y in 0..h {
        for x in 0..w {
            let c = (x as f64 + 0.5, y as f64 + 0.5);
            let b = [area(c, p1, p2) / total, area(p0, c, p2) / total, area(p0, p1, c) / total];
            // Away from the edges, where snapping to 1/256 px cannot change coverage.
            if b.iter().any(|&b| b < 0.02) {
                continue;
            }
            let num: f64 = (0..3).map(|i| b[i] * verts[i].1 as f64 / verts[i].2 as f64).sum();
            let den: f64 = (0..3).map(|i| b[i] / verts[i].2 as f64).sum();
            let linear: f64 = (0..3).map(|i| b[i] * verts[i].1 as f64).sum();
            let got = color.pixel(x, y)[0] as f64;
            worst = worst.max((got - num / den).abs());
            linear_worst = linear_worst.max((linear - num / den).abs());
            checked += 1;
        }
    }
    assert!(checked > 500);
    // Snapping moves vertices by at most 1/512 px: the value moves by far less than 1e-3.
    assert!(worst < 1e-3, "perspective-correct within 1e-3, worst {worst}");
    assert!(linear_worst > 0.1, "the test distinguishes screen-linear interpolation ({linear_worst})");
}
