//! Quad-wise operations: derivatives and texture sampling, which look at a fragment's quad.

use naga::{DerivativeAxis as Axis, DerivativeControl as Ctrl};

use super::lanes::{as_i32, f, fmax, fmin, g};
use crate::backend::shader::interp::compile::{Code, Global, Kind, Level, Reg, SampleOp, LANES, R};
use crate::backend::shader::{Lod, SampledView, SamplerState};

pub(super) fn binding(code: &Code, global: u32) -> Option<(u32, u32)> {
    match code.globals.get(global as usize) {
        Some(&Global::Handle { group, binding }) => Some((group, binding)),
        _ => None,
    }
}

pub(super) fn derivative(out: &mut [Reg], lo: &[Reg], axis: Axis, ctrl: Ctrl, src: R, n: usize) {
    let coarse = ctrl == Ctrl::Coarse;
    for (c, o) in out.iter_mut().enumerate() {
        let x = g(lo, src.at(c as u32));
        for q in (0..n).step_by(4) {
            // A vertex-sized tail (never in fragment runs) repeats its last lane.
            let v = |i: usize| f(x[(q + i).min(n - 1)]);
            let (v0, v1, v2, v3) = (v(0), v(1), v(2), v(3));
            let dx = if coarse { [v1 - v0; 4] } else { [v1 - v0, v1 - v0, v3 - v2, v3 - v2] };
            let dy = if coarse { [v2 - v0; 4] } else { [v2 - v0, v3 - v1, v2 - v0, v3 - v1] };
            for i in 0..4.min(n - q) {
                o[q + i] = match axis {
                    Axis::X => dx[i],
                    Axis::Y => dy[i],
                    Axis::Width => dx[i].abs() + dy[i].abs(),
                }
                .to_bits();
            }
        }
    }
}

pub(super) fn sample(
    out: &mut [Reg],
    lo: &[Reg],
    s: &SampleOp,
    view: &dyn SampledView,
    sampler: &SamplerState,
    active: u128,
    n: usize,
) {
    let mut offset = [0i32; 3];
    if let Some(o) = s.offset {
        for (k, v) in offset.iter_mut().enumerate().take(o.comps as usize) {
            *v = g(lo, o.off as usize + k)[0] as i32;
        }
    }
    let ncoord = s.coord.comps.min(3) as usize;
    // Whole runs of quads at once where the view has a lane path for the sample.
    let plain = s.offset.is_none() && s.array.is_none() && s.depth_ref.is_none() && s.gather.is_none();
    if plain && !s.clamp_to_edge && ncoord == 3 && matches!(s.level, Level::Auto | Level::Bias(_)) {
        if let [o0, o1, o2, o3, ..] = out {
            let coords = [0, 1, 2].map(|k| &g(lo, (s.coord.off + k) as usize)[..n.min(LANES)]);
            let bias = match s.level {
                Level::Bias(b) => Some(&g(lo, b.off as usize)[..n.min(LANES)]),
                _ => None,
            };
            let mut regs = [&mut o0[..], &mut o1[..], &mut o2[..], &mut o3[..]];
            if view.sample_lanes(sampler, coords, bias, active, n, &mut regs) {
                return;
            }
        }
    }
    let edge = if s.clamp_to_edge { view.size(0) } else { [0; 3] };
    for q in (0..n).step_by(4) {
        if active >> q & 0xf == 0 {
            for o in out.iter_mut() {
                o[q..(q + 4).min(n)].fill(0);
            }
            continue;
        }
        let lane = |i: usize| (q + i).min(n - 1);
        let lanes4 = |r: R, k: u32| -> [f32; 4] { std::array::from_fn(|i| f(g(lo, (r.off + k) as usize)[lane(i)])) };
        let mut coords = [[0f32; 3]; 4];
        for k in 0..ncoord {
            let v = lanes4(s.coord, k as u32);
            for i in 0..4 {
                coords[i][k] = if s.clamp_to_edge {
                    // textureSampleBaseClampToEdge: within half a texel of level 0's edges.
                    let half = 0.5 / edge[k].max(1) as f32;
                    fmin(fmax(v[i], half), 1.0 - half)
                } else {
                    v[i]
                };
            }
        }
        let layers: [i32; 4] = match s.array {
            Some((r, k)) => std::array::from_fn(|i| as_i32(g(lo, r.off as usize)[lane(i)], k)),
            None => [0; 4],
        };
        let depth_ref = s.depth_ref.map(|d| lanes4(d, 0));
        let texels = if let Some(component) = s.gather {
            view.gather_quad(sampler, &coords, layers, component, offset, depth_ref)
        } else {
            let lod = match s.level {
                Level::Auto => Lod::Implicit { bias: [0.0; 4] },
                Level::Bias(b) => Lod::Implicit { bias: lanes4(b, 0) },
                Level::Zero => Lod::Level([0.0; 4]),
                Level::Exact(l, Kind::F) => Lod::Level(lanes4(l, 0)),
                Level::Exact(l, k) => {
                    Lod::Level(std::array::from_fn(|i| as_i32(g(lo, l.off as usize)[lane(i)], k) as f32))
                }
                Level::Grad(x, y) => {
                    let mut ddx = [[0f32; 3]; 4];
                    let mut ddy = [[0f32; 3]; 4];
                    for k in 0..x.comps.min(3) {
                        let (vx, vy) = (lanes4(x, k), lanes4(y, k));
                        for i in 0..4 {
                            ddx[i][k as usize] = vx[i];
                            ddy[i][k as usize] = vy[i];
                        }
                    }
                    Lod::Gradient { ddx, ddy }
                }
            };
            view.sample_quad(sampler, &coords, layers, lod, offset, depth_ref)
        };
        for (i, t) in texels.iter().enumerate().take(n - q) {
            for (o, &t) in out.iter_mut().zip(t) {
                o[q + i] = t.to_bits();
            }
        }
    }
}
