//! The oracle's frame plan run over sets of values (docs/DESIGN.md §11.6-§11.9): shadow cubes,
//! dynamic environments, then the camera's view, each view's draws in the plan's order with the
//! plan's pipeline state. Each pixel holds a few candidate states, a colour range in the target's
//! own values and a depth range; a fragment applies to each candidate by its coverage (surely,
//! or either way near a silhouette edge) and its depth test (passes, fails, or either where the
//! ranges overlap), blending over its inputs' box, and every write rounds either way into the
//! target's format.

use super::blend::blend_range;
use super::cube::{CubeTexels, RangeCube};
use super::formats::{decode, depth_either_way, depth_test, f32_dir, round_either_way, widen_lsb};
use super::geometry::{self, Cover, Vert, NV};
use super::interval::I;
use super::lookup::{hull, point, Range4, EMPTY};
use super::precision::{ulp_bits, Precision};
use super::shade::{ObjectShading, ShadowRanges};
use super::sky;
use super::{Bounds, Intervals};
use crate::cube::CubeFace;
use crate::error::{Error, Result};
use crate::frame::plan::{DrawInputs, DrawItem, Environment, FramePlan, LoadOp, ViewPlan};
use crate::pipeline::state::{CullMode, PipelineState};
use crate::pipeline::target::{DepthFormat, TextureFormat};
use crate::scene::Scene;

/// Beyond this a range is unbounded (an unverifiable lookup somewhere upstream).
const BIG: f64 = 1e30;
/// Candidates kept per pixel; more are merged into hulls (relaxed).
const MAX_CANDIDATES: usize = 8;

/// One state a pixel may be in.
#[derive(Clone, Debug, PartialEq)]
struct Cand {
    /// Colour in the target's own values (8-bit codes or float values).
    color: Range4,
    depth: I,
    /// Whether the current draw's coverage was taken on the way to this state.
    applied: bool,
    /// A hull of more than one outcome.
    relaxed: bool,
}

/// What a fragment brings to a pixel.
struct Frag {
    /// Linear colour (the shader's output).
    color: Range4,
    /// Depth as the attachment tests it.
    depth: I,
    relaxed: bool,
}

/// How one draw writes into its view: the target's format and the draw's pipeline state.
struct DrawWrite<'a> {
    format: TextureFormat,
    pipeline: &'a PipelineState,
}

impl DrawWrite<'_> {
    /// `frag` applied to every candidate of one pixel: covered or not (`Maybe`), passing its depth
    /// test or not, each outcome a candidate.
    fn apply(&self, cands: &mut Vec<Cand>, frag: &Frag, cover: Cover) {
        let mut out = Vec::with_capacity(cands.len() * 2);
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
        *cands = out;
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

/// What the views of a frame share: the shadow cubes' ranges (per light) and the dynamic
/// environments' (per object).
struct RangeResources {
    shadows: Vec<Option<ShadowRanges>>,
    envs: Vec<Option<RangeCube>>,
}

struct Ctx<'a> {
    scene: &'a Scene,
    p: &'a Precision,
}

impl Ctx<'_> {
    /// Runs one view's draws; returns each pixel's candidates.
    fn run_view(&self, plan: &ViewPlan, res: &RangeResources) -> Result<Vec<Vec<Cand>>> {
        let scene = self.scene;
        let (w, h) = (plan.width, plan.height);
        // A depth-only view's colour is a scratch nobody reads; its state is kept at zero.
        let depth_only = plan.attachments.color.is_none();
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
        let mut state: Vec<Vec<Cand>> =
            vec![vec![Cand { color: clear, depth: clear_depth, applied: false, relaxed: false }]; (w * h) as usize];
        let sub_pixel = ulp_bits(self.p.sub_pixel_bits);
        for d in &plan.draws {
            let pass = DrawWrite { format, pipeline: &d.pipeline };
            match d.id.item {
                DrawItem::Sky => {
                    // The box surrounds the eye and covers every pixel, unless the pipeline culls
                    // its inside (the plan flips the front face of mirrored views to keep it).
                    if d.pipeline.primitive.cull_mode == CullMode::Back {
                        continue;
                    }
                    let DrawInputs::Sky { rotations } = &d.inputs else { unreachable!("a sky draw has sky inputs") };
                    let ranges = sky::sky_ranges(scene, rotations, &plan.view, w, h, self.p);
                    // Depth 1.0, or just below it: V-FUND does not promise w / w = 1.
                    let depth = depth_either_way(depth_format, I { lo: 1.0 - 1e-6, hi: 1.0 });
                    for (i, r) in ranges.iter().enumerate() {
                        let color = r.unwrap_or([I { lo: -BIG, hi: BIG }; 4]);
                        pass.apply(&mut state[i], &Frag { color, depth, relaxed: false }, Cover::In);
                        for c in &mut state[i] {
                            c.applied = false;
                        }
                    }
                }
                DrawItem::Object(oi) => {
                    let ob = &scene.objects[oi];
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
                    let geo = geometry::setup(&verts, &ob.indices, &d.pipeline.primitive, w, h, sub_pixel);
                    let blocked;
                    let shading = if depth_only {
                        None
                    } else {
                        let DrawInputs::Object { env } = &d.inputs else {
                            unreachable!("an object draw has object inputs")
                        };
                        let (env, env_rotation): (Option<(&dyn CubeTexels, _)>, _) = match *env {
                            Environment::Dynamic { object, sampler } => {
                                let cube =
                                    res.envs[object].as_ref().expect("environments are judged before their views");
                                (Some((cube as &dyn CubeTexels, sampler)), None)
                            }
                            Environment::Sky { rotation, sampler } => {
                                let sky = scene.sky.as_ref().expect("the plan reflects a sky only when there is one");
                                let rows = rotation.map(|r| {
                                    let m = r.as_dmat3();
                                    [m.row(0), m.row(1), m.row(2)]
                                });
                                (Some((sky.cube.as_ref() as &dyn CubeTexels, sampler)), rows)
                            }
                            Environment::None => (None, None),
                        };
                        // Block hulls for this draw's lookups (built on first use).
                        blocked = env.map(|(cube, sampler)| (super::hulls::Blocked::new(cube), sampler));
                        Some(ObjectShading {
                            material: &ob.material,
                            eye: plan.view.eye.as_dvec3(),
                            lights: &scene.lights,
                            shadows: &res.shadows,
                            ambient: scene.ambient,
                            env: blocked.as_ref().map(|(cube, sampler)| (cube as &dyn CubeTexels, *sampler)),
                            env_rotation,
                            texture_hulls: super::tex2d::LevelHulls::new(
                                ob.material.texture.as_ref().map(|t| t.0.as_ref()),
                            ),
                        })
                    };
                    let mut touched = vec![false; (w * h) as usize];
                    let mut inside = vec![false; (w * h) as usize];
                    geo.each_fragment(|x, y, cover, ti| {
                        let i = (y * w + x) as usize;
                        touched[i] = true;
                        inside[i] |= geo.inside(ti, x, y);
                        let frag = self.fragment(&geo.tris[ti], x, y, shading.as_ref(), depth_format);
                        pass.apply(&mut state[i], &frag, cover);
                    });
                    // A centre inside the union of the draw's triangles and away from its silhouette
                    // is covered by one of them: the states that took no coverage go.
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
        Ok(state)
    }

    /// One triangle's fragment at pixel (x, y): its varyings within the snapping's reach, shaded.
    fn fragment(
        &self,
        t: &geometry::Tri,
        x: u32,
        y: u32,
        shading: Option<&ObjectShading>,
        depth_format: DepthFormat,
    ) -> Frag {
        let q =
            |dx: i32, dy: i32| glam::DVec2::new(f64::from(x) + 0.5 + f64::from(dx), f64::from(y) + 0.5 + f64::from(dy));
        let centre = t.sample(q(0, 0));
        let samples: [_; 9] = std::array::from_fn(|k| {
            let (dx, dy) = (k as i32 % 3 - 1, k as i32 / 3 - 1);
            if (dx, dy) == (0, 0) {
                (centre.var, centre.z)
            } else {
                let s = t.sample(q(dx, dy));
                (s.var, s.z)
            }
        });
        // Each vertex may move by delta per axis: to first order an attribute at the centre moves by
        // its screen gradient times that, weighted by the barycentrics' magnitudes; the factor 1.5
        // covers the second order on small triangles, and the hull of the vertices' values bounds
        // it wherever the snapped triangle covers the centre (perspective-correct weights are
        // convex combinations).
        let grad = |f: &dyn Fn(usize) -> f64| {
            let at = |k: usize| f(k);
            let gx = (at(5) - at(4)).abs().max((at(4) - at(3)).abs());
            let gy = (at(7) - at(4)).abs().max((at(4) - at(1)).abs());
            gx + gy
        };
        let move_by = 1.5 * t.delta * centre.spread;
        let zg = grad(&|k| samples[k].1);
        let z_mag = t.z.iter().fold(0.0f64, |a, z| a.max(z.abs()));
        let z = I::around(centre.z, move_by * zg + 4.0 * super::interval::ULP * z_mag).meet(t.z_hull.round(2.0));
        let depth = depth_either_way(depth_format, z);
        let Some(shading) = shading else {
            return Frag { color: [I::ZERO; 4], depth, relaxed: false };
        };
        let var: [I; NV] = std::array::from_fn(|k| {
            let g = grad(&|j| samples[j].0[k]);
            let mag = t.hull[k].mag();
            // The vertex stage's f32 transform and the interpolation's arithmetic: a few ULPs of
            // the attributes' magnitude.
            let arith = 16.0 * super::interval::ULP * mag;
            I::around(centre.var[k], move_by * g + arith).meet(t.hull[k].round(16.0))
        });
        let grid = samples.map(|s| s.0);
        let s = shading.shade(&var, &grid, self.p);
        Frag { color: s.color, depth, relaxed: s.relaxed }
    }
}

/// The intervals of `plan`, a camera plan of `scene`, under `p`: the plan's first view judged after
/// its shadows and environments.
pub(crate) fn frame_intervals(scene: &Scene, plan: &FramePlan, p: &Precision) -> Result<Intervals> {
    if scene.bake.is_some() {
        return Err(Error::Input {
            path: scene.path().to_path_buf(),
            message: "spec verdicts: the scene bakes a cube map; this version judges camera frames".into(),
        });
    }
    let ctx = Ctx { scene, p };
    let mut res = RangeResources { shadows: (0..scene.lights.len()).map(|_| None).collect(), envs: Vec::new() };
    res.envs = (0..scene.objects.len()).map(|_| None).collect();
    for sp in &plan.shadows {
        let mut faces: [Vec<I>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&sp.faces) {
            let st = ctx.run_view(view, &res)?;
            faces[face.index()] = st.iter().map(|cs| cs.iter().fold(I::EMPTY, |a, c| a.hull(c.depth))).collect();
        }
        res.shadows[sp.light] = Some(ShadowRanges { center: sp.at.as_dvec3(), size: sp.size, faces });
    }
    // Environments see the other objects with the sky as their environment, as the oracle renders
    // them (no recursion).
    let mut envs = Vec::new();
    for ep in &plan.environments {
        let mut faces: [Vec<Range4>; 6] = Default::default();
        for (face, view) in CubeFace::ALL.into_iter().zip(&ep.faces) {
            let st = ctx.run_view(view, &res)?;
            faces[face.index()] = st
                .iter()
                .map(|cs| {
                    let mut r = EMPTY;
                    for c in cs {
                        hull(&mut r, &c.color);
                    }
                    // Unbounded texels stay finite so that zero weights give zero, not NaN.
                    r.map(|ch| I { lo: ch.lo.max(-BIG), hi: ch.hi.min(BIG) })
                })
                .collect();
        }
        envs.push((ep.object, RangeCube::new(ep.size, faces, ep.mip_levels, ep.faces[0].color_format())));
    }
    for (i, cube) in envs {
        res.envs[i] = Some(cube);
    }
    let view = &plan.views[0];
    let state = ctx.run_view(view, &res)?;
    let format = view.color_format();
    let mut out = Intervals::new(view.width, view.height, format);
    let unorm = format.is_unorm();
    for (i, cands) in state.iter().enumerate() {
        if cands.iter().any(|c| c.color.iter().any(|ch| !(ch.lo > -BIG && ch.hi < BIG))) {
            out.set_unverifiable(i);
            continue;
        }
        let boxes: Vec<Bounds> = cands
            .iter()
            .map(|c| {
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
            })
            .collect();
        out.set(i, &boxes, cands.iter().any(|c| c.relaxed));
    }
    Ok(out)
}
