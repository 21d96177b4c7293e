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

#[cfg(test)]
mod tests {
    //! `merge` and the relaxed flag, held to exact results: the mutation run found every rule of
    //! the merge unguarded (any merge is sound, so no frame test could tell), yet which pair is
    //! merged decides how loose a pixel's allowed set gets, and the verdict's masks must not change
    //! under a rewrite for speed.
    use super::*;

    fn cand(v: f64, depth: f64, applied: bool) -> Cand {
        Cand { color: [I::point(v); 4], depth: I::point(depth), applied, relaxed: false }
    }

    /// `cands` merged, and what the one merge is expected to give: `want` with `want[at]` the
    /// hull of the pair (`a`, `b`) of the input, relaxed.
    fn merged_pair(cands: &[Cand], a: usize, b: usize) -> Vec<Cand> {
        let mut want = cands.to_vec();
        let gone = want.remove(b);
        let c = &mut want[a];
        c.color = std::array::from_fn(|k| c.color[k].hull(gone.color[k]));
        c.depth = c.depth.hull(gone.depth);
        c.applied |= gone.applied;
        c.relaxed = true;
        want
    }

    fn merge_of(cands: &[Cand]) -> Vec<Cand> {
        let mut got = cands.to_vec();
        merge(&mut got);
        got
    }

    /// Duplicates go first and cost nothing: eight distinct states stay exact however many
    /// copies arrive; and up to `MAX_CANDIDATES` are kept as they are.
    #[test]
    fn duplicates_go_and_eight_states_stay_exact() {
        let distinct: Vec<Cand> = (0..8).map(|k| cand(f64::from(k) * 10.0, 0.5, k % 2 == 0)).collect();
        let mut with_copies = distinct.clone();
        with_copies.insert(3, distinct[1].clone());
        with_copies.push(distinct[6].clone());
        assert_eq!(merge_of(&with_copies), distinct);
        assert_eq!(merge_of(&distinct), distinct);
    }

    /// Past eight, the pair whose hull grows least is merged: by colour width (points 60 and 61
    /// here), by depth distance where the colours agree, by how much the hull adds to the wider
    /// range (a range inside another adds nothing), and the first such pair where two tie.
    #[test]
    fn the_pair_merged_is_the_one_whose_hull_grows_least() {
        let points: Vec<Cand> =
            [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 61.0, 80.0].into_iter().map(|v| cand(v, 0.5, false)).collect();
        assert_eq!(merge_of(&points), merged_pair(&points, 6, 7), "the nearest colours");
        let depths: Vec<Cand> =
            [0.0, 0.1, 0.3, 0.45, 0.6, 0.61, 0.75, 0.9, 1.0].into_iter().map(|d| cand(0.25, d, false)).collect();
        assert_eq!(merge_of(&depths), merged_pair(&depths, 4, 5), "the nearest depths");
        let range = |lo: f64, hi: f64| Cand { color: [I { lo, hi }; 4], ..cand(0.0, 0.5, false) };
        let mut nested = vec![range(20.0, 20.5), range(21.0, 21.5), range(0.0, 10.0), range(4.0, 5.0)];
        nested.extend([100.0, 200.0, 300.0, 400.0, 500.0].map(|v| cand(v, 0.5, false)));
        assert_eq!(merge_of(&nested), merged_pair(&nested, 2, 3), "a range inside another");
        let ties: Vec<Cand> =
            [0.0, 1.0, 10.0, 11.0, 30.0, 50.0, 70.0, 90.0, 110.0].into_iter().map(|v| cand(v, 0.5, false)).collect();
        assert_eq!(merge_of(&ties), merged_pair(&ties, 0, 1), "the first of two equal pairs");
    }

    /// States that took the draw's coverage and states that did not merge only where nothing else
    /// can (the colours are too far apart); the hull then counts as applied, so a pixel surely
    /// covered keeps it (the executor drops the states that took no coverage).
    #[test]
    fn a_state_that_took_the_coverage_merges_with_one_that_did_not_last() {
        let applied = [true, false, true, true, false, true, true, false, true];
        let near: Vec<Cand> = [0.0, 0.5, 10.0, 12.0, 20.0, 40.0, 60.0, 80.0, 100.0]
            .into_iter()
            .zip(applied)
            .map(|(v, a)| cand(v, 0.5, a))
            .collect();
        // 0 and 0.5 are closest but differ; 10 and 12 both took the coverage.
        assert_eq!(merge_of(&near), merged_pair(&near, 2, 3), "the nearest pair alike");
        let far: Vec<Cand> = [0.0, 1e7, 2e7, 3e7, 4e7, 4e7 + 1.0, 6e7, 7e7, 8e7]
            .into_iter()
            .enumerate()
            .map(|(k, v)| cand(v, 0.5, k < 5))
            .collect();
        let got = merge_of(&far);
        assert_eq!(got, merged_pair(&far, 4, 5), "only a mixed pair is near");
        assert!(got[4].applied);
    }

    /// A fragment's outcome is relaxed where its own value is; a blend also carries the state it
    /// blends over, an opaque write replaces it.
    #[test]
    fn an_opaque_write_replaces_a_relaxed_state_and_a_blend_keeps_it() {
        let frag = |relaxed: bool| Frag { color: [I::point(0.5); 4], depth: I::point(0.5), relaxed };
        let outcome = |blend: Option<crate::pipeline::state::BlendState>, frag: &Frag, before: bool| {
            let pipeline = PipelineState { depth: None, blend, ..PipelineState::OPAQUE };
            let write = DrawWrite { format: TextureFormat::Rgba8Unorm, pipeline: &pipeline };
            let mut cands = vec![Cand { relaxed: before, ..cand(0.0, 1.0, false) }];
            write.apply(&mut cands, &mut Vec::new(), frag, Cover::In);
            assert_eq!(cands.len(), 1);
            cands[0].relaxed
        };
        let over = Some(crate::pipeline::state::BlendState::ALPHA_BLENDING);
        assert!(outcome(None, &frag(true), false), "a relaxed fragment, opaque");
        assert!(!outcome(None, &frag(false), true), "an opaque write over a relaxed state");
        assert!(outcome(over, &frag(false), true), "a blend over a relaxed state");
        assert!(!outcome(over, &frag(false), false), "an exact blend over an exact state");
    }
}
