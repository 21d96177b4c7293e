//! A pixel's candidate states in the judge's executor (docs/DESIGN.md §11.6): each a colour range in
//! the target's own values and a depth range; a fragment applies to each by its coverage (surely,
//! or either way near a silhouette edge) and its depth test (passes, fails, or either where the
//! ranges overlap), blending over its inputs' box, and every write rounds either way into the
//! target's format. More than a few states are merged into hulls.

use super::blend::blend_range;
use super::formats::{decode, depth_test, round_either_way, widen_lsb};
use super::geometry::Cover;
use super::interval::I;
use super::lookup::Range4;
use crate::pipeline::state::PipelineState;
use crate::pipeline::target::TextureFormat;

/// Beyond this a range is unbounded (an unverifiable lookup somewhere upstream).
pub(super) const BIG: f64 = 1e30;
/// Candidates kept per pixel; more are merged into hulls (relaxed).
pub(super) const MAX_CANDIDATES: usize = 8;

/// One state a pixel may be in.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Cand {
    /// Colour in the target's own values (8-bit codes or float values).
    pub color: Range4,
    pub depth: I,
    /// Whether the current draw's coverage was taken on the way to this state.
    pub applied: bool,
    /// A hull of more than one outcome.
    pub relaxed: bool,
}

/// What a fragment brings to a pixel.
pub(super) struct Frag {
    /// Linear colour (the shader's output).
    pub color: Range4,
    /// Depth as the attachment tests it.
    pub depth: I,
    pub relaxed: bool,
}

/// How one draw writes into its view: the target's format and the draw's pipeline state.
pub(super) struct DrawWrite<'a> {
    pub format: TextureFormat,
    pub pipeline: &'a PipelineState,
}

impl DrawWrite<'_> {
    /// `frag` applied to every candidate of one pixel: covered or not (`Maybe`), passing its depth
    /// test or not, each outcome a candidate. `out` is scratch (its allocation is reused).
    pub fn apply(&self, cands: &mut Vec<Cand>, out: &mut Vec<Cand>, frag: &Frag, cover: Cover) {
        out.clear();
        let ds = self.pipeline.depth;
        for c in cands.drain(..) {
            let (sure, maybe) = match ds {
                Some(d) => depth_test(d.depth_compare, frag.depth, c.depth),
                None => (true, true),
            };
            if cover == Cover::Maybe {
                out.push(c.clone());
            }
            if !sure {
                out.push(Cand { applied: true, ..c.clone() });
            }
            if maybe {
                let color = match &self.pipeline.blend {
                    None => round_either_way(self.format, &frag.color),
                    Some(b) => {
                        let mut src = frag.color;
                        if self.format.is_unorm() {
                            // Vulkan clamps the blend inputs of fixed-point attachments to [0, 1].
                            for ch in &mut src {
                                *ch = I { lo: ch.lo.clamp(0.0, 1.0), hi: ch.hi.clamp(0.0, 1.0) };
                            }
                        }
                        let dst = decode(self.format, &c.color);
                        // The constant too, as the oracle's pass does once per draw.
                        let mut k = self.pipeline.blend_constant;
                        if self.format.is_unorm() {
                            k = k.map(|v| v.clamp(0.0, 1.0));
                        }
                        let mut r = round_either_way(self.format, &blend_range(b, &src, &dst, k));
                        widen_lsb(self.format, &mut r);
                        r
                    }
                };
                let depth = match ds {
                    Some(d) if d.depth_write_enabled => frag.depth,
                    _ => c.depth,
                };
                let relaxed = frag.relaxed || (self.pipeline.blend.is_some() && c.relaxed);
                out.push(Cand { color, depth, applied: true, relaxed });
            }
        }
        std::mem::swap(cands, out);
        merge(cands);
    }
}

/// Drops duplicates and merges the nearest candidates (same `applied`) into hulls while there are
/// more than `MAX_CANDIDATES`.
fn merge(cands: &mut Vec<Cand>) {
    let mut i = 0;
    while i < cands.len() {
        if cands[..i].contains(&cands[i]) {
            cands.remove(i);
        } else {
            i += 1;
        }
    }
    while cands.len() > MAX_CANDIDATES {
        let growth = |a: &Cand, b: &Cand| -> f64 {
            let w = |r: &Range4| r.iter().map(|c| (c.hi - c.lo).min(BIG)).sum::<f64>();
            let h: Range4 = std::array::from_fn(|c| a.color[c].hull(b.color[c]));
            let d = (a.depth.lo.min(b.depth.lo) - a.depth.hi.max(b.depth.hi)).abs();
            w(&h) - w(&a.color).max(w(&b.color)) + d + if a.applied == b.applied { 0.0 } else { 1e6 }
        };
        let mut best = (f64::INFINITY, 0, 1);
        for a in 0..cands.len() {
            for b in a + 1..cands.len() {
                let g = growth(&cands[a], &cands[b]);
                if g < best.0 {
                    best = (g, a, b);
                }
            }
        }
        let b = cands.remove(best.2);
        let a = &mut cands[best.1];
        for c in 0..4 {
            a.color[c] = a.color[c].hull(b.color[c]);
        }
        a.depth = a.depth.hull(b.depth);
        a.applied |= b.applied;
        a.relaxed = true;
    }
}
