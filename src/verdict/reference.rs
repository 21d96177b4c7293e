//! The verdict's executor as it was before views ran band by band (docs/DESIGN.md §11.9): each
//! view's whole state at once, the sky's directions over the whole view, every draw's fragments in
//! one serial pass. Kept as the reference the banded executor is held to, interval for interval
//! and bit for bit, as the renderer keeps its scalar path (`tests/fuzz/verdict.rs` and the unit
//! tests compare them on random skies and objects). Per-pixel rules (fragments, lookups, writes)
//! are shared, not copied: what this guards is the banding, and the banded executor's reuse of a
//! fragment's interpolated neighbourhood along a row (here each is made afresh).

use glam::{DMat3, DVec3};

use super::cube::{lookup_range, Footprint};
use super::frame::{self, band_intervals, texel_hull, Ctx, RangeResources};
use super::geometry::Cover;
use super::hulls::Blocked;
use super::interval::I;
use super::lookup::Range4;
use super::precision::{ulp_bits, Precision};
use super::shade::{ObjectShading, ShadowRanges};
use super::sky::{blend_range, ray};
use super::state::{Cand, DrawWrite, Frag, BIG};
use super::Intervals;
use crate::cube::CubeFace;
use crate::error::Result;
use crate::frame::plan::{DrawInputs, DrawItem, FramePlan, ViewPlan};
use crate::pipeline::state::CullMode;
use crate::render::View;
use crate::scene::{LayerBlend, Scene};

/// One cube map of the sky (the sky's or a layer's) with its directions at the grid's points.
struct Sampled<'a> {
    cube: Blocked<'a>,
    sampler: crate::texture::sampler::Sampler,
    grid: Vec<DVec3>,
    rotated: bool,
    /// `None` for the sky itself.
    blend: Option<LayerBlend>,
}

/// Per pixel of a `w` x `h` view, the linear range of the sky's colour (its layers blended), or
/// `None` where a direction is too short to select a face.
fn sky_ranges(
    scene: &Scene,
    rotations: &[Option<glam::Mat3>],
    view: &View,
    w: u32,
    h: u32,
    p: &Precision,
) -> Vec<Option<Range4>> {
    let sky = scene.sky.as_ref().expect("a sky draw only where the scene has a sky");
    let m = view.sky_view_projection.as_dmat4();
    let rows = DMat3::from_cols(m.row(0).truncate(), m.row(1).truncate(), m.row(3).truncate()).transpose();
    let inv = rows.inverse();
    let (wf, hf) = (f64::from(w), f64::from(h));
    let (gw, gh) = (w as usize + 3, h as usize + 3);
    let mut world = vec![DVec3::ZERO; gw * gh];
    for gy in 0..gh {
        for gx in 0..gw {
            let (x, y) = (gx as f64 - 1.0 + 0.5, gy as f64 - 1.0 + 0.5);
            world[gy * gw + gx] = ray(&inv, x, y, wf, hf);
        }
    }
    let samples: Vec<Sampled> = std::iter::once((&sky.cube, sky.sampler, None))
        .chain(sky.layers.iter().map(|l| (&l.cube, l.sampler, Some(l.blend))))
        .zip(rotations)
        .map(|((cube, sampler, blend), rotation)| {
            let m = rotation.map(|m| m.as_dmat3());
            let grid = match m {
                None => world.clone(),
                Some(m) => world.iter().map(|&d| m * d).collect(),
            };
            Sampled { cube: Blocked::new(cube.as_ref()), sampler, grid, rotated: m.is_some(), blend }
        })
        .collect();
    let gi = |x: i64, y: i64| (y + 1) as usize * gw + (x + 1) as usize;
    let snap = ulp_bits(p.sub_pixel_bits);
    let coord = ulp_bits(p.coord_bits);
    (0..i64::from(h))
        .flat_map(|y| (0..i64::from(w)).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut range: Option<Range4> = None;
            for sm in &samples {
                let at = |x: i64, y: i64| sm.grid[gi(x, y)];
                let r = at(x, y);
                let dx = at(x + 1, y) - r;
                let dy = at(x, y + 1) - r;
                let scale = r.abs().max_element();
                let arithmetic = if sm.rotated { 6.0 } else { 4.0 };
                let e = (dx.abs().max_element() + dy.abs().max_element()) * snap + scale * coord * arithmetic;
                let around: [DVec3; 9] = std::array::from_fn(|i| at(x + i as i64 % 3 - 1, y + i as i64 / 3 - 1));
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
            range
        })
        .collect()
}

/// Runs one view's draws over the whole view; returns each pixel's candidates.
fn run_view(ctx: &Ctx, plan: &ViewPlan, res: &RangeResources) -> Vec<Vec<Cand>> {
    let scene = ctx.scene;
    let (w, h) = (plan.width, plan.height);
    let depth_only = plan.attachments.color.is_none();
    let (format, depth_format, clear) = Ctx::cleared(plan);
    let mut state: Vec<Vec<Cand>> = vec![vec![clear]; (w * h) as usize];
    let mut scratch = Vec::new();
    for d in &plan.draws {
        let pass = DrawWrite { format, pipeline: &d.pipeline };
        match d.id.item {
            DrawItem::Sky => {
                if d.pipeline.primitive.cull_mode == CullMode::Back {
                    continue;
                }
                let DrawInputs::Sky { rotations } = &d.inputs else { unreachable!("a sky draw has sky inputs") };
                let ranges = sky_ranges(scene, rotations, &plan.view, w, h, ctx.p);
                let depth = Ctx::sky_depth(depth_format);
                for (i, r) in ranges.iter().enumerate() {
                    let color = r.unwrap_or([I { lo: -BIG, hi: BIG }; 4]);
                    pass.apply(&mut state[i], &mut scratch, &Frag { color, depth, relaxed: false }, Cover::In);
                    for c in &mut state[i] {
                        c.applied = false;
                    }
                }
            }
            DrawItem::Object(oi) => {
                let ob = &scene.objects[oi];
                let geo = ctx.object_geometry(oi, plan, &d.pipeline);
                let blocked;
                let shading = if depth_only {
                    None
                } else {
                    let DrawInputs::Object { env } = &d.inputs else {
                        unreachable!("an object draw has object inputs")
                    };
                    let (env, env_rotation) = ctx.environment(env, res);
                    blocked = env.map(|(cube, sampler)| (Blocked::new(cube), sampler));
                    Some(ObjectShading {
                        material: &ob.material,
                        eye: plan.view.eye.as_dvec3(),
                        lights: &scene.lights,
                        shadows: &res.shadows,
                        ambient: scene.ambient,
                        env: blocked.as_ref().map(|(cube, sampler)| (cube as &dyn super::cube::CubeTexels, *sampler)),
                        env_rotation,
                        texture_hulls: super::tex2d::LevelHulls::new(
                            ob.material.texture.as_ref().map(|t| t.0.as_ref()),
                        ),
                    })
                };
                let mut touched = vec![false; (w * h) as usize];
                let mut inside = vec![false; (w * h) as usize];
                geo.each_fragment(0..h, |x, y, cover, ti| {
                    let i = (y * w + x) as usize;
                    touched[i] = true;
                    inside[i] |= geo.inside(ti, x, y);
                    let t = &geo.tris[ti];
                    let frag = ctx.fragment(t, &t.neighbourhood(x, y), shading.as_ref(), depth_format);
                    pass.apply(&mut state[i], &mut scratch, &frag, cover);
                });
                for i in 0..state.len() {
                    if touched[i] {
                        let (x, y) = (i as u32 % w, i as u32 / w);
                        if inside[i] && !geo.near_silhouette(x, y) && state[i].iter().any(|c| c.applied) {
                            state[i].retain(|c| c.applied);
                        }
                        for c in &mut state[i] {
                            c.applied = false;
                        }
                    }
                }
            }
        }
    }
    state
}

/// The reference's intervals of `plan`, a camera plan of `scene`, under `p`.
pub(crate) fn reference_intervals(scene: &Scene, plan: &FramePlan, p: &Precision) -> Result<Intervals> {
    frame::judgeable(scene)?;
    let ctx = Ctx::new(scene, p);
    let mut res = RangeResources {
        shadows: (0..scene.lights.len()).map(|_| None).collect(),
        envs: (0..scene.objects.len()).map(|_| None).collect(),
    };
    for sp in &plan.shadows {
        let mut faces: [Vec<I>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&sp.faces) {
            let st = run_view(&ctx, view, &res);
            faces[face.index()] = st.iter().map(|cs| cs.iter().fold(I::EMPTY, |a, c| a.hull(c.depth))).collect();
        }
        res.shadows[sp.light] = Some(ShadowRanges { center: sp.at.as_dvec3(), size: sp.size, faces });
    }
    let mut envs = Vec::new();
    for ep in &plan.environments {
        let mut faces: [Vec<Range4>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&ep.faces) {
            faces[face.index()] = run_view(&ctx, view, &res).iter().map(|cs| texel_hull(cs)).collect();
        }
        envs.push((ep.object, super::cube::RangeCube::new(ep.size, faces, ep.mip_levels, ep.faces[0].color_format())));
    }
    for (i, cube) in envs {
        res.envs[i] = Some(cube);
    }
    let view = &plan.views[0];
    Ok(band_intervals(&run_view(&ctx, view, &res), view.width, view.color_format(), p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verdict::Precision;

    /// The banded executor gives the reference's intervals, bit for bit, whatever its bands and
    /// groups: one-row bands one at a time, odd bands in small groups, and the defaults; on
    /// goldens that between them have every kind of draw and view (layered skies, one mipmapped
    /// and filtered trilinearly, a rotated sky, an odd size, point-light shadow cubes, dynamic
    /// environments, textured, lit and reflective objects, a float target, transparency).
    #[test]
    fn bands_give_the_references_intervals() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
        let mut judged = 0;
        for name in [
            "envmap/lit_specular",
            "sky/layered_clouds",
            "sky/layered_crossfade",
            "sky/rotated",
            "sky/odd_size",
            "shadows/two_lights",
            "envmap/dynamic_mipmapped",
            "envmap/textured_mipmapped",
            "sky/float16",
            "passes/transparent",
        ] {
            let path = root.join(format!("{name}.toml"));
            if !path.exists() {
                panic!("{} is gone: pick another golden with what it had", path.display());
            }
            let scene = Scene::load(&path).expect("a golden loads");
            let plan = scene.plan();
            // One profile: the bands decide where work is done, not what a profile allows.
            for p in [Precision::VULKAN_CORE] {
                let want = reference_intervals(&scene, &plan, &p).expect("judged");
                for (band, group) in [(1, 1), (5, 3), (frame::BAND, frame::GROUP)] {
                    let ctx = Ctx { band, group, ..Ctx::new(&scene, &p) };
                    let view = &plan.views[0];
                    let mut got = Intervals::new(view.width, 0, view.color_format());
                    frame::frame_bands_in(&ctx, &plan, |b| got.append(b)).expect("judged");
                    assert!(got.same_as(&want), "{name} under {}: bands of {band} rows, {group} at a time", p.name);
                }
            }
            judged += 1;
        }
        assert_eq!(judged, 10);
    }
}
