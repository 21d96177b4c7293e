//! A 2D texture sampled over a batch's lanes (docs/DESIGN.md §7), as the lit material's textured
//! base colour reads it: [`Texture2D::lod_quad`] and [`Texture2D::sample`]'s operations in their
//! order, the level of detail and the level selection as lane loops compiled per SIMD level, then
//! each lane's levels read and blended by `sample`'s own `sample_selected`.

use super::sampler::{lod_from_derivatives, Sampler};
use super::texture2d::Texture2D;
use crate::pipeline::shader::{dpdx_fine, dpdy_fine, ColorLanes, MAX_BATCH_LANES as MAX};

/// Per lane: whether the minification filter applies, the two levels and the second's weight
/// (`Sampler::select_lane`).
struct Selected {
    minified: [bool; MAX],
    lo: [f32; MAX],
    hi: [f32; MAX],
    frac: [f32; MAX],
}

impl Texture2D {
    /// `sample([s, t], lod_quad(s, t)[i], sampler)` for each lane of the quads in lanes `0..n`
    /// (`n` a multiple of 4: the quads' fine derivatives), into `out`'s channels, bit for bit
    /// (`lanes_sample_as_quads_do`).
    pub(crate) fn sample_lanes(
        &self,
        s: &[f32; MAX],
        t: &[f32; MAX],
        n: usize,
        sampler: &Sampler,
        out: &mut ColorLanes,
    ) {
        self.sample_lanes_at(crate::simd::level(), s, t, n, sampler, out);
    }

    /// [`sample_lanes`](Self::sample_lanes) with its lane loops at SIMD level `level`.
    fn sample_lanes_at(
        &self,
        level: crate::simd::Level,
        s: &[f32; MAX],
        t: &[f32; MAX],
        n: usize,
        sampler: &Sampler,
        out: &mut ColorLanes,
    ) {
        debug_assert!(n.is_multiple_of(4) && n <= MAX);
        let n = n.min(MAX);
        let mut sel = Selected { minified: [false; MAX], lo: [0.0; MAX], hi: [0.0; MAX], frac: [0.0; MAX] };
        let (w, h) = (self.width() as f32, self.height() as f32);
        let q = (self.level_count().max(1) - 1) as f32;
        let Selected { minified, lo, hi, frac } = &mut sel;
        crate::simd::dispatch!(@ level, select(s, t, n, [w, h, q], sampler, minified, lo, hi, frac));
        for l in 0..n {
            let levels = [sel.lo[l] as usize, sel.hi[l] as usize];
            let c = self.sample_selected([s[l], t[l]], sampler.filter(sel.minified[l]), levels, sel.frac[l], sampler);
            for (ch, v) in out.iter_mut().zip(c) {
                ch[l] = v;
            }
        }
    }
}

/// The level of detail of every lane from its quad's fine derivatives (`lod_quad`), and the
/// levels it selects (`select`), over whole arrays. `whq`: level 0's width and height, and the
/// last level. The derivatives are taken quad by quad, then each step is a flat loop over the
/// lanes with its arrays as separate arguments (so that it vectorises).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn select(
    s: &[f32; MAX],
    t: &[f32; MAX],
    n: usize,
    [w, h, q]: [f32; 3],
    sampler: &Sampler,
    minified: &mut [bool; MAX],
    lo: &mut [f32; MAX],
    hi: &mut [f32; MAX],
    frac: &mut [f32; MAX],
) {
    let n = n.min(MAX);
    let mut d = [[0f32; MAX]; 4];
    for k in (0..n).step_by(4) {
        let quad = |v: &[f32; MAX]| [v[k], v[k + 1], v[k + 2], v[k + 3]];
        let (sq, tq) = (quad(s), quad(t));
        for (d, v) in d.iter_mut().zip([dpdx_fine(sq), dpdx_fine(tq), dpdy_fine(sq), dpdy_fine(tq)]) {
            d[k..k + 4].copy_from_slice(&v);
        }
    }
    let mut lambda = [0f32; MAX];
    lods(&d, n, w, h, &mut lambda);
    levels(&lambda, n, q, sampler, minified, lo, hi, frac);
}

#[inline(always)]
fn lods(d: &[[f32; MAX]; 4], n: usize, w: f32, h: f32, lambda: &mut [f32; MAX]) {
    for l in 0..n.min(MAX) {
        lambda[l] = lod_from_derivatives(d[0][l] * w, d[1][l] * h, d[2][l] * w, d[3][l] * h);
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn levels(
    lambda: &[f32; MAX],
    n: usize,
    q: f32,
    sampler: &Sampler,
    minified: &mut [bool; MAX],
    lo: &mut [f32; MAX],
    hi: &mut [f32; MAX],
    frac: &mut [f32; MAX],
) {
    let sampler = *sampler;
    for l in 0..n.min(MAX) {
        (minified[l], lo[l], hi[l], frac[l]) = sampler.select_lane(lambda[l], q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::target::TextureFormat;
    use crate::texture::sampler::{AddressMode, FilterMode, MipmapFilterMode};

    /// Every lane is `sample` at `lod_quad`'s level of detail, bit for bit, at every SIMD level:
    /// every filter, mip filter and address mode, LOD clamps, magnified and minified quads, odd
    /// sizes, coordinates far outside [0, 1], and NaN.
    #[test]
    fn lanes_sample_as_quads_do() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / 16_777_216.0
        };
        let levels = crate::simd::levels_under_test();
        let mut checked = 0;
        for (w, h, format) in [(64, 64, TextureFormat::Rgba8UnormSrgb), (37, 20, TextureFormat::Rgba16Float)] {
            let tex = Texture2D::try_from_fn(w, h, format, |x, y| {
                let v = ((x * 7 + y * 13) % 17) as f32 / 16.0;
                [v, x as f32 / w as f32, y as f32 / h as f32, 1.0 - v * 0.5]
            })
            .unwrap()
            .with_mip_levels(0);
            for mode in [AddressMode::Repeat, AddressMode::MirrorRepeat, AddressMode::ClampToEdge] {
                for (mag, min) in [(FilterMode::Linear, FilterMode::Linear), (FilterMode::Nearest, FilterMode::Linear)]
                {
                    for mip in [MipmapFilterMode::Nearest, MipmapFilterMode::Linear] {
                        for (lod_min, lod_max) in [(0.0, 32.0), (0.5, 2.5)] {
                            let sampler = Sampler {
                                address_mode_u: mode,
                                address_mode_v: AddressMode::Repeat,
                                mag_filter: mag,
                                min_filter: min,
                                mipmap_filter: mip,
                                lod_min_clamp: lod_min,
                                lod_max_clamp: lod_max,
                            };
                            let (mut s, mut t) = ([0f32; MAX], [0f32; MAX]);
                            for k in (0..MAX).step_by(4) {
                                // Quads from a texel's hundredth to several texels a pixel.
                                let step = [0.0005, 0.01, 0.05, 0.3][k / 4 % 4] * (1.0 + rnd());
                                let (s0, t0) = (rnd() * 6.0 - 3.0, rnd() * 3.0 - 1.0);
                                for i in 0..4 {
                                    let (px, py) = ((i & 1) as f32, (i >> 1) as f32);
                                    s[k + i] = s0 + step * (px + 0.3 * py);
                                    t[k + i] = t0 + step * (py - 0.2 * px);
                                }
                            }
                            (s[5], t[9]) = (f32::NAN, 1e30);
                            let want: Vec<[u32; 4]> = (0..MAX)
                                .step_by(4)
                                .flat_map(|k| {
                                    let quad = |v: &[f32; MAX]| [v[k], v[k + 1], v[k + 2], v[k + 3]];
                                    let lod = tex.lod_quad(quad(&s), quad(&t));
                                    let tex = &tex;
                                    (0..4).map(move |i| tex.sample([s[k + i], t[k + i]], lod[i], &sampler))
                                })
                                .map(|c| c.map(f32::to_bits))
                                .collect();
                            for &level in &levels {
                                let mut out = [[f32::NAN; MAX]; 4];
                                tex.sample_lanes_at(level, &s, &t, MAX, &sampler, &mut out);
                                for (l, want) in want.iter().enumerate() {
                                    let got = [0, 1, 2, 3].map(|c| out[c][l].to_bits());
                                    assert_eq!(&got, want, "{level:?} {w}x{h} {sampler:?} lane {l}");
                                }
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(checked >= 48);
    }
}
