//! The blend equations over ranges (docs/DESIGN.md §11.8), with the judge's own blend factor
//! table (Vulkan "Blend Factors", wgpu's names), not the renderer's.

use super::interval::I;
use super::lookup::Range4;
use crate::pipeline::state::{BlendFactor, BlendOperation, BlendState};

/// Blend factor `f` for channel `c` (3 is alpha) of source `s`, destination `d` and constant `k`,
/// as Vulkan's table gives it: `src-alpha-saturated` is `min(As, 1 - Ad)` for colour and 1 for alpha.
fn factor(f: BlendFactor, c: usize, s: &[f64; 4], d: &[f64; 4], k: &[f64; 4]) -> f64 {
    match f {
        BlendFactor::Zero => 0.0,
        BlendFactor::One => 1.0,
        BlendFactor::Src => s[c],
        BlendFactor::OneMinusSrc => 1.0 - s[c],
        BlendFactor::SrcAlpha => s[3],
        BlendFactor::OneMinusSrcAlpha => 1.0 - s[3],
        BlendFactor::Dst => d[c],
        BlendFactor::OneMinusDst => 1.0 - d[c],
        BlendFactor::DstAlpha => d[3],
        BlendFactor::OneMinusDstAlpha => 1.0 - d[3],
        BlendFactor::SrcAlphaSaturated if c == 3 => 1.0,
        BlendFactor::SrcAlphaSaturated => s[3].min(1.0 - d[3]),
        BlendFactor::Constant => k[c],
        BlendFactor::OneMinusConstant => 1.0 - k[c],
    }
}

/// The blend equations (V-FB "Blend Factors", "Blend Operations", `pipeline/state.rs`) over the box
/// of `src` and `dst`: each equation is affine in every input it reads, or a min / max of such,
/// so its extremes over the box lie at the box's corners; `src-alpha-saturated`'s min(a, 1 - da)
/// adds its crease, where a = 1 - da.
pub(super) fn blend_range(state: &BlendState, src: &Range4, dst: &Range4, constant: [f32; 4]) -> Range4 {
    let k = constant.map(f64::from);
    let mut out = [I::EMPTY; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let comp = if c < 3 { &state.color } else { &state.alpha };
        let mut alphas: Vec<f64> = src[3].ends().to_vec();
        for da in dst[3].ends() {
            let crease = 1.0 - da;
            if crease > src[3].lo && crease < src[3].hi {
                alphas.push(crease);
            }
        }
        for s in src[c].ends() {
            for d in dst[c].ends() {
                for &sa in &alphas {
                    for da in dst[3].ends() {
                        let mut sv = [0.0; 4];
                        let mut dv = [0.0; 4];
                        (sv[c], sv[3], dv[c], dv[3]) = (s, sa, d, da);
                        if c == 3 {
                            (sv[3], dv[3]) = (s, d);
                        }
                        let sf = factor(comp.src_factor, c, &sv, &dv, &k);
                        let df = factor(comp.dst_factor, c, &sv, &dv, &k);
                        let v = match comp.operation {
                            BlendOperation::Add => sv[c] * sf + dv[c] * df,
                            BlendOperation::Subtract => sv[c] * sf - dv[c] * df,
                            BlendOperation::ReverseSubtract => dv[c] * df - sv[c] * sf,
                            BlendOperation::Min => sv[c].min(dv[c]),
                            BlendOperation::Max => sv[c].max(dv[c]),
                        };
                        *o = o.hull(I::point(v));
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The judge's factor table and the renderer's are written apart; they agree on every factor
    /// and channel.
    #[test]
    fn factors_agree_with_the_renderers() {
        // Dyadic values: every factor is exact in both f32 and f64, so any difference is a rule.
        let (s, d, k) = ([0.125, 0.25, 0.5, 0.75], [0.875, 0.625, 0.375, 0.1875], [0.3125, 0.4375, 0.5625, 0.8125]);
        for f in [
            BlendFactor::Zero,
            BlendFactor::One,
            BlendFactor::Src,
            BlendFactor::OneMinusSrc,
            BlendFactor::SrcAlpha,
            BlendFactor::OneMinusSrcAlpha,
            BlendFactor::Dst,
            BlendFactor::OneMinusDst,
            BlendFactor::DstAlpha,
            BlendFactor::OneMinusDstAlpha,
            BlendFactor::SrcAlphaSaturated,
            BlendFactor::Constant,
            BlendFactor::OneMinusConstant,
        ] {
            for c in 0..4 {
                let theirs = crate::pipeline::state::factor(
                    f,
                    c,
                    &s.map(|v| v as f32),
                    &d.map(|v| v as f32),
                    &k.map(|v| v as f32),
                );
                assert_eq!(factor(f, c, &s, &d, &k) as f32, theirs, "{f:?} channel {c}");
            }
        }
        // The saturated factor's crease: min(As, 1 - Ad) for colour, one for alpha.
        assert_eq!(factor(BlendFactor::SrcAlphaSaturated, 0, &s, &d, &k), 0.75);
        assert_eq!(factor(BlendFactor::SrcAlphaSaturated, 3, &s, &d, &k), 1.0);
    }

    /// With `src-alpha-saturated` and another factor that reads the source alpha, the blend is not
    /// monotone in that alpha: `s * min(As, 1 - Ad) + d * (1 - As)` rises until `As = 1 - Ad` and
    /// falls after it, so its largest value over an alpha range lies at the crease, not at an end.
    /// Here (s = 1, d = 0.5, Ad = 0.5, As anywhere in [0, 1]) both ends give 0.5 and the crease
    /// 0.75: a GPU writing 0.75 is right, and a range without the crease would reject it.
    #[test]
    fn a_saturated_blend_peaks_at_its_crease() {
        use crate::pipeline::state::BlendComponent;
        let color = BlendComponent {
            src_factor: BlendFactor::SrcAlphaSaturated,
            dst_factor: BlendFactor::OneMinusSrcAlpha,
            operation: BlendOperation::Add,
        };
        let state = BlendState { color, alpha: BlendComponent::REPLACE };
        let src = [I::point(1.0), I::point(1.0), I::point(1.0), I { lo: 0.0, hi: 1.0 }];
        let dst = [I::point(0.5), I::point(0.5), I::point(0.5), I::point(0.5)];
        let r = blend_range(&state, &src, &dst, [0.0; 4]);
        for (c, r) in r.iter().take(3).enumerate() {
            assert_eq!((r.lo, r.hi), (0.5, 0.75), "channel {c}");
        }
    }

    /// Each operation of Vulkan's "Blend Operations" table, with factors that are not 1 (so a
    /// factor divided instead of multiplied shows): `subtract` is `s * Sf - d * Df`,
    /// `reverse-subtract` `d * Df - s * Sf`, `min` and `max` ignore the factors.
    #[test]
    fn blend_operations_are_vulkans() {
        use crate::pipeline::state::BlendComponent;
        let range = |operation| {
            let color =
                BlendComponent { src_factor: BlendFactor::SrcAlpha, dst_factor: BlendFactor::DstAlpha, operation };
            let state = BlendState { color, alpha: BlendComponent::REPLACE };
            let src = [I::point(0.75), I::point(0.75), I::point(0.75), I::point(0.5)];
            let dst = [I::point(0.5), I::point(0.5), I::point(0.5), I::point(0.25)];
            let r = blend_range(&state, &src, &dst, [0.0; 4]);
            assert_eq!(r[0].lo, r[0].hi, "points give a point");
            r[0].lo
        };
        assert_eq!(range(BlendOperation::Add), 0.75 * 0.5 + 0.5 * 0.25);
        assert_eq!(range(BlendOperation::Subtract), 0.75 * 0.5 - 0.5 * 0.25);
        assert_eq!(range(BlendOperation::ReverseSubtract), 0.5 * 0.25 - 0.75 * 0.5);
        assert_eq!(range(BlendOperation::Min), 0.5);
        assert_eq!(range(BlendOperation::Max), 0.75);
    }
}
