//! A draw's geometry as every conformant implementation may rasterize it (docs/DESIGN.md §11.6):
//! the triangles in f64 from the vertex stage's f32 matrices, clipped to the same planes as the
//! oracle, and per pixel centre a coverage class: inside by more than the snapping error, outside by
//! more, or either (Vulkan "Vertex Post-Processing: Controlling the Viewport" keeps
//! `subPixelPrecisionBits` fraction bits of framebuffer coordinates, so each vertex may move by
//! up to `2^-bits` pixel per axis before coverage is decided). Attributes are interpolated
//! perspective-correctly (Vulkan "Basic Polygon Rasterization"), with the error the vertices'
//! movement gives them.

use glam::{DVec2, DVec4};

use super::interval::I;
use crate::pipeline::clip::GUARD_BAND_PX;
use crate::pipeline::state::{CullMode, FrontFace, PrimitiveState};

/// Varyings of objects: world position (3), world normal (3), uv (2).
pub(crate) const NV: usize = 8;

/// A clip-space vertex with its varyings.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vert {
    pub clip: DVec4,
    pub var: [f64; NV],
}

/// How a pixel centre stands to a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cover {
    /// Inside whatever the snapping does.
    In,
    /// Inside or outside, depending on the snapping.
    Maybe,
}

/// A triangle in window coordinates (unsnapped, f64).
#[derive(Clone, Debug)]
pub(crate) struct Tri {
    pub p: [DVec2; 3],
    /// Depth z / w per vertex.
    pub z: [f64; 3],
    pub inv_w: [f64; 3],
    pub var: [[f64; NV]; 3],
    /// The hull of the source triangle's varyings (before clipping): every covered fragment's
    /// attribute is a convex combination of them, wherever the snapping puts the vertices.
    pub hull: [I; NV],
    pub z_hull: I,
    /// Per-axis movement of a vertex in pixels: the snapping and the vertex stage's f32 arithmetic.
    pub delta: f64,
    /// The facing may come out either way (an edge-on triangle): every pixel is `Maybe`.
    pub optional: bool,
}

/// One pixel's interpolation of a triangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample {
    /// Perspective-correct varyings at the centre (exact).
    pub var: [f64; NV],
    /// Screen-linear depth at the centre.
    pub z: f64,
    /// The sum of the barycentrics' magnitudes (1 inside, more outside).
    pub spread: f64,
}

impl Tri {
    /// Screen-space barycentrics of `q`.
    pub fn bary(&self, q: DVec2) -> [f64; 3] {
        let [a, b, c] = self.p;
        let e = |p: DVec2, r: DVec2, q: DVec2| (r.x - p.x) * (q.y - p.y) - (r.y - p.y) * (q.x - p.x);
        let s = e(a, b, c);
        [e(b, c, q) / s, e(c, a, q) / s, e(a, b, q) / s]
    }

    /// The exact interpolation at window position `q` (helper lanes extrapolate the same planes).
    pub fn sample(&self, q: DVec2) -> Sample {
        let b = self.bary(q);
        let pw = [b[0] * self.inv_w[0], b[1] * self.inv_w[1], b[2] * self.inv_w[2]];
        let sum = pw[0] + pw[1] + pw[2];
        let var =
            std::array::from_fn(|k| (pw[0] * self.var[0][k] + pw[1] * self.var[1][k] + pw[2] * self.var[2][k]) / sum);
        let z = b[0] * self.z[0] + b[1] * self.z[1] + b[2] * self.z[2];
        Sample { var, z, spread: b[0].abs() + b[1].abs() + b[2].abs() }
    }

    /// The interpolations at the 3 x 3 pixel centres around pixel (x, y), index
    /// `(dy + 1) * 3 + dx + 1`: what a fragment's derivatives and snapping error are made of.
    pub fn neighbourhood(&self, x: u32, y: u32) -> [Sample; 9] {
        std::array::from_fn(|k| self.sample(centre(x, y, k as i32 % 3 - 1, k as i32 / 3 - 1)))
    }

    /// Its edges as [`Edges::cover`] tests them, or `None` where one has no length (then no
    /// centre is covered).
    fn edges(&self) -> Option<Edges> {
        let mut e =
            Edges { from: [DVec2::ZERO; 3], d: [DVec2::ZERO; 3], len: [0.0; 3], orientation: self.orientation() };
        for k in 0..3 {
            let (a, b) = (self.p[(k + 1) % 3], self.p[(k + 2) % 3]);
            e.from[k] = a;
            e.d[k] = b - a;
            e.len[k] = e.d[k].length();
            if e.len[k] == 0.0 {
                return None;
            }
        }
        Some(e)
    }

    fn orientation(&self) -> f64 {
        let [a, b, c] = self.p;
        let s = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        s.signum()
    }

    /// Exactly inside (no snapping).
    fn inside(&self, q: DVec2) -> bool {
        self.bary(q).iter().all(|&b| b >= 0.0)
    }
}

/// A triangle's edges, each from its start: the per-triangle part of the coverage test, made once
/// rather than at every pixel of its bounding box.
struct Edges {
    from: [DVec2; 3],
    d: [DVec2; 3],
    len: [f64; 3],
    /// The sign of the triangle's area.
    orientation: f64,
}

impl Edges {
    /// The coverage of pixel centre `q` with edges moving by up to `eps` (scaled by how far
    /// past an edge's ends the centre projects: the line turns about the nearer end); `optional`
    /// triangles (either facing) cover nothing for sure.
    fn cover(&self, q: DVec2, eps: f64, optional: bool) -> Option<Cover> {
        let mut all_in = !optional;
        for k in 0..3 {
            let (a, d, len) = (self.from[k], self.d[k], self.len[k]);
            // Signed distance, positive inside (the triangle is stored with positive area).
            let dist = (d.x * (q.y - a.y) - d.y * (q.x - a.x)) / len * self.orientation;
            let t = (q - a).dot(d) / (len * len);
            let e = eps * t.abs().max((1.0 - t).abs()).max(1.0);
            if dist < -e {
                return None;
            }
            if dist <= e {
                all_in = false;
            }
        }
        Some(if all_in { Cover::In } else { Cover::Maybe })
    }
}

/// The centre of the pixel `(dx, dy)` from pixel (x, y).
fn centre(x: u32, y: u32, dx: i32, dy: i32) -> DVec2 {
    DVec2::new(f64::from(x) + 0.5 + f64::from(dx), f64::from(y) + 0.5 + f64::from(dy))
}

/// The last fragment's neighbourhood, for the next pixel of its row on the same triangle: two of
/// its three columns are the next one's (the same values, `sample` being a function of the
/// triangle and the point), so a row's fragments interpolate three points each instead of nine.
/// One per draw and band: the key is the triangle's index in its draw.
#[derive(Default)]
pub(crate) struct Neighbourhoods {
    last: Option<(usize, u32, u32)>,
    grid: Option<[Sample; 9]>,
}

impl Neighbourhoods {
    /// Triangle `ti`'s (`t`) neighbourhood of pixel (x, y), as [`Tri::neighbourhood`] gives it.
    pub fn of(&mut self, ti: usize, t: &Tri, x: u32, y: u32) -> &[Sample; 9] {
        let next_in_row = self.last == Some((ti, x.wrapping_sub(1), y));
        self.last = Some((ti, x, y));
        let grid = match (&mut self.grid, next_in_row) {
            (Some(grid), true) => {
                for row in 0..3 {
                    grid[row * 3] = grid[row * 3 + 1];
                    grid[row * 3 + 1] = grid[row * 3 + 2];
                    grid[row * 3 + 2] = t.sample(centre(x, y, 1, row as i32 - 1));
                }
                grid
            }
            (grid, _) => grid.insert(t.neighbourhood(x, y)),
        };
        grid
    }
}

/// A draw's triangles after clipping, culling and facing, with the pixels near its silhouette.
pub(crate) struct Geometry {
    pub tris: Vec<Tri>,
    /// Per pixel: within the coverage error of a silhouette edge (an edge not shared by two kept
    /// triangles on opposite sides), so the draw may leave it uncovered even where its triangles'
    /// union covers it exactly.
    near_silhouette: Vec<bool>,
    width: u32,
    height: u32,
    pub eps: f64,
}

/// The magnitude the vertex stage's f32 arithmetic rounds a window position by, in NDC units: the
/// clip position's `|x| + |y| + |w|` over `w` (`iw` = 1 / w); `setup` turns a few ULPs of it into
/// the snapping's reach.
fn position_terms(clip: DVec4, iw: f64) -> f64 {
    (clip.x.abs() + clip.y.abs() + clip.w.abs()) * iw
}

/// The clip planes of the oracle (`pipeline/clip.rs`): the guard band in x and y, near and far
/// unless depth is unclipped. Each new vertex is `inside + t (outside - inside)` with `t` from the
/// inside vertex, so triangles sharing an edge get the same new vertex (and the same silhouette).
fn clip(poly: Vec<Vert>, width: u32, height: u32, clip_depth: bool) -> Vec<Vert> {
    let gx = 1.0 + 2.0 * f64::from(GUARD_BAND_PX) / f64::from(width);
    let gy = 1.0 + 2.0 * f64::from(GUARD_BAND_PX) / f64::from(height);
    let dist = |i: usize, p: &DVec4| match i {
        0 => gx * p.w - p.x,
        1 => gx * p.w + p.x,
        2 => gy * p.w - p.y,
        3 => gy * p.w + p.y,
        4 => p.z,
        _ => p.w - p.z,
    };
    let planes = if clip_depth { 6 } else { 4 };
    let mut poly = poly;
    for plane in 0..planes {
        if poly.is_empty() {
            break;
        }
        let mut out = Vec::with_capacity(poly.len() + 2);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (da, db) = (dist(plane, &a.clip), dist(plane, &b.clip));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let (inn, outv, di, dout) = if da >= 0.0 { (a, b, da, db) } else { (b, a, db, da) };
                let t = di / (di - dout);
                let lerp = |x: f64, y: f64| x + t * (y - x);
                out.push(Vert {
                    clip: DVec4::new(
                        lerp(inn.clip.x, outv.clip.x),
                        lerp(inn.clip.y, outv.clip.y),
                        lerp(inn.clip.z, outv.clip.z),
                        lerp(inn.clip.w, outv.clip.w),
                    ),
                    var: std::array::from_fn(|k| lerp(inn.var[k], outv.var[k])),
                });
            }
        }
        poly = out;
    }
    poly
}

/// Sets up a draw: `verts` (clip space), `indices`, the primitive state as the view needs it, on a
/// `width` x `height` target with `sub_pixel` = `2^-subPixelPrecisionBits`.
/// How far a vertex may move per axis, in pixels: the snapping (`sub_pixel`) and 8 ULPs of the
/// vertex stage's f32 arithmetic on positions of magnitude `mag` (over w), scaled to the larger
/// side of the viewport (`extent` pixels).
fn snapping(sub_pixel: f64, mag: f64, extent: f64) -> f64 {
    sub_pixel + 8.0 * super::interval::ULP * mag * extent
}

/// How much twice the area of triangle `p` may change when each vertex moves by `delta` per axis:
/// at most sqrt(2) delta times each opposite edge, plus the second-order term 4 delta^2.
fn area_error(p: [DVec2; 3], delta: f64) -> f64 {
    let perimeter = (p[1] - p[0]).length() + (p[2] - p[1]).length() + (p[0] - p[2]).length();
    std::f64::consts::SQRT_2 * delta * perimeter + 4.0 * delta * delta
}

/// How far an edge may pass a pixel centre when its vertices move by `max_delta` per axis: the
/// diagonal, sqrt(2) max_delta, with 1% to spare for the rounding of the distances it is compared
/// with.
fn coverage_error(max_delta: f64) -> f64 {
    std::f64::consts::SQRT_2 * max_delta * 1.01
}

pub(crate) fn setup(
    verts: &[Vert],
    indices: &[u32],
    prim: &PrimitiveState,
    width: u32,
    height: u32,
    sub_pixel: f64,
) -> Geometry {
    let (w, h) = (f64::from(width), f64::from(height));
    let mut tris = Vec::new();
    for t in indices.chunks_exact(3) {
        let src = [verts[t[0] as usize], verts[t[1] as usize], verts[t[2] as usize]];
        let mut hull = [I::EMPTY; NV];
        for v in &src {
            for (h, &x) in hull.iter_mut().zip(&v.var) {
                *h = h.hull(I::point(x));
            }
        }
        let poly = clip(src.to_vec(), width, height, !prim.unclipped_depth);
        if poly.len() < 3 {
            continue;
        }
        let win: Vec<(DVec2, f64, f64, f64)> = poly
            .iter()
            .map(|v| {
                let iw = 1.0 / v.clip.w;
                let (xn, yn) = (v.clip.x * iw, v.clip.y * iw);
                let z = v.clip.z * iw;
                (DVec2::new((xn + 1.0) * 0.5 * w, (1.0 - yn) * 0.5 * h), z, iw, position_terms(v.clip, iw))
            })
            .collect();
        if win.iter().any(|(p, z, iw, _)| !(p.is_finite() && z.is_finite() && iw.is_finite())) {
            continue;
        }
        let z_hull = win.iter().fold(I::EMPTY, |a, v| a.hull(I::point(v.1)));
        for k in 1..poly.len() - 1 {
            let idx = [0, k, k + 1];
            let p = idx.map(|i| win[i].0);
            let mag = idx.iter().map(|&i| win[i].3).fold(0.0, f64::max);
            let delta = snapping(sub_pixel, mag, w.max(h));
            // Twice the area, y down: negative is counter-clockwise on screen.
            let area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
            let area_err = area_error(p, delta);
            let front = match prim.front_face {
                FrontFace::Ccw => area < 0.0,
                FrontFace::Cw => area > 0.0,
            };
            let culled = match prim.cull_mode {
                CullMode::None => false,
                CullMode::Front => front,
                CullMode::Back => !front,
            };
            let optional = area.abs() <= area_err;
            if culled && !optional {
                continue;
            }
            tris.push(Tri {
                p,
                z: idx.map(|i| win[i].1),
                inv_w: idx.map(|i| win[i].2),
                var: idx.map(|i| poly[i].var),
                hull,
                z_hull,
                delta,
                optional,
            });
        }
    }
    let max_delta = tris.iter().map(|t| t.delta).fold(sub_pixel, f64::max);
    let eps = coverage_error(max_delta);
    let near_silhouette = silhouette(&tris, width, height, eps);
    Geometry { tris, near_silhouette, width, height, eps }
}

/// Marks the pixels within `eps` of a silhouette edge: an edge of one kept triangle only, or of two
/// on the same side of it (overlapping), or of more.
fn silhouette(tris: &[Tri], width: u32, height: u32, eps: f64) -> Vec<bool> {
    use std::collections::HashMap;
    let key = |a: DVec2, b: DVec2| {
        let (ka, kb) = ((a.x.to_bits(), a.y.to_bits()), (b.x.to_bits(), b.y.to_bits()));
        if ka <= kb {
            (ka, kb)
        } else {
            (kb, ka)
        }
    };
    // Per edge: the triangles' third vertices' sides (+1 or -1), for the kept ones.
    let mut edges: HashMap<_, (DVec2, DVec2, Vec<f64>)> = HashMap::new();
    for t in tris.iter().filter(|t| !t.optional) {
        for k in 0..3 {
            let (a, b, c) = (t.p[k], t.p[(k + 1) % 3], t.p[(k + 2) % 3]);
            let side = ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)).signum();
            // Sides are taken on the key's own direction, so both triangles see the same line.
            let flip = if key(a, b).0 == (a.x.to_bits(), a.y.to_bits()) { 1.0 } else { -1.0 };
            edges.entry(key(a, b)).or_insert_with(|| (a, b, Vec::new())).2.push(side * flip);
        }
    }
    let mut near = vec![false; width as usize * height as usize];
    let mut keys: Vec<_> = edges.into_iter().collect();
    // A fixed order, so nothing depends on the map's iteration (the marks are a set anyway).
    keys.sort_by_key(|(k, _)| *k);
    for (_, (a, b, sides)) in keys {
        let interior = sides.len() == 2 && sides[0] != sides[1];
        if interior {
            continue;
        }
        let (x0, x1) = ((a.x.min(b.x) - eps - 1.0).floor(), (a.x.max(b.x) + eps + 1.0).ceil());
        let (y0, y1) = ((a.y.min(b.y) - eps - 1.0).floor(), (a.y.max(b.y) + eps + 1.0).ceil());
        let (x0, x1) = (x0.max(0.0) as i64, x1.min(f64::from(width) - 1.0) as i64);
        let (y0, y1) = (y0.max(0.0) as i64, y1.min(f64::from(height) - 1.0) as i64);
        let d = b - a;
        let len2 = d.length_squared();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 { ((q - a).dot(d) / len2).clamp(0.0, 1.0) } else { 0.0 };
                if (a + d * t - q).length() <= 2.0 * eps {
                    near[y as usize * width as usize + x as usize] = true;
                }
            }
        }
    }
    near
}

impl Geometry {
    /// Calls `f(x, y, cover, triangle index)` for every pixel centre in `rows` a triangle may cover,
    /// triangle by triangle in submission order (so each pixel sees its fragments in that order,
    /// whatever the rows).
    pub fn each_fragment(&self, rows: std::ops::Range<u32>, mut f: impl FnMut(u32, u32, Cover, usize)) {
        if rows.is_empty() {
            return;
        }
        let eps = self.eps;
        for (ti, t) in self.tris.iter().enumerate() {
            let lo = |v: f64| (v - eps - 1.0).floor().max(0.0);
            let (x0, y0) = (
                lo(t.p.iter().map(|p| p.x).fold(f64::INFINITY, f64::min)),
                lo(t.p.iter().map(|p| p.y).fold(f64::INFINITY, f64::min)),
            );
            let x1 = (t.p.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max) + eps + 1.0)
                .min(f64::from(self.width) - 1.0);
            let y1 = (t.p.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max) + eps + 1.0)
                .min(f64::from(self.height) - 1.0);
            if x1 < x0 || y1 < y0 {
                continue;
            }
            let Some(edges) = t.edges() else { continue };
            for y in (y0 as u32).max(rows.start)..=(y1 as u32).min(rows.end.saturating_sub(1)) {
                for x in x0 as u32..=x1 as u32 {
                    let q = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    if let Some(c) = edges.cover(q, eps, t.optional) {
                        f(x, y, c, ti);
                    }
                }
            }
        }
    }

    /// Whether a silhouette edge passes within the coverage error of pixel (x, y): where it does
    /// not, a centre that some kept triangle holds exactly is covered by the draw for sure (the
    /// edges near it are shared, and a shared edge's samples go to exactly one of its triangles,
    /// Vulkan "Basic Polygon Rasterization").
    pub fn near_silhouette(&self, x: u32, y: u32) -> bool {
        self.near_silhouette[(y * self.width + x) as usize]
    }

    /// Exactly inside triangle `ti` (no snapping), and the triangle surely drawn.
    pub fn inside(&self, ti: usize, x: u32, y: u32) -> bool {
        let t = &self.tris[ti];
        !t.optional && t.inside(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5))
    }
}

#[cfg(test)]
#[path = "geometry_tests.rs"]
mod tests;
