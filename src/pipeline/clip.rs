//! Homogeneous clipping, before the perspective divide (docs/DESIGN.md §2.2).
//!
//! Near (z >= 0) and far (z <= w) always, unless the pipeline asks for unclipped depth; x and y only
//! against a guard band [`GUARD_BAND_PX`] pixels beyond each viewport edge, wide enough that almost
//! nothing is ever clipped there yet snapped coordinates stay small. Each new vertex is
//! `inside + t * (outside - inside)` for every attribute with one `t`, computed from the inside vertex:
//! two triangles that share an edge compute bit-identical new vertices on it (watertightness), and a
//! vertex with z = w keeps z = w exactly.

use crate::pipeline::shader::Varyings;

/// How far beyond each viewport edge the guard band reaches, in pixels.
pub const GUARD_BAND_PX: f32 = 16384.0;

/// A vertex after the vertex stage.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClipVertex<V> {
    pub pos: [f32; 4],
    pub var: V,
}

/// The clip planes of one pass: guard-band half-extents in NDC and whether depth is clipped.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClipVolume {
    gx: f32,
    gy: f32,
    clip_depth: bool,
}

/// Largest polygon the loop below can build, whatever the rounding (docs/DESIGN.md §2.2).
///
/// In exact arithmetic a convex polygon gains at most one vertex per plane (3 + 6 = 9). In f32 a new
/// vertex can land on the wrong side of a later plane, the polygon stops being convex, and that count
/// no longer holds. What holds for any sign pattern: one pass over an n-gon keeps its I inside vertices
/// and adds one per sign change; the changes come in pairs around each run of inside vertices, and
/// there are at most min(I, n - I) runs, so the output has at most I + 2 min(I, n - I) <= 3n/2
/// vertices. Over six planes: 3, 4, 6, 9, 13, 19, 28.
pub(crate) const MAX_POLY: usize = max_poly(6);

/// The bound above after `planes` passes, starting from a triangle.
const fn max_poly(planes: usize) -> usize {
    let mut n = 3;
    let mut i = 0;
    while i < planes {
        n = n * 3 / 2;
        i += 1;
    }
    n
}

impl ClipVolume {
    pub fn new(width: u32, height: u32, clip_depth: bool) -> Self {
        // x_w = (x_ndc + 1) / 2 * width, so `GUARD_BAND_PX` beyond the edge is 1 + 2 * G / width in NDC.
        Self { gx: 1.0 + 2.0 * GUARD_BAND_PX / width as f32, gy: 1.0 + 2.0 * GUARD_BAND_PX / height as f32, clip_depth }
    }

    /// Signed distance of `p` to plane `i` (inside when >= 0). Planes 0..4 are the guard band, 4 near,
    /// 5 far.
    #[inline]
    fn distance(&self, i: usize, p: &[f32; 4]) -> f32 {
        match i {
            0 => self.gx * p[3] - p[0],
            1 => self.gx * p[3] + p[0],
            2 => self.gy * p[3] - p[1],
            3 => self.gy * p[3] + p[1],
            4 => p[2],
            _ => p[3] - p[2],
        }
    }

    fn plane_count(&self) -> usize {
        if self.clip_depth {
            6
        } else {
            4
        }
    }

    /// Clips a triangle, calling `emit` for each triangle of the result (a fan over the clipped
    /// polygon, in order). Returns true when the triangle crossed a plane or was rejected: what
    /// [`PipelineStatistics::primitives_clipped`](crate::PipelineStatistics) counts.
    pub fn clip<V: Varyings>(&self, tri: [ClipVertex<V>; 3], mut emit: impl FnMut([ClipVertex<V>; 3])) -> bool {
        if !tri.iter().all(|v| v.pos.iter().all(|c| c.is_finite())) {
            return true;
        }
        let planes = self.plane_count();
        let mut outside_any = false;
        for i in 0..planes {
            let d = tri.map(|v| self.distance(i, &v.pos));
            if d.iter().all(|&d| d < 0.0) {
                return true;
            }
            outside_any |= d.iter().any(|&d| d < 0.0);
        }
        if !outside_any {
            emit(tri);
            return false;
        }

        let mut poly = [tri[0]; MAX_POLY];
        poly[1] = tri[1];
        poly[2] = tri[2];
        let mut n = 3;
        let mut next = [tri[0]; MAX_POLY];
        for i in 0..planes {
            let mut m = 0;
            for k in 0..n {
                let cur = poly[k];
                let nxt = poly[(k + 1) % n];
                let dc = self.distance(i, &cur.pos);
                let dn = self.distance(i, &nxt.pos);
                if dc >= 0.0 {
                    next[m] = cur;
                    m += 1;
                }
                if (dc >= 0.0) != (dn >= 0.0) {
                    let (inside, outside, di, dout) = if dc >= 0.0 { (cur, nxt, dc, dn) } else { (nxt, cur, dn, dc) };
                    let t = di / (di - dout);
                    next[m] = ClipVertex {
                        pos: std::array::from_fn(|c| inside.pos[c] + t * (outside.pos[c] - inside.pos[c])),
                        var: V::lerp(&inside.var, &outside.var, t),
                    };
                    m += 1;
                }
            }
            n = m;
            if n < 3 {
                return true;
            }
            poly[..n].copy_from_slice(&next[..n]);
        }
        for k in 1..n - 1 {
            emit([poly[0], poly[k], poly[k + 1]]);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(p: [[f32; 4]; 3]) -> [ClipVertex<[f32; 0]>; 3] {
        p.map(|pos| ClipVertex { pos, var: [] })
    }

    /// Runs the clipper and returns the triangles of the fan it emitted.
    fn fan(volume: &ClipVolume, p: [[f32; 4]; 3]) -> Vec<[[f32; 4]; 3]> {
        let mut out = Vec::new();
        volume.clip(tri(p), |t| out.push(t.map(|v| v.pos)));
        out
    }

    #[test]
    fn the_bound_holds_for_every_plane_count() {
        assert_eq!([0, 1, 2, 3, 4, 5, 6].map(max_poly), [3, 4, 6, 9, 13, 19, 28]);
        assert_eq!(MAX_POLY, 28);
    }

    /// The shrunk input from the flaky property tests (issue 13): rounding in the near and far planes'
    /// new vertices makes the polygon non-convex, and it ends with more than the nine vertices exact
    /// arithmetic allows. It used to index past a nine-vertex buffer.
    #[test]
    fn rounding_can_exceed_the_exact_arithmetic_bound_without_panicking() {
        let p = [
            [-2.1477203e-7, -8.204986e33, 3.4028235e38, 1e-45],
            [0.0, 0.0, -2.5612442, 2.5986462],
            [1e-45, -5.9742225e-15, 1.0, 0.0],
        ];
        let volume = ClipVolume::new(23, 17, true);
        let triangles = fan(&volume, p);
        // A fan of more than 7 triangles is a polygon of more than 9 vertices: the old bound was broken.
        assert!(triangles.len() > MAX_POLY_EXACT - 2, "{} triangles", triangles.len());
        assert!(triangles.len() <= MAX_POLY - 2);
    }

    /// A small deterministic generator for the tests below.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self, lo: f32, hi: f32) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 40) as f32 / (1u64 << 24) as f32)
        }
    }

    /// Watertightness at the near plane: two triangles sharing an edge that crosses it, traversed in
    /// opposite directions as adjacent triangles do, get the same new vertex on it to the bit.
    #[test]
    fn triangles_sharing_an_edge_across_the_near_plane_get_the_same_new_vertex() {
        let volume = ClipVolume::new(64, 64, true);
        let mut rng = Lcg(7);
        for _ in 0..2000 {
            let w = |rng: &mut Lcg| rng.next(0.5, 4.0);
            let (wp, wq) = (w(&mut rng), w(&mut rng));
            // P in front of the near plane, Q behind it; R1 and R2 in front, one on each side of PQ.
            let p = [rng.next(-0.5, 0.5) * wp, rng.next(-0.5, 0.5) * wp, rng.next(0.1, 0.9) * wp, wp];
            let q = [rng.next(-0.5, 0.5) * wq, rng.next(-0.5, 0.5) * wq, -rng.next(0.1, 3.0) * wq, wq];
            let r1 = [0.9, 0.9, 0.5, 1.0];
            let r2 = [-0.9, -0.9, 0.5, 1.0];
            let a = fan(&volume, [p, q, r1]);
            let b = fan(&volume, [q, p, r2]);
            let bits = |t: &Vec<[[f32; 4]; 3]>| -> std::collections::BTreeSet<[u32; 4]> {
                t.iter().flatten().map(|v| v.map(f32::to_bits)).collect()
            };
            let shared: Vec<_> = bits(&a).intersection(&bits(&b)).copied().collect();
            // P itself, and the new vertex on PQ.
            assert_eq!(shared.len(), 2, "P = {p:?}, Q = {q:?}: {a:?} vs {b:?}");
            assert!(shared.contains(&p.map(f32::to_bits)));
        }
    }

    /// The new vertex is computed from the inside vertex, so it is accurate where it is seen even when
    /// the outside vertex is huge: from the outside one, `outside + t * (inside - outside)` would cancel
    /// catastrophically and lose the inside vertex's digits.
    #[test]
    fn the_new_vertex_is_accurate_when_the_outside_vertex_is_far_away() {
        let volume = ClipVolume::new(64, 64, true);
        let inside = [0.25f32, -0.5, 0.5, 1.0];
        let outside = [1.0e7f32, 3.0e6, -1.0e8, 1.0e8];
        let triangles = fan(&volume, [inside, outside, [0.5, 0.5, 0.5, 1.0]]);
        let (i, o) = (inside.map(f64::from), outside.map(f64::from));
        let t = i[2] / (i[2] - o[2]);
        let exact: [f64; 4] = std::array::from_fn(|c| i[c] + t * (o[c] - i[c]));
        let new: Vec<[f32; 4]> =
            triangles.iter().flatten().copied().filter(|v| *v != inside && v[2].abs() < 1e-3).collect();
        assert!(!new.is_empty(), "{triangles:?}");
        for v in new.iter().filter(|v| (v[0] as f64 - exact[0]).abs() < 0.1) {
            for c in 0..4 {
                assert!((v[c] as f64 - exact[c]).abs() <= 1e-6 * exact[c].abs().max(1.0), "{v:?} vs {exact:?}");
            }
        }
        assert!(new.iter().any(|v| (v[0] as f64 - exact[0]).abs() < 0.1), "{new:?} vs {exact:?}");
    }

    /// The largest polygon exact arithmetic allows.
    const MAX_POLY_EXACT: usize = 9;

    #[test]
    fn an_ordinary_triangle_gains_one_vertex_per_plane_it_crosses() {
        // Crosses the near plane only: a quadrilateral, two triangles, sharing the first vertex.
        let volume = ClipVolume::new(64, 64, true);
        let triangles = fan(&volume, [[0.0, 0.5, 0.5, 1.0], [-0.5, -0.5, -0.5, 1.0], [0.5, -0.5, 0.5, 1.0]]);
        assert_eq!(triangles.len(), 2);
        assert_eq!(triangles[0][0], triangles[1][0]);
    }
}
