//! Homogeneous clipping, before the perspective divide (DESIGN 2.2).
//!
//! Near (z >= 0) and far (z <= w) always, unless the pipeline asks for unclipped depth; x and y only
//! against a guard band [`GUARD_BAND_PX`] pixels beyond each viewport edge, wide enough that almost
//! nothing is ever clipped there yet snapped coordinates stay small. Each new vertex is
//! `inside + t * (outside - inside)` for every attribute with one `t`, computed from the inside vertex:
//! two triangles that share an edge compute bit-identical new vertices on it (watertightness), and a
//! vertex with z = w keeps z = w exactly.

use crate::shader::Varyings;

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

/// Largest polygon: a triangle clipped by six planes gains at most one vertex per plane.
const MAX_POLY: usize = 9;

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
