//! Per-pixel intervals of a sky frame (docs/DESIGN.md §11.3): the sky box covers every pixel, so each
//! pixel's direction is the exact ray through its centre, known to within the snapping of the box's
//! vertices (`subPixelPrecisionBits`) and the interpolation's arithmetic; its level of detail comes
//! from the differences to the neighbouring pixels, as the quads' derivatives do: fine derivatives
//! of either quad alignment and coarse ones from the neighbouring row or column.

use glam::{DMat3, DVec3};

use super::cube::{lookup_range, Footprint};
use super::hulls::Blocked;
use super::interval::I;
use super::lookup::{lod_selects, Range4};
use super::precision::{ulp_bits, Precision};
use crate::render::View;
use crate::scene::LayerBlend;
use crate::scene::Scene;

/// The exact direction through pixel centre (x, y) of a `w` x `h` target: `inv` inverts the sky
/// view-projection's x, y and w rows (the clip position of a direction d is those rows times d, so
/// the NDC point (x, y) is the direction `inv (x, y, 1)`; this works for the camera's perspective
/// and for cube faces, whose z row is a multiple of the w row).
pub(super) fn ray(inv: &DMat3, x: f64, y: f64, w: f64, h: f64) -> DVec3 {
    *inv * DVec3::new(2.0 * x / w - 1.0, 1.0 - 2.0 * y / h, 1.0)
}

/// The values `blend` may give for a layer in `layer` over a sky in `below`. Both modes are linear
/// in each of their inputs (over: in the layer's colour, its alpha and the colour below), so the
/// extremes lie at the corners of the input box; the arithmetic's rounding is below a thousandth of
/// a code and the 8-bit encode's allowance covers it.
pub(super) fn blend_range(blend: LayerBlend, below: &Range4, layer: &Range4) -> Range4 {
    let mut out = [I::EMPTY; 4];
    let widen = |o: &mut I, v: f64| *o = o.hull(I::point(v));
    for c in 0..4 {
        for b in below[c].ends() {
            for l in layer[c].ends() {
                match blend {
                    LayerBlend::CrossFade { factor } => {
                        let f = f64::from(factor);
                        widen(&mut out[c], b * (1.0 - f) + l * f);
                    }
                    LayerBlend::Over => {
                        for a in layer[3].ends() {
                            let v = if c == 3 { b * (1.0 - a) + a } else { b * (1.0 - a) + l * a };
                            widen(&mut out[c], v);
                        }
                    }
                }
            }
        }
    }
    out
}

/// One cube map of the sky (the sky's or a layer's): its block hulls, its sampler, the rotation
/// the shader applies to the world's directions (its f32 matrix, exactly) and how it blends.
struct SkyMap<'a> {
    cube: Blocked<'a>,
    sampler: crate::texture::sampler::Sampler,
    rotation: Option<DMat3>,
    /// `None` for the sky itself.
    blend: Option<LayerBlend>,
    /// Whether its lookups derive a level of detail ([`lod_selects`]).
    lod: bool,
}

/// A sky draw made ready for its view's bands of rows: each band's ranges depend on its own rows'
/// directions and one ring around them, so bands are independent, and the block hulls built by
/// one band serve the others.
pub(crate) struct SkyDraw<'a> {
    maps: Vec<SkyMap<'a>>,
    /// The inverse of the sky view-projection's x, y and w rows.
    inv: DMat3,
    width: u32,
    height: u32,
    p: &'a Precision,
}

impl<'a> SkyDraw<'a> {
    /// The sky of `scene` drawn in `view` (`w` x `h`), its cube maps turned by `rotations` (the
    /// sky's, then each layer's).
    pub fn new(
        scene: &'a Scene,
        rotations: &[Option<glam::Mat3>],
        view: &View,
        w: u32,
        h: u32,
        p: &'a Precision,
    ) -> Self {
        let sky = scene.sky.as_ref().expect("a sky draw only where the scene has a sky");
        let m = view.sky_view_projection.as_dmat4();
        let rows = DMat3::from_cols(m.row(0).truncate(), m.row(1).truncate(), m.row(3).truncate()).transpose();
        let maps = std::iter::once((&sky.cube, sky.sampler, None))
            .chain(sky.layers.iter().map(|l| (&l.cube, l.sampler, Some(l.blend))))
            .zip(rotations)
            .map(|((cube, sampler, blend), rotation)| SkyMap {
                cube: Blocked::new(cube.as_ref()),
                sampler,
                rotation: rotation.map(|m| m.as_dmat3()),
                blend,
                lod: lod_selects(&sampler, cube.level_count()),
            })
            .collect();
        Self { maps, inv: rows.inverse(), width: w, height: h, p }
    }

    /// Rows `y0..y1`'s linear ranges of the sky's colour (its layers blended), pixel by pixel in
    /// row order to `out`, `None` where a direction is too short to select a face (anything
    /// goes). `grids` is scratch. (Handed on as made: a band's ranges kept whole were one more
    /// pass over memory that does not fit the cache.)
    pub fn rows(&self, y0: u32, y1: u32, grids: &mut Vec<DVec3>, mut out: impl FnMut(Option<Range4>)) {
        let p = self.p;
        let (w, inv) = (self.width, &self.inv);
        let (wf, hf) = (f64::from(w), f64::from(self.height));
        // World directions at the band's pixel centres and one ring outside, for the neighbours'
        // derivatives; then each cube map's own, turned by its rotation (which adds the
        // arithmetic of one more product to the error).
        let (gw, gh) = (w as usize + 3, (y1 - y0) as usize + 3);
        let plane = gw * gh;
        grids.clear();
        grids.resize(plane * (1 + self.maps.len()), DVec3::ZERO);
        let (world, turned) = grids.split_at_mut(plane);
        for gy in 0..gh {
            for gx in 0..gw {
                let (x, y) = (gx as f64 - 1.0 + 0.5, (gy as i64 - 1 + i64::from(y0)) as f64 + 0.5);
                world[gy * gw + gx] = ray(inv, x, y, wf, hf);
            }
        }
        for (sm, grid) in self.maps.iter().zip(turned.chunks_exact_mut(plane)) {
            match sm.rotation {
                None => grid.copy_from_slice(world),
                Some(m) => grid.iter_mut().zip(world.iter()).for_each(|(g, &d)| *g = m * d),
            }
        }
        let grids = &grids[plane..];
        let gi = |x: i64, y: i64| (y + 1 - i64::from(y0)) as usize * gw + (x + 1) as usize;
        let snap = ulp_bits(p.sub_pixel_bits);
        let coord = ulp_bits(p.coord_bits);
        for y in i64::from(y0)..i64::from(y1) {
            for x in 0..i64::from(w) {
                let mut range: Option<Range4> = None;
                for (k, sm) in self.maps.iter().enumerate() {
                    let grid = &grids[k * plane..(k + 1) * plane];
                    let at = |x: i64, y: i64| grid[gi(x, y)];
                    let r = at(x, y);
                    let dx = at(x + 1, y) - r;
                    let dy = at(x, y + 1) - r;
                    let scale = r.abs().max_element();
                    // Snapping moves the box's vertices, and with them the direction at this
                    // centre, by up to `snap` pixels per axis; the interpolation's arithmetic (and
                    // a rotation's) adds its relative error.
                    let arithmetic = if sm.rotation.is_some() { 6.0 } else { 4.0 };
                    let e = (dx.abs().max_element() + dy.abs().max_element()) * snap + scale * coord * arithmetic;
                    // Fine derivatives of either quad alignment, and coarse ones from the quad's
                    // other row or column (Vulkan leaves both open).
                    // (Not gathered where the lookup derives no level of detail.)
                    let around: [DVec3; 9] = if sm.lod {
                        std::array::from_fn(|i| at(x + i as i64 % 3 - 1, y + i as i64 / 3 - 1))
                    } else {
                        [r; 9]
                    };
                    // Derivatives are differences along one snapped triangle's attribute plane:
                    // snapping moves the plane with the vertices but hardly tilts it on the box's
                    // large triangles, so their error is the arithmetic's, not twice the
                    // direction's. (Taken on the box's planes, where the major component is 1.)
                    let ed = coord * 8.0;
                    let footprint = Footprint { r, e, around: &around, ed };
                    let Some(this) = lookup_range(&sm.cube, &sm.sampler, p, &footprint) else {
                        range = None;
                        break;
                    };
                    range = Some(match (range, sm.blend) {
                        (Some(below), Some(blend)) => blend_range(blend, &below, &this),
                        _ => this,
                    });
                }
                out(range);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On point ranges the verdict's layer blend is the renderer's (`LayerBlend::apply`) within
    /// f32 rounding, every channel alpha included: a translucent sky below (alpha 0.5) keeps the
    /// `below * (1 - a) + a` of over's alpha apart from formulas that agree only when it is opaque.
    /// On ranges, the result holds the blend of every corner.
    #[test]
    fn blend_range_is_the_renderers_blend() {
        let cases = [([0.2, 0.4, 0.6, 0.5], [0.9, 0.1, 0.3, 0.25]), ([1.0, 0.0, 0.5, 1.0], [0.0, 1.0, 0.5, 0.75])];
        for blend in [LayerBlend::Over, LayerBlend::CrossFade { factor: 0.3 }] {
            for (below, layer) in cases {
                let point = |v: [f32; 4]| v.map(|c| I::point(f64::from(c)));
                let got = blend_range(blend, &point(below), &point(layer));
                let want = blend.apply(below, layer);
                for c in 0..4 {
                    let w = f64::from(want[c]);
                    assert!(
                        (got[c].lo - w).abs() < 1e-6 && (got[c].hi - w).abs() < 1e-6,
                        "{blend:?} {c}: {:?} {w}",
                        got[c]
                    );
                }
                // A range below: its blend spans both ends' blends.
                let wide = [I::new(0.1, 0.3), I::new(0.2, 0.6), I::new(0.0, 1.0), I::new(0.4, 0.6)];
                let got = blend_range(blend, &wide, &point(layer));
                for ends in [[0.1, 0.2, 0.0, 0.4], [0.3, 0.6, 1.0, 0.6]] {
                    let want = blend.apply(ends, layer);
                    for c in 0..4 {
                        let w = f64::from(want[c]);
                        assert!(got[c].lo <= w + 1e-6 && w - 1e-6 <= got[c].hi, "{blend:?} {c}: {:?} {w}", got[c]);
                    }
                }
            }
        }
    }
}
