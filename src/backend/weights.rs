//! A run's per-lane barycentrics and depth (docs/DESIGN.md §13.4), one array per quantity: the
//! screen-space weights `b1, b2`, the perspective-correct `w1, w2`, the depth and the interpolated
//! `1 / w`, in the oracle's operations and order (`pipeline::batch`), computed in a lane loop the
//! compiler vectorises (compiled per SIMD level). The lanes of a run are quads of one triangle,
//! from one or more quad rows.

use crate::math::i64_to_f32;
use crate::pipeline::setup::Triangle;

/// The most lanes of a run (`fragment::FRAGMENT_QUADS` quads).
pub(crate) const RUN: usize = 128;

/// Each lane's weights, depth and `1 / w`.
pub(crate) struct RunLanes {
    pub len: usize,
    pub b: [[f32; RUN]; 2],
    pub w: [[f32; RUN]; 2],
    pub z: [f32; RUN],
    pub inv_w: [f32; RUN],
    /// Scratch: each edge's value at each lane's pixel (kept, so that no run clears it; every
    /// lane read is written first).
    edges: [[i64; RUN]; 3],
}

impl Default for RunLanes {
    fn default() -> Self {
        RunLanes {
            len: 0,
            b: [[0.0; RUN]; 2],
            w: [[0.0; RUN]; 2],
            z: [0.0; RUN],
            inv_w: [0.0; RUN],
            edges: [[0; RUN]; 3],
        }
    }
}

impl RunLanes {
    /// The lanes of `quads` (at most `RUN / 4`; lane `i` of a quad at `(qx + (i & 1), qy + (i >> 1))`)
    /// of `tri`, each depth through `depth` (the bias, the viewport's range and the attachment's
    /// quantisation, applied per lane by the caller's rule).
    pub(crate) fn compute<V>(&mut self, tri: &Triangle<V>, quads: &[(u32, u32, u8)], depth: impl Fn(f32) -> f32) {
        let n = (4 * quads.len()).min(RUN);
        self.len = n;
        // Each edge's value `a x + b y + c` at the quad's first pixel, then one step along x, y or
        // both: exact integers, the values the products give at each pixel (and no 64-bit
        // multiply per lane, which AVX2 lacks).
        let RunLanes { b, w, z, inv_w, edges, .. } = self;
        for (k, &(qx, qy, _)) in quads.iter().take(RUN / 4).enumerate() {
            for (e, edge) in edges.iter_mut().zip(&tri.edges) {
                let first = edge.a * i64::from(qx) + edge.b * i64::from(qy) + edge.c;
                let right = first + edge.a;
                e[4 * k..4 * k + 4].copy_from_slice(&[first, right, first + edge.b, right + edge.b]);
            }
        }
        let [b1, b2] = b;
        let [w1, w2] = w;
        crate::simd::dispatch!(weights(tri, edges, n, b1, b2, w1, w2, z, inv_w));
        for z in &mut z[..n] {
            *z = depth(*z);
        }
    }

    /// Moves lanes `from..from + 4` (a quad) to `to..to + 4`.
    pub(crate) fn move_quad(&mut self, from: usize, to: usize) {
        let RunLanes { b: [b1, b2], w: [w1, w2], z, inv_w, .. } = self;
        for a in [b1, b2, w1, w2, z, inv_w] {
            a.copy_within(from..from + 4, to);
        }
    }
}

/// `fragment`'s per-pixel weights over lanes: from the edges' values `e` at the lane's pixel, the
/// barycentrics `e_i / area`, the depth plane, and the perspective weights `(b_i / w_i) / sum` with `sum` the
/// interpolated `1 / w`. Separate array arguments, so that the compiler knows they do not overlap.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn weights<V>(
    tri: &Triangle<V>,
    e: &[[i64; RUN]; 3],
    n: usize,
    b1: &mut [f32; RUN],
    b2: &mut [f32; RUN],
    w1: &mut [f32; RUN],
    w2: &mut [f32; RUN],
    z: &mut [f32; RUN],
    inv_w: &mut [f32; RUN],
) {
    let [e0, e1, e2] = e;
    for l in 0..n.min(RUN) {
        let b = [e0[l], e1[l], e2[l]].map(|e| i64_to_f32(e) * tri.inv_area);
        z[l] = tri.z0 + b[1] * tri.dz1 + b[2] * tri.dz2;
        let p0 = b[0] * tri.inv_w[0];
        let p1 = b[1] * tri.inv_w[1];
        let p2 = b[2] * tri.inv_w[2];
        let sum = p0 + p1 + p2;
        (b1[l], b2[l], w1[l], w2[l], inv_w[l]) = (b[1], b[2], p1 / sum, p2 / sum, sum);
    }
}
