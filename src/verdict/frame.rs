//! The oracle's frame plan run over sets of values (docs/DESIGN.md §11.6-§11.9): shadow cubes,
//! dynamic environments, then the camera's view, each view's draws in the plan's order with the
//! plan's pipeline state, band by band (every draw over a band of rows, then the next band). Each
//! pixel holds a few candidate states (`state.rs`) that each fragment applies to.

use super::cube::{CubeTexels, RangeCube};
use super::formats::{depth_either_way, f32_dir, round_either_way};
use super::geometry::{self, Cover, Geometry, Vert, NV};
use super::hulls::Blocked;
use super::interval::I;
use super::lookup::{hull, point, Range4, EMPTY};
use super::precision::{ulp_bits, Precision};
use super::shade::{ObjectShading, ShadowRanges};
use super::sky::SkyDraw;
use super::state::{Cand, DrawWrite, Frag};
use super::state::{BIG, MAX_CANDIDATES};
use super::{Bounds, Intervals};
use crate::cube::CubeFace;
use crate::error::{Error, Result};
use crate::frame::plan::{DrawInputs, DrawItem, Environment, FramePlan, LoadOp, ViewPlan};
use crate::pipeline::state::{CullMode, PipelineState};
use crate::pipeline::target::{DepthFormat, TextureFormat};
use crate::scene::Scene;
use crate::texture::sampler::Sampler;

/// Rows of a band: a view runs band by band, every draw over a band before the next band, since
/// each pixel's states depend on its own fragments alone (and the sky's on one ring of
/// neighbours' directions). A band's states are all the judge holds of a view at a time.
pub(super) const BAND: u32 = 16;
/// Bands run in parallel at a time; their results are handed on in order between groups, so what
/// is kept at once is bounded by the group, not the view.
pub(super) const GROUP: usize = 16;

/// What the views of a frame share: the shadow cubes' ranges (per light) and the dynamic
/// environments' (per object).
pub(super) struct RangeResources {
    pub shadows: Vec<Option<ShadowRanges>>,
    pub envs: Vec<Option<RangeCube>>,
}

pub(super) struct Ctx<'a> {
    pub scene: &'a Scene,
    pub p: &'a Precision,
    /// Rows per band and bands per group ([`BAND`] and [`GROUP`]; tests vary them: the result
    /// must not depend on them).
    pub band: u32,
    pub group: usize,
}

impl<'a> Ctx<'a> {
    pub fn new(scene: &'a Scene, p: &'a Precision) -> Self {
        Self { scene, p, band: BAND, group: GROUP }
    }

    /// The first candidate of every pixel of `plan`'s view: its attachments' clears (or what
    /// `Load` finds), in the target's values.
    pub fn cleared(plan: &ViewPlan) -> (TextureFormat, DepthFormat, Cand) {
        // A depth-only view's colour is a scratch nobody reads; its state is kept at zero.
        let (format, color_load) = match plan.attachments.color {
            Some(c) => (c.format, c.ops.load),
            None => (TextureFormat::Rgba8Unorm, LoadOp::Load),
        };
        let depth_format = plan.attachments.depth.format;
        // `Load` of a texture nothing wrote: zeros (V-FUND: wgpu initialises every texture).
        let loaded = |op: LoadOp<f32>| match op {
            LoadOp::Clear(d) => d,
            LoadOp::Load => 0.0,
        };
        let clear = match color_load {
            LoadOp::Clear(c) => round_either_way(format, &point(c)),
            LoadOp::Load => point([0.0; 4]),
        };
        let clear_depth = depth_either_way(depth_format, I::point(f64::from(loaded(plan.attachments.depth.ops.load))));
        (format, depth_format, Cand { color: clear, depth: clear_depth, applied: false, relaxed: false })
    }

    /// The depth a sky draw brings: 1.0, or just below it (V-FUND does not promise w / w = 1).
    pub fn sky_depth(depth_format: DepthFormat) -> I {
        depth_either_way(depth_format, I { lo: 1.0 - 1e-6, hi: 1.0 })
    }

    /// An object draw's vertices through the plan's world and view-projection, in f64.
    pub fn object_geometry(&self, oi: usize, plan: &ViewPlan, pipeline: &PipelineState) -> Geometry {
        let ob = &self.scene.objects[oi];
        let world = ob.world.as_dmat4();
        let vp = plan.view.view_projection.as_dmat4();
        let nm = crate::render::normal_matrix(ob.world).as_dmat4();
        let verts: Vec<Vert> = ob
            .vertices
            .iter()
            .map(|v| {
                let wp = world * v.position.as_dvec3().extend(1.0);
                let n = nm.transform_vector3(v.normal.as_dvec3());
                let uv = v.uv.map(f64::from);
                Vert { clip: vp * wp, var: [wp.x, wp.y, wp.z, n.x, n.y, n.z, uv[0], uv[1]] }
            })
            .collect();
        geometry::setup(
            &verts,
            &ob.indices,
            &pipeline.primitive,
            plan.width,
            plan.height,
            ulp_bits(self.p.sub_pixel_bits),
        )
    }

    /// The environment an object draw reflects, as the plan resolved it: its cube's texels, the
    /// sampler, and the sky's world-to-sky rows.
    pub fn environment<'r>(
        &self,
        env: &Environment,
        res: &'r RangeResources,
    ) -> (Option<(&'r dyn CubeTexels, Sampler)>, Option<SkyRows>)
    where
        'a: 'r,
    {
        match *env {
            Environment::Dynamic { object, sampler } => {
                let cube = res.envs[object].as_ref().expect("environments are judged before their views");
                (Some((cube as &dyn CubeTexels, sampler)), None)
            }
            Environment::Sky { rotation, sampler } => {
                let sky = self.scene.sky.as_ref().expect("the plan reflects a sky only when there is one");
                let rows = rotation.map(|r| {
                    let m = r.as_dmat3();
                    [m.row(0), m.row(1), m.row(2)]
                });
                (Some((sky.cube.as_ref() as &dyn CubeTexels, sampler)), rows)
            }
            Environment::None => (None, None),
        }
    }

    /// Runs one view's draws band by band (every draw over a band, then the next band), bands in
    /// parallel; each band's candidates go through `finish` (given the band's first row), and
    /// what it makes is handed to `sink` in the bands' order.
    fn run_view<T: Send>(
        &self,
        plan: &ViewPlan,
        res: &RangeResources,
        finish: impl Fn(u32, &[Vec<Cand>]) -> T + Sync,
        mut sink: impl FnMut(T) + Send,
    ) {
        use rayon::prelude::*;
        let scene = self.scene;
        let (w, h) = (plan.width, plan.height);
        let depth_only = plan.attachments.color.is_none();
        let (format, depth_format, clear) = Self::cleared(plan);
        // What each draw's lookups read, owned here so that the draws below may borrow it: block
        // hulls of the environment an object reflects.
        let envs: Vec<Option<(Blocked, Sampler, Option<SkyRows>)>> = plan
            .draws
            .iter()
            .map(|d| match (&d.id.item, &d.inputs) {
                (DrawItem::Object(_), DrawInputs::Object { env }) if !depth_only => {
                    let (env, rotation) = self.environment(env, res);
                    env.map(|(cube, sampler)| (Blocked::new(cube), sampler, rotation))
                }
                (DrawItem::Object(_), _) if !depth_only => unreachable!("an object draw has object inputs"),
                _ => None,
            })
            .collect();
        let draws: Vec<(DrawWrite, Ready)> = plan
            .draws
            .iter()
            .zip(&envs)
            .filter_map(|(d, env)| {
                let pass = DrawWrite { format, pipeline: &d.pipeline };
                let ready = match d.id.item {
                    DrawItem::Sky => {
                        // The box surrounds the eye and covers every pixel, unless the pipeline
                        // culls its inside (the plan flips the front face of mirrored views to
                        // keep it).
                        if d.pipeline.primitive.cull_mode == CullMode::Back {
                            return None;
                        }
                        let DrawInputs::Sky { rotations } = &d.inputs else {
                            unreachable!("a sky draw has sky inputs")
                        };
                        Ready::Sky(
                            SkyDraw::new(scene, rotations, &plan.view, w, h, self.p),
                            Self::sky_depth(depth_format),
                        )
                    }
                    DrawItem::Object(oi) => {
                        let ob = &scene.objects[oi];
                        let shading = (!depth_only).then(|| ObjectShading {
                            material: &ob.material,
                            eye: plan.view.eye.as_dvec3(),
                            lights: &scene.lights,
                            shadows: &res.shadows,
                            ambient: scene.ambient,
                            env: env.as_ref().map(|(cube, sampler, _)| (cube as &dyn CubeTexels, *sampler)),
                            env_rotation: env.as_ref().and_then(|e| e.2),
                            texture_hulls: super::tex2d::LevelHulls::new(
                                ob.material.texture.as_ref().map(|t| t.0.as_ref()),
                            ),
                        });
                        Ready::Object(self.object_geometry(oi, plan, &d.pipeline), shading)
                    }
                };
                Some((pass, ready))
            })
            .collect();
        let starts: Vec<u32> = (0..h).step_by(self.band as usize).collect();
        // Worker scratch kept from band to band, one per band running at once: a band's per-pixel
        // candidate vectors keep their allocations (rayon's `map_init` makes one per split).
        let pool: std::sync::Mutex<Vec<Band>> = Default::default();
        // The sink takes a group's results in order while the next group's bands run beside it
        // (on 2 cores the sink alone left a worker idle for a tenth of the sky's verdict), so two
        // groups' results are held at most.
        let mut done: Vec<T> = Vec::new();
        for group in starts.chunks(self.group) {
            let (out, ()) = rayon::join(
                || {
                    // A task per band: rayon would otherwise split the group in two halves of
                    // bands once, and bands differ in cost (a face edge doubles a lookup), which
                    // left a worker idle for a fifth of a group on the 1080p sky.
                    group
                        .par_iter()
                        .with_max_len(1)
                        .map(|&y0| {
                            let mut band = pool.lock().ok().and_then(|mut p| p.pop()).unwrap_or_default();
                            let y1 = (y0 + self.band).min(h);
                            self.run_band(&draws, &clear, depth_format, &mut band, w, y0, y1);
                            let t = finish(y0, &band.cands[..(w * (y1 - y0)) as usize]);
                            if let Ok(mut p) = pool.lock() {
                                p.push(band);
                            }
                            t
                        })
                        .collect::<Vec<T>>()
                },
                || done.drain(..).for_each(&mut sink),
            );
            done = out;
        }
        done.into_iter().for_each(&mut sink);
    }

    /// Rows `y0..y1` of a `w`-wide view through every draw, into `band`'s candidates.
    #[allow(clippy::too_many_arguments)]
    fn run_band(
        &self,
        draws: &[(DrawWrite, Ready)],
        clear: &Cand,
        depth_format: DepthFormat,
        band: &mut Band,
        w: u32,
        y0: u32,
        y1: u32,
    ) {
        let n = (w * (y1 - y0)) as usize;
        let Band { cands, scratch, touched, inside, grids } = band;
        if cands.len() < n {
            cands.resize_with(n, Vec::new);
        }
        for c in &mut cands[..n] {
            c.clear();
            c.push(clear.clone());
        }
        let cands = &mut cands[..n];
        for (pass, ready) in draws {
            match ready {
                Ready::Sky(draw, depth) => {
                    let mut states = cands.iter_mut();
                    draw.rows(y0, y1, grids, |r| {
                        let state = states.next().expect("a state per pixel of the band");
                        let color = r.unwrap_or([I { lo: -BIG, hi: BIG }; 4]);
                        pass.apply(state, scratch, &Frag { color, depth: *depth, relaxed: false }, Cover::In);
                        for c in state.iter_mut() {
                            c.applied = false;
                        }
                    });
                }
                Ready::Object(geo, shading) => {
                    touched.clear();
                    touched.resize(n, false);
                    inside.clear();
                    inside.resize(n, false);
                    let mut around = geometry::Neighbourhoods::default();
                    geo.each_fragment(y0..y1, |x, y, cover, ti| {
                        let i = ((y - y0) * w + x) as usize;
                        touched[i] = true;
                        inside[i] |= geo.inside(ti, x, y);
                        let t = &geo.tris[ti];
                        let frag = self.fragment(t, around.of(ti, t, x, y), shading.as_ref(), depth_format);
                        pass.apply(&mut cands[i], scratch, &frag, cover);
                    });
                    // A centre inside the union of the draw's triangles and away from its
                    // silhouette is covered by one of them: the states that took no coverage go.
                    for (i, state) in cands.iter_mut().enumerate() {
                        if touched[i] {
                            let (x, y) = (i as u32 % w, y0 + i as u32 / w);
                            if inside[i] && !geo.near_silhouette(x, y) && state.iter().any(|c| c.applied) {
                                state.retain(|c| c.applied);
                            }
                            for c in state.iter_mut() {
                                c.applied = false;
                            }
                        }
                    }
                }
            }
        }
    }

    /// One triangle's fragment at pixel (x, y): its varyings within the snapping's reach, shaded.
    pub fn fragment(
        &self,
        t: &geometry::Tri,
        samples: &[geometry::Sample; 9],
        shading: Option<&ObjectShading>,
        depth_format: DepthFormat,
    ) -> Frag {
        let (z, var) = reach(t, samples);
        let depth = depth_either_way(depth_format, z);
        let Some(shading) = shading else {
            return Frag { color: [I::ZERO; 4], depth, relaxed: false };
        };
        let grid = samples.map(|s| s.var);
        let s = shading.shade(&var, &grid, self.p);
        Frag { color: s.color, depth, relaxed: s.relaxed }
    }
}

/// How far a fragment's depth and varyings may lie from their exact values at its centre
/// (`samples[4]`; docs/DESIGN.md §11.6). Each vertex may move by `t.delta` per axis: to first order
/// a value at the centre moves by its screen gradient times that, weighted by the barycentrics'
/// magnitudes (`spread`: 1 inside, more where a helper lane or the snapping extrapolates); the
/// factor 1.5 covers the second order on small triangles. The f32 arithmetic adds a few ULPs of
/// the magnitudes (4 for the depth's divide, 16 for the vertex transform and the interpolation),
/// and the hull of the vertices' values bounds it all wherever the snapped triangle covers the
/// centre (perspective-correct weights are convex combinations).
fn reach(t: &geometry::Tri, samples: &[geometry::Sample; 9]) -> (I, [I; NV]) {
    let centre = samples[4];
    let grad = |f: &dyn Fn(usize) -> f64| {
        let gx = (f(5) - f(4)).abs().max((f(4) - f(3)).abs());
        let gy = (f(7) - f(4)).abs().max((f(4) - f(1)).abs());
        gx + gy
    };
    let move_by = 1.5 * t.delta * centre.spread;
    let zg = grad(&|k| samples[k].z);
    let z_mag = t.z.iter().fold(0.0f64, |a, z| a.max(z.abs()));
    let z = I::around(centre.z, move_by * zg + 4.0 * super::interval::ULP * z_mag).meet(t.z_hull.round(2.0));
    let var = std::array::from_fn(|k| {
        let g = grad(&|j| samples[j].var[k]);
        let arith = 16.0 * super::interval::ULP * t.hull[k].mag();
        I::around(centre.var[k], move_by * g + arith).meet(t.hull[k].round(16.0))
    });
    (z, var)
}

/// A world-to-sky rotation by rows, as the shading reads it.
type SkyRows = [glam::DVec3; 3];

/// A draw made ready for its view's bands, built once per view.
enum Ready<'a> {
    /// The sky's lookups, and the depth it brings.
    Sky(SkyDraw<'a>, I),
    /// An object's triangles, and its shading (none in a depth-only view).
    Object(Geometry, Option<ObjectShading<'a>>),
}

/// One worker's state for a band, kept from one band to the next so that a pixel's candidates
/// are not allocated again for every band.
#[derive(Default)]
struct Band {
    cands: Vec<Vec<Cand>>,
    scratch: Vec<Cand>,
    touched: Vec<bool>,
    inside: Vec<bool>,
    grids: Vec<glam::DVec3>,
}

/// Refuses what the verdict does not judge (bake plans), naming the scene.
pub(crate) fn judgeable(scene: &Scene) -> Result<()> {
    if scene.bake.is_some() {
        return Err(Error::Input {
            path: scene.path().to_path_buf(),
            message: "spec verdicts: the scene bakes a cube map; this version judges camera frames".into(),
        });
    }
    Ok(())
}

/// The shadow cubes' and the dynamic environments' ranges of `plan`, judged view by view before
/// the camera's.
pub(super) fn resources(ctx: &Ctx, plan: &FramePlan) -> RangeResources {
    let scene = ctx.scene;
    let mut res = RangeResources {
        shadows: (0..scene.lights.len()).map(|_| None).collect(),
        envs: (0..scene.objects.len()).map(|_| None).collect(),
    };
    for sp in &plan.shadows {
        let mut faces: [Vec<I>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&sp.faces) {
            let out = &mut faces[face.index()];
            ctx.run_view(
                view,
                &res,
                |_, band| band.iter().map(|cs| cs.iter().fold(I::EMPTY, |a, c| a.hull(c.depth))).collect::<Vec<_>>(),
                |depths| out.extend(depths),
            );
        }
        res.shadows[sp.light] = Some(ShadowRanges { center: sp.at.as_dvec3(), size: sp.size, faces });
    }
    // Environments see the other objects with the sky as their environment, as the oracle renders
    // them (no recursion).
    let mut envs = Vec::new();
    for ep in &plan.environments {
        let mut faces: [Vec<Range4>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&ep.faces) {
            let out = &mut faces[face.index()];
            ctx.run_view(
                view,
                &res,
                |_, band| band.iter().map(|cs| texel_hull(cs)).collect::<Vec<_>>(),
                |texels| out.extend(texels),
            );
        }
        envs.push((ep.object, RangeCube::new(ep.size, faces, ep.mip_levels, ep.faces[0].color_format())));
    }
    for (i, cube) in envs {
        res.envs[i] = Some(cube);
    }
    res
}

/// An environment texel: the hull of its pixel's candidates' colours, kept finite so that zero
/// weights give zero, not NaN.
pub(super) fn texel_hull(cands: &[Cand]) -> Range4 {
    let mut r = EMPTY;
    for c in cands {
        hull(&mut r, &c.color);
    }
    r.map(|ch| I { lo: ch.lo.max(-BIG), hi: ch.hi.min(BIG) })
}

/// The intervals of `plan`, a camera plan of `scene`, under `p`: the plan's first view judged after
/// its shadows and environments, band by band; each band's intervals (`width` x its rows, top to
/// bottom) go to `sink` in order.
pub(crate) fn frame_bands(
    scene: &Scene,
    plan: &FramePlan,
    p: &Precision,
    sink: impl FnMut(Intervals) + Send,
) -> Result<()> {
    frame_bands_in(&Ctx::new(scene, p), plan, sink)
}

/// [`frame_bands`] with `ctx`'s bands.
pub(super) fn frame_bands_in(ctx: &Ctx, plan: &FramePlan, mut sink: impl FnMut(Intervals) + Send) -> Result<()> {
    let (scene, p) = (ctx.scene, ctx.p);
    judgeable(scene)?;
    let res = resources(ctx, plan);
    let view = &plan.views[0];
    let format = view.color_format();
    ctx.run_view(view, &res, |_, band| band_intervals(band, view.width, format, p), &mut sink);
    Ok(())
}

/// [`frame_bands`] collected into the whole frame's intervals.
pub(crate) fn frame_intervals(scene: &Scene, plan: &FramePlan, p: &Precision) -> Result<Intervals> {
    let view = &plan.views[0];
    let mut out = Intervals::new(view.width, 0, view.color_format());
    frame_bands(scene, plan, p, |band| out.append(band))?;
    Ok(out)
}

/// Rows of a `width`-wide view's final candidates as intervals in `format`'s values, widened by
/// the profile's code slack.
pub(super) fn band_intervals(state: &[Vec<Cand>], width: u32, format: TextureFormat, p: &Precision) -> Intervals {
    let mut out = Intervals::new(width, state.len() as u32 / width, format);
    let unorm = format.is_unorm();
    let mut boxes: Vec<Bounds> = Vec::with_capacity(MAX_CANDIDATES);
    for (i, cands) in state.iter().enumerate() {
        if cands.iter().any(|c| c.color.iter().any(|ch| !(ch.lo > -BIG && ch.hi < BIG))) {
            out.set_unverifiable(i);
            continue;
        }
        boxes.clear();
        boxes.extend(cands.iter().map(|c| {
            let mut lo = [0f32; 4];
            let mut hi = [0f32; 4];
            for ch in 0..4 {
                let [a, b] = c.color[ch].ends();
                if unorm {
                    let s = f64::from(p.code_slack);
                    lo[ch] = (a - s).clamp(0.0, 255.0) as f32;
                    hi[ch] = (b + s).clamp(0.0, 255.0) as f32;
                } else {
                    // The CTS's threshold as a linear value on float targets; f32 bounds
                    // rounded outward.
                    let s = f64::from(p.code_slack) / 255.0;
                    lo[ch] = f32_dir(a - s, false) as f32;
                    hi[ch] = f32_dir(b + s, true) as f32;
                }
            }
            (lo, hi)
        }));
        out.set(i, &boxes, cands.iter().any(|c| c.relaxed));
    }
    out
}

#[cfg(test)]
mod tests;
