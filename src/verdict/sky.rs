//! Per-pixel intervals of a sky frame (docs/DESIGN.md §11.3): the sky box covers every pixel, so each
//! pixel's direction is the exact ray through its centre, known to within the snapping of the box's
//! vertices (`subPixelPrecisionBits`) and the interpolation's arithmetic; its level of detail comes
//! from the differences to the neighbouring pixels, as the quads' derivatives do: fine derivatives
//! of either quad alignment and coarse ones from the neighbouring row or column.

use glam::{DMat4, DVec3, DVec4};

use super::cube::{lookup_range, Footprint, Range4};
use super::precision::{ulp_bits, Precision};
use super::{Class, Intervals};
use crate::error::{Error, Result};
use crate::pipeline::state::CompareFunction;
use crate::pipeline::target::TextureFormat;
use crate::scene::LayerBlend;
use crate::scene::Scene;
use crate::texture::color;

/// The exact direction through pixel centre (x, y) of a `w` x `h` target under the sky's inverse
/// view-projection `inv` (any length; the sky's clip z = w puts it on the box).
fn ray(inv: &DMat4, x: f64, y: f64, w: f64, h: f64) -> DVec3 {
    let ndc = DVec4::new(2.0 * x / w - 1.0, 1.0 - 2.0 * y / h, 0.0, 1.0);
    let p = *inv * ndc;
    p.truncate() / p.w
}

/// The codes an 8-bit target of `format` may hold for linear values in `r` (either neighbouring
/// code of each end, V-FUND "Conversion from Floating-Point to Normalized Fixed-Point"), widened by
/// `slack` codes.
pub(crate) fn codes(r: &Range4, format: TextureFormat, slack: u8) -> ([u8; 4], [u8; 4]) {
    let mut lo = [0u8; 4];
    let mut hi = [0u8; 4];
    for c in 0..4 {
        let srgb = format == TextureFormat::Rgba8UnormSrgb && c < 3;
        let (a, b) = (r[c][0].clamp(0.0, 1.0), r[c][1].clamp(0.0, 1.0));
        let (l, h) = if srgb { (srgb_floor(a), srgb_ceil(b)) } else { ((a * 255.0).floor(), (b * 255.0).ceil()) };
        lo[c] = (l - f64::from(slack)).clamp(0.0, 255.0) as u8;
        hi[c] = (h + f64::from(slack)).clamp(0.0, 255.0) as u8;
    }
    (lo, hi)
}

/// The decoded value of every sRGB code, increasing.
fn srgb_table() -> &'static [f64; 256] {
    static TABLE: std::sync::OnceLock<[f64; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| f64::from(color::srgb8_to_linear(k as u8))))
}

/// The largest sRGB code whose decoded value is at most `v` (the floor of `255 * encode(v)`), from
/// the exact decode table: monotone, no libm.
fn srgb_floor(v: f64) -> f64 {
    (srgb_table().partition_point(|&d| d <= v).max(1) - 1) as f64
}

/// The smallest sRGB code whose decoded value is at least `v`.
fn srgb_ceil(v: f64) -> f64 {
    srgb_table().partition_point(|&d| d < v).min(255) as f64
}

/// Whether depth `z` passes `compare` against `stored`, for every and for some z in `[lo, 1]`.
fn depth_passes(compare: CompareFunction, stored: f32, lo: f32) -> (bool, bool) {
    let (a, b) = (compare.passes(1.0, stored), compare.passes(lo, stored));
    (a && b, a || b)
}

/// One cube map of the sky (the sky's or a layer's) with its directions at the grid's points.
struct Sampled<'a> {
    cube: &'a crate::cube::CubeTexture,
    sampler: crate::texture::sampler::Sampler,
    grid: Vec<DVec3>,
    rotated: bool,
    /// `None` for the sky itself.
    blend: Option<LayerBlend>,
}

/// The values `blend` may give for a layer in `layer` over a sky in `below`. Both modes are linear
/// in each of their inputs (over: in the layer's colour, its alpha and the colour below), so the
/// extremes lie at the corners of the input box; the arithmetic's rounding is below a thousandth of
/// a code and the 8-bit encode's allowance covers it.
fn blend_range(blend: LayerBlend, below: &Range4, layer: &Range4) -> Range4 {
    let mut out = [[f64::INFINITY, f64::NEG_INFINITY]; 4];
    let widen = |o: &mut [f64; 2], v: f64| {
        o[0] = o[0].min(v);
        o[1] = o[1].max(v);
    };
    for c in 0..4 {
        for &b in &below[c] {
            for &l in &layer[c] {
                match blend {
                    LayerBlend::CrossFade { factor } => {
                        let f = f64::from(factor);
                        widen(&mut out[c], b * (1.0 - f) + l * f);
                    }
                    LayerBlend::Over => {
                        for &a in &layer[3] {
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

/// The intervals of a scene that is a sky and nothing else.
pub(crate) fn sky_intervals(scene: &Scene, p: &Precision) -> Result<Intervals> {
    let unsupported =
        |why: &str| Err(Error::Input { path: scene.path().to_path_buf(), message: format!("spec verdicts: {why}") });
    let Some(sky) = &scene.sky else { return unsupported("the scene has no sky; this version judges skies only") };
    if !scene.objects.is_empty() {
        return unsupported("the scene has objects; this version judges sky-only scenes (objects come next)");
    }
    if !scene.format.is_unorm() {
        return unsupported("the target is a float format; this version judges 8-bit targets");
    }
    if sky.pipeline.primitive.cull_mode == crate::pipeline::state::CullMode::Back {
        return unsupported("the sky culls back faces, so it draws nothing to judge");
    }
    let (w, h) = (scene.width, scene.height);
    let view = scene.plan().views.swap_remove(0).view;
    let inv = view.sky_view_projection.as_dmat4().inverse();
    let (wf, hf) = (f64::from(w), f64::from(h));
    // World directions at every pixel centre and one ring outside, for the neighbours' derivatives.
    let (gw, gh) = (w as usize + 3, h as usize + 3);
    let mut world = vec![DVec3::ZERO; gw * gh];
    for gy in 0..gh {
        for gx in 0..gw {
            let (x, y) = (gx as f64 - 1.0 + 0.5, gy as f64 - 1.0 + 0.5);
            world[gy * gw + gx] = ray(&inv, x, y, wf, hf);
        }
    }
    // Each cube map's own directions: the world's turned by the rotation the shader applies (its
    // f32 matrix, exactly), which adds the arithmetic of one more product to the error.
    let samples: Vec<Sampled> = std::iter::once((&sky.cube, sky.sampler, &sky.rotation, None))
        .chain(sky.layers.iter().map(|l| (&l.cube, l.sampler, &l.rotation, Some(l.blend))))
        .map(|(cube, sampler, rotation, blend)| {
            let m = rotation.matrix_at(scene.time).map(|m| m.transpose().as_dmat3());
            let grid = match m {
                None => world.clone(),
                Some(m) => world.iter().map(|&d| m * d).collect(),
            };
            Sampled { cube, sampler, grid, rotated: m.is_some(), blend }
        })
        .collect();
    let gi = |x: i64, y: i64| (y + 1) as usize * gw + (x + 1) as usize;
    // The sky's depth is 1.0; an implementation's may land just below it (V-FUND does not promise
    // w / w = 1), so a compare that differs between the two accepts both drawn and not drawn.
    let compare = sky.pipeline.depth.map_or(CompareFunction::Always, |d| d.depth_compare);
    let (always, sometimes) = depth_passes(compare, scene.depth_clear, 1.0 - 1e-6);
    let mut clear = crate::pipeline::target::ColorTarget::try_new(1, 1, scene.format)?;
    clear.clear(scene.clear_color);
    let clear_code: [u8; 4] = clear.to_bytes().try_into().expect("one 8-bit texel");
    let snap = ulp_bits(p.sub_pixel_bits);
    let coord = ulp_bits(p.coord_bits);
    let mut out = Intervals::new(w, h);
    for y in 0..i64::from(h) {
        for x in 0..i64::from(w) {
            let i = (y as usize) * w as usize + x as usize;
            if !sometimes {
                out.set_exact(i, clear_code, clear_code, Class::Exact);
                continue;
            }
            let mut range: Option<Range4> = None;
            for sm in &samples {
                let at = |x: i64, y: i64| sm.grid[gi(x, y)];
                let r = at(x, y);
                let dx = at(x + 1, y) - r;
                let dy = at(x, y + 1) - r;
                let scale = r.abs().max_element();
                // Snapping moves the box's vertices, and with them the direction at this centre, by up
                // to `snap` pixels per axis; the interpolation's arithmetic (and a rotation's) adds its
                // relative error.
                let arithmetic = if sm.rotated { 6.0 } else { 4.0 };
                let e = (dx.abs().max_element() + dy.abs().max_element()) * snap + scale * coord * arithmetic;
                // Fine derivatives of either quad alignment, and coarse ones from the quad's other row
                // or column (Vulkan leaves both open).
                let mut dxs = Vec::with_capacity(6);
                let mut dys = Vec::with_capacity(6);
                for o in [-1, 0, 1] {
                    dxs.push((at(x, y + o), at(x + 1, y + o)));
                    dxs.push((at(x - 1, y + o), at(x, y + o)));
                    dys.push((at(x + o, y), at(x + o, y + 1)));
                    dys.push((at(x + o, y - 1), at(x + o, y)));
                }
                // Derivatives are differences along one snapped triangle's attribute plane: snapping
                // moves the plane with the vertices but hardly tilts it on the box's large triangles,
                // so their error is the arithmetic's, not twice the direction's. (Taken on the box's
                // planes, where the major component is 1.)
                let ed = coord * 8.0;
                let footprint = Footprint { r, e, dxs: &dxs, dys: &dys, ed };
                let Some(this) = lookup_range(sm.cube, &sm.sampler, p, &footprint) else {
                    range = None;
                    break;
                };
                range = Some(match (range, sm.blend) {
                    (Some(below), Some(blend)) => blend_range(blend, &below, &this),
                    _ => this,
                });
            }
            let Some(range) = range else {
                out.set_exact(i, [0; 4], [255; 4], Class::Unverifiable);
                continue;
            };
            let (lo, hi) = codes(&range, scene.format, p.code_slack);
            if always {
                out.set_exact(i, lo, hi, Class::Exact);
            } else {
                out.set_either(i, lo, hi, clear_code);
            }
        }
    }
    Ok(out)
}
