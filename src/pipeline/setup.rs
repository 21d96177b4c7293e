//! Triangle setup (docs/DESIGN.md §2.3): divide, viewport, snap to n.8 fixed point, facing and culling from the
//! snapped area, edge functions in i64 with the top-left rule, and the plane equations of depth and
//! varyings.

use crate::math::floor;
use crate::pipeline::clip::{ClipVertex, GUARD_BAND_PX};
use crate::pipeline::shader::Varyings;
use crate::pipeline::state::{CullMode, FrontFace, PrimitiveState};

/// Sub-pixel precision: 8 fractional bits (D3D11's n.8; Vulkan `subPixelPrecisionBits = 8`).
pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;
/// Snapped coordinates beyond this magnitude cannot come out of the clipper; a triangle that has one
/// (NaNs, overflowing arithmetic) is rejected so the i64 edge functions can never overflow.
const MAX_FIXED: i64 = ((crate::pipeline::target::MAX_TARGET_DIMENSION as i64) + 2 * GUARD_BAND_PX as i64) * ONE;

/// The largest magnitude of an edge function at any lane of a quad on the target:
/// `dx * (p'.y - p.y) - dy * (p'.x - p.x)` with both deltas of snapped vertices at most
/// `2 * MAX_FIXED` and a lane at most a quad's width past the target. Lane loops convert edge
/// values with `math::i64_to_f32`, exact up to 2^51.
pub(crate) const EDGE_LIMIT: i64 =
    4 * MAX_FIXED * (MAX_FIXED + (crate::pipeline::target::MAX_TARGET_DIMENSION as i64 + 2) * ONE);
const _: () = assert!(EDGE_LIMIT <= crate::math::I64_TO_F32_LIMIT);

/// The bound on a vertex's z / w: 2^100, exact, so the depth plane's deltas stay finite.
const Z_LIMIT: f32 = (1u128 << 100) as f32;

/// One edge function `e(X, Y) = a * X + b * Y + c` at the centre of pixel (X, Y), in units of
/// 1/65536 px^2. The pixel is inside the edge when `e >= threshold` (0 on top and left edges, 1 else).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Edge {
    pub a: i64,
    pub b: i64,
    pub c: i64,
    pub threshold: i64,
}

impl Edge {
    /// The edge from `p` to `q` (fixed point), for a triangle of positive area in window space
    /// (y down), so that the interior is where e > 0.
    fn new(p: (i64, i64), q: (i64, i64)) -> Self {
        let dx = q.0 - p.0;
        let dy = q.1 - p.1;
        // e(p') = dx * (p'.y - p.y) - dy * (p'.x - p.x), with p' = (ONE * X + HALF, ONE * Y + HALF).
        let a = -dy * ONE;
        let b = dx * ONE;
        let c = dx * (HALF - p.1) - dy * (HALF - p.0);
        // D3D11 top-left rule. With this winding a top edge runs exactly horizontally left to right
        // (the triangle below it) and a left edge runs upwards.
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        Edge { a, b, c, threshold: if top_left { 0 } else { 1 } }
    }

    #[inline]
    pub fn at(&self, x: i64, y: i64) -> i64 {
        self.a * x + self.b * y + self.c
    }
}

/// A triangle ready to rasterize.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Triangle<V> {
    /// `edges[i]` is the edge opposite vertex i, so `edges[i] / area` is vertex i's barycentric.
    pub edges: [Edge; 3],
    /// Inclusive pixel bounds, already within the viewport.
    pub min_x: u32,
    pub min_y: u32,
    pub max_x: u32,
    pub max_y: u32,
    pub inv_area: f32,
    /// Whether it faces the front (the snapped area's sign against `FrontFace`): WGSL `front_facing`.
    #[cfg_attr(not(feature = "backend"), allow(dead_code))]
    pub front: bool,
    /// Screen-space depth plane: z = z0 + b1 * dz1 + b2 * dz2.
    pub z0: f32,
    pub dz1: f32,
    pub dz2: f32,
    /// 1 / w of each vertex, for perspective correction.
    pub inv_w: [f32; 3],
    /// Varyings plane: v = v0 + p1 * dv1 + p2 * dv2 with perspective-correct p1, p2.
    pub v0: V,
    pub dv1: V,
    pub dv2: V,
}

/// What setup made of a clipped triangle.
pub(crate) enum Setup<V> {
    /// Facing rejected by the cull mode, or zero snapped area.
    Culled,
    /// Non-finite or out-of-range after the divide (counted as clipped).
    Rejected,
    /// Covers no pixel centre of the viewport's bounding box (nothing to do).
    Outside,
    Triangle(Triangle<V>),
}

/// Where setup maps NDC to (wgpu `set_viewport`, docs/DESIGN.md §13.4) and which pixels it may cover
/// (the viewport, the scissor rectangle and the target, intersected).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Viewport {
    /// The viewport's origin and size in pixels.
    pub x: f32,
    pub y: f32,
    pub width: f32,
    pub height: f32,
    /// The pixels that may be covered: columns `x0..x1`, rows `y0..y1`.
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Viewport {
    /// The whole of a `width` x `height` target.
    #[must_use]
    pub fn full(width: u32, height: u32) -> Self {
        let (w, h) = (width as f32, height as f32);
        Viewport { x: 0.0, y: 0.0, width: w, height: h, x0: 0, y0: 0, x1: width, y1: height }
    }
}

pub(crate) fn setup<V: Varyings>(v: [ClipVertex<V>; 3], prim: &PrimitiveState, width: u32, height: u32) -> Setup<V> {
    setup_in(v, prim, &Viewport::full(width, height))
}

/// [`setup`] through a viewport: the whole target's is the oracle's mapping, the same operations.
pub(crate) fn setup_in<V: Varyings>(v: [ClipVertex<V>; 3], prim: &PrimitiveState, vp: &Viewport) -> Setup<V> {
    let (w, h) = (vp.width, vp.height);
    let mut fx = [0i64; 3];
    let mut fy = [0i64; 3];
    let mut z = [0f32; 3];
    let mut inv_w = [0f32; 3];
    for i in 0..3 {
        let p = v[i].pos;
        if !(p[3] > 0.0) {
            return Setup::Rejected;
        }
        // Division, not a multiply by 1/w: z / w is exactly 1.0 when z == w (the sky's depth).
        let xn = p[0] / p[3];
        let yn = p[1] / p[3];
        // Unclipped depth lets z / w be anything; bounding it keeps the depth plane's deltas finite
        // (no 0 * inf = NaN on an edge). Depth clamps to [0, 1] per fragment anyway.
        z[i] = (p[2] / p[3]).clamp(-Z_LIMIT, Z_LIMIT);
        inv_w[i] = 1.0 / p[3];
        // Viewport, docs/DESIGN.md §1: x_w = (x_ndc + 1) / 2 * width, y_w = (1 - y_ndc) / 2 * height.
        let mut xw = (xn + 1.0) * 0.5 * w;
        let mut yw = (1.0 - yn) * 0.5 * h;
        // The origin is added only where there is one, so the whole target's mapping is the
        // oracle's to the bit (adding 0.0 would turn -0.0 into 0.0).
        if vp.x != 0.0 {
            xw += vp.x;
        }
        if vp.y != 0.0 {
            yw += vp.y;
        }
        // Snap to n.8, round to nearest.
        let sx = floor(xw * ONE as f32 + 0.5);
        let sy = floor(yw * ONE as f32 + 0.5);
        let in_range = sx.abs() <= MAX_FIXED as f32 && sy.abs() <= MAX_FIXED as f32;
        if !(in_range && z[i].is_finite() && inv_w[i].is_finite()) {
            return Setup::Rejected;
        }
        fx[i] = sx as i64;
        fy[i] = sy as i64;
    }

    // Twice the signed area in window space (y down): negative means counter-clockwise on screen.
    let area = (fx[1] - fx[0]) * (fy[2] - fy[0]) - (fx[2] - fx[0]) * (fy[1] - fy[0]);
    if area == 0 {
        return Setup::Culled;
    }
    let ccw = area < 0;
    let front = match prim.front_face {
        FrontFace::Ccw => ccw,
        FrontFace::Cw => !ccw,
    };
    let culled = match prim.cull_mode {
        CullMode::None => false,
        CullMode::Front => front,
        CullMode::Back => !front,
    };
    if culled {
        return Setup::Culled;
    }
    // Rasterize with positive area: swap vertices 1 and 2 of counter-clockwise triangles.
    let order = if ccw { [0, 2, 1] } else { [0, 1, 2] };
    let p = order.map(|i| (fx[i], fy[i]));
    let area = area.abs();

    let min_fx = p[0].0.min(p[1].0).min(p[2].0);
    let max_fx = p[0].0.max(p[1].0).max(p[2].0);
    let min_fy = p[0].1.min(p[1].1).min(p[2].1);
    let max_fy = p[0].1.max(p[1].1).max(p[2].1);
    // Pixel X's centre is ONE * X + HALF: the covered range is ceil((min - HALF) / ONE) ..= floor(...).
    let lo = |m: i64| (m - HALF + ONE - 1).div_euclid(ONE);
    let hi = |m: i64| (m - HALF).div_euclid(ONE);
    let min_x = lo(min_fx).max(vp.x0 as i64);
    let min_y = lo(min_fy).max(vp.y0 as i64);
    let max_x = hi(max_fx).min(vp.x1 as i64 - 1);
    let max_y = hi(max_fy).min(vp.y1 as i64 - 1);
    if min_x > max_x || min_y > max_y {
        return Setup::Outside;
    }

    let zs = order.map(|i| z[i]);
    let (dz1, dz2) = (zs[1] - zs[0], zs[2] - zs[0]);
    let vs = order.map(|i| v[i].var);
    Setup::Triangle(Triangle {
        edges: [Edge::new(p[1], p[2]), Edge::new(p[2], p[0]), Edge::new(p[0], p[1])],
        min_x: min_x as u32,
        min_y: min_y as u32,
        max_x: max_x as u32,
        max_y: max_y as u32,
        inv_area: 1.0 / area as f32,
        front,
        z0: zs[0],
        dz1,
        dz2,
        inv_w: order.map(|i| inv_w[i]),
        v0: vs[0],
        dv1: V::sub(&vs[1], &vs[0]),
        dv2: V::sub(&vs[2], &vs[0]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::state::CullMode;

    /// The pixel bounds are exactly the pixel centres the triangle's snapped box contains: a box
    /// edge on a centre includes that pixel, one just past it does not (these bounds decide which
    /// pixels are tested at all, so they must be tight, not merely conservative).
    #[test]
    fn pixel_bounds_are_the_centres_inside_the_snapped_box() {
        let (w, h) = (16u32, 16u32);
        let bounds = |p: [(f32, f32); 3]| {
            let v = p.map(|(x, y)| ClipVertex {
                pos: [x / (w as f32 * 0.5) - 1.0, 1.0 - y / (h as f32 * 0.5), 0.5, 1.0],
                var: [0.0f32; 0],
            });
            let prim = PrimitiveState { cull_mode: CullMode::None, ..PrimitiveState::DEFAULT };
            match setup(v, &prim, w, h) {
                Setup::Triangle(t) => (t.min_x, t.min_y, t.max_x, t.max_y),
                _ => panic!("a visible triangle"),
            }
        };
        assert_eq!(bounds([(2.5, 2.5), (5.5, 2.5), (2.5, 5.5)]), (2, 2, 5, 5), "box edges on centres");
        assert_eq!(bounds([(2.6, 2.6), (5.4, 2.6), (2.6, 5.4)]), (3, 3, 4, 4), "just inside them");
        assert_eq!(bounds([(-4.0, -4.0), (40.0, -4.0), (-4.0, 40.0)]), (0, 0, 15, 15), "clamped to the viewport");
    }

    /// Setup's fixed-point range is sized for what the clipper can hand it: the largest target plus
    /// the guard band on both sides. A vertex inside that range sets up (here 40,000 px right of a
    /// 64-pixel target's origin, which only the largest targets reach), one past it is rejected so
    /// the i64 edge functions cannot overflow.
    #[test]
    fn the_fixed_point_range_is_the_largest_target_plus_the_guard_band() {
        let (w, h) = (64u32, 64u32);
        let at = |x_w: f32| {
            let x_ndc = x_w / (w as f32 * 0.5) - 1.0;
            let v = [[x_ndc, 0.5, 0.5, 1.0], [-0.5, -0.5, 0.5, 1.0], [0.5, 0.9, 0.5, 1.0]];
            let prim = PrimitiveState { cull_mode: CullMode::None, ..PrimitiveState::DEFAULT };
            setup(v.map(|pos| ClipVertex { pos, var: [0.0f32; 0] }), &prim, w, h)
        };
        let limit = (crate::pipeline::target::MAX_TARGET_DIMENSION as f32 + 2.0 * GUARD_BAND_PX) as i64;
        assert!(matches!(at(40_000.0), Setup::Triangle(_)), "inside the range");
        assert!(matches!(at(limit as f32 - 1.0), Setup::Triangle(_)), "just inside");
        assert!(matches!(at(limit as f32 + 2.0), Setup::Rejected), "just outside");
        assert!(matches!(at(60_000.0), Setup::Rejected));
    }
}
