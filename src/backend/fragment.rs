//! The fragment half of a draw (docs/DESIGN.md §13.4): bands of rows in parallel, rows of 2x2 quads
//! within a triangle, the fragment program over the quads' lanes (helpers included), depth tests,
//! blending and the colour writes under their masks.

use rayon::prelude::*;

use crate::backend::colour::{write_color, TargetFormat};
use crate::backend::coverage::row_span;
use crate::backend::depth::{clamp_depth, depth_bias, depth_tests, passes, quantize_depth};
use crate::backend::draw::{ColorAttachment, DepthAttachment, DrawInputs, FragmentSource, PipelineDraw};
use crate::backend::shader::Invocations;
use crate::backend::weights::{RunLanes, RUN};
use crate::backend::{formats, texture};
use crate::pipeline::encode::encode_lanes;
use crate::pipeline::setup::Triangle;
use crate::pipeline::shader::{ColorLanes, Varyings, MAX_BATCH_LANES};

/// Quads of one fragment run (a row of a triangle within a band, at most this many at a time).
const FRAGMENT_QUADS: usize = 32;

/// Per-band views of the attachments.
struct Band<'a> {
    y0: u32,
    colors: Vec<Option<(TargetFormat, &'a mut [u8])>>,
    depth: Option<(wgpu::TextureFormat, &'a mut [u8])>,
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn raster_bands<const N: usize>(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    triangles: &[(Triangle<[f32; N]>, usize, bool)],
    flats: &[u32],
    colors: &mut [Option<ColorAttachment<'_>>],
    depth: Option<&mut DepthAttachment<'_>>,
    (width, height, band_rows): (u32, u32, u32),
) where
    [f32; N]: Varyings,
{
    let rows = band_rows.max(2) & !1;
    let band_count = height.div_ceil(rows) as usize;
    let mut bands: Vec<Band<'_>> =
        (0..band_count).map(|b| Band { y0: b as u32 * rows, colors: Vec::new(), depth: None }).collect();
    for c in colors.iter_mut() {
        match c {
            Some(c) => {
                let t = TargetFormat::of(c.format, inputs.blend_constant);
                let mut chunks = c.bytes.chunks_mut(rows as usize * width as usize * t.bpp);
                for band in &mut bands {
                    band.colors.push(chunks.next().map(|ch| (t, ch)));
                }
            }
            None => bands.iter_mut().for_each(|b| b.colors.push(None)),
        }
    }
    if let Some(d) = depth {
        let bpp = formats::bytes_per_texel(d.format);
        let mut chunks = d.bytes.chunks_mut(rows as usize * width as usize * bpp);
        for band in &mut bands {
            band.depth = chunks.next().map(|ch| (d.format, ch));
        }
    }
    bands.into_par_iter().with_max_len(1).for_each(|mut band| {
        let y1 = (band.y0 + rows).min(height);
        let mut scratch = Scratch::default();
        for (tri, flat, front) in triangles {
            if tri.max_y < band.y0 || tri.min_y >= y1 {
                continue;
            }
            raster_triangle(p, inputs, tri, &flats[*flat..], *front, &mut band, (width, y1), &mut scratch);
        }
    });
}

/// Per-band buffers reused by every quad run.
#[derive(Default)]
struct Scratch {
    inv: Invocations,
    quads: Vec<(u32, u32, u8)>,
    lane: Box<RunLanes>,
    colour: Box<Encode>,
}

/// The lane encoder's input and output, kept: a run writes every lane it reads, so none is cleared.
struct Encode {
    colour: ColorLanes,
    codes: [[u8; 4]; MAX_BATCH_LANES],
}

impl Default for Encode {
    fn default() -> Self {
        Encode { colour: [[0.0; MAX_BATCH_LANES]; 4], codes: [[0; 4]; MAX_BATCH_LANES] }
    }
}

/// One triangle within one band: its quads row by row, left to right, up to [`FRAGMENT_QUADS`] at a
/// time.
#[allow(clippy::too_many_arguments)]
fn raster_triangle<const N: usize>(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    tri: &Triangle<[f32; N]>,
    flat: &[u32],
    front: bool,
    band: &mut Band<'_>,
    (width, y1): (u32, u32),
    scratch: &mut Scratch,
) where
    [f32; N]: Varyings,
{
    let qy0 = tri.min_y.max(band.y0) & !1;
    let qy1 = tri.max_y.min(y1 - 1);
    // The columns a pixel may cover: the triangle's bounds, within the target.
    let (lo, hi) = (i64::from(tri.min_x), i64::from(tri.max_x).min(i64::from(width) - 1));
    let span = |y: u32| {
        if y < tri.min_y || y > tri.max_y || y >= y1 {
            return None;
        }
        row_span(&tri.edges, i64::from(y), lo, hi)
    };
    // Quads gather across quad rows until a run is full: a run's fixed costs (the program's
    // set-up, each sampler's) are then shared by up to FRAGMENT_QUADS quads even where the rows are
    // short. Every lane's work is its own or its quad's, so the grouping changes no value.
    scratch.quads.clear();
    let mut qy = qy0;
    while qy <= qy1 {
        // Each row's covered pixels, then the quads over either row's span, left to right.
        let rows = [span(qy), span(qy + 1)];
        let first = rows.iter().flatten().map(|r| r.0).min();
        let last = rows.iter().flatten().map(|r| r.1).max();
        if let (Some(first), Some(last)) = (first, last) {
            let within = |row: usize, x: i64| rows[row].is_some_and(|(f, l)| f <= x && x <= l);
            let mut qx = first & !1;
            while qx <= last {
                let mask = u8::from(within(0, qx))
                    | u8::from(within(0, qx + 1)) << 1
                    | u8::from(within(1, qx)) << 2
                    | u8::from(within(1, qx + 1)) << 3;
                if mask != 0 {
                    scratch.quads.push((qx as u32, qy, mask));
                    if scratch.quads.len() == FRAGMENT_QUADS {
                        shade_quads(p, inputs, tri, flat, front, band, width, scratch);
                        scratch.quads.clear();
                    }
                }
                qx += 2;
            }
        }
        qy += 2;
    }
    if !scratch.quads.is_empty() {
        shade_quads(p, inputs, tri, flat, front, band, width, scratch);
    }
}

#[allow(clippy::too_many_arguments)]
fn shade_quads<const N: usize>(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    tri: &Triangle<[f32; N]>,
    flat: &[u32],
    front: bool,
    band: &mut Band<'_>,
    width: u32,
    scratch: &mut Scratch,
) where
    [f32; N]: Varyings,
{
    let (lo, hi) = inputs.depth_range;
    let depth_format = band.depth.as_ref().map(|d| d.0);
    let bias = if p.depth_bias.constant != 0 || p.depth_bias.slope_scale != 0.0 {
        depth_bias(tri, &p.depth_bias, depth_format)
    } else {
        0.0
    };
    // Each lane's weights and depth, once: mapped to the viewport's depth range and clamped to it. For
    // the default range 0..1 that is the oracle's clamp to [0, 1] to the bit (`0 + z * 1` is `z`,
    // but for -0, which clamps to 0 either way).
    // One closure per case, so that the lane loop over the depths has no branch in it.
    let Scratch { inv, quads, lane, colour } = scratch;
    let range = |z: f32| clamp_depth(lo + z * (hi - lo), lo, hi);
    let quantized = depth_format.filter(|f| {
        use wgpu::TextureFormat as T;
        matches!(f, T::Depth24Plus | T::Depth24PlusStencil8 | T::Depth16Unorm)
    });
    match quantized {
        None if bias == 0.0 => lane.compute(tri, quads, range),
        None => lane.compute(tri, quads, |z| range(z + bias)),
        Some(f) => lane.compute(tri, quads, |z| quantize_depth(f, range(if bias != 0.0 { z + bias } else { z }))),
    }
    // The early depth test where the fragment stage can neither write depth nor discard: then
    // testing first cannot be seen. Lanes that fail become helpers; quads left with none are dropped.
    let fragment_depth = p.fragment.is_some_and(|f| f.writes_depth);
    if let (Some((compare, _)), Some((format, bytes)), false) = (p.depth, band.depth.as_ref(), fragment_depth) {
        let bpp = formats::bytes_per_texel(*format);
        let float = *format == wgpu::TextureFormat::Depth32Float;
        // The stored depths of the covered lanes (others are not tested), then every lane's test in
        // one loop per compare function.
        let mut stored = [0.0f32; RUN];
        for (k, &(qx, qy, mask)) in quads.iter().enumerate().take(RUN / 4) {
            for row in 0..2 {
                let (bits, first) = (mask >> (2 * row) & 3, 4 * k + 2 * row);
                let idx = index(qx, qy, 2 * row, band.y0, width);
                if float && bits == 3 {
                    // Both lanes of the row: adjacent texels, read as one. depth32float's texel is
                    // its value's bits: `decode_depth` without its match.
                    let pair = &bytes[idx * 4..idx * 4 + 8];
                    stored[first] = f32::from_le_bytes([pair[0], pair[1], pair[2], pair[3]]);
                    stored[first + 1] = f32::from_le_bytes([pair[4], pair[5], pair[6], pair[7]]);
                    continue;
                }
                for i in 0..2 {
                    if bits & (1 << i) != 0 {
                        let texel = &bytes[(idx + i) * bpp..(idx + i) * bpp + bpp];
                        stored[first + i] = texture::decode_depth(*format, texel);
                    }
                }
            }
        }
        let mut pass = [false; RUN];
        depth_tests(compare, &lane.z, &stored, &mut pass, 4 * quads.len());
        let mut kept = 0;
        for k in 0..quads.len().min(RUN / 4) {
            let (qx, qy, mut mask) = quads[k];
            for i in 0..4 {
                if !pass[4 * k + i] {
                    mask &= !(1 << i);
                }
            }
            if mask != 0 {
                quads[kept] = (qx, qy, mask);
                if kept != k {
                    lane.move_quad(4 * k, 4 * kept);
                }
                kept += 1;
            }
        }
        quads.truncate(kept);
        lane.len = 4 * kept;
        if kept == 0 {
            return;
        }
    }
    let lanes = 4 * quads.len();

    // The fragment stage over the quads' lanes, helpers included.
    let Some(fs) = p.fragment else {
        write_lanes(p, inputs, quads, lane, None, band, width, colour);
        return;
    };
    inv.lanes = lanes;
    inv.discarded.clear();
    inv.inputs.resize(fs.inputs.len(), Vec::new());
    for (slot, (io, source)) in fs.inputs.iter().zip(&p.linkage.fragment_inputs).enumerate() {
        let n = io.components as usize;
        // Every value is written below, so a run of the same size keeps the buffer as it is
        // rather than clearing it first.
        let values = &mut inv.inputs[slot];
        values.resize(n * lanes, 0);
        match *source {
            FragmentSource::Varying { first, perspective } => {
                for c in 0..n {
                    let j = first + c;
                    let (v0, d1, d2) = (tri.v0.component(j), tri.dv1.component(j), tri.dv2.component(j));
                    let [w1, w2] = if perspective { &lane.w } else { &lane.b };
                    let out = &mut values[c * lanes..(c + 1) * lanes];
                    for ((out, &w1), &w2) in out.iter_mut().zip(&w1[..lanes]).zip(&w2[..lanes]) {
                        *out = (v0 + w1 * d1 + w2 * d2).to_bits();
                    }
                }
            }
            FragmentSource::Flat { first } => {
                for c in 0..n {
                    values[c * lanes..(c + 1) * lanes].fill(flat.get(first + c).copied().unwrap_or(0));
                }
            }
            FragmentSource::Position => {
                // One component at a time: the pixel centres per quad, then depth and 1 / w copied.
                for (c, out) in values.chunks_mut(lanes).enumerate().take(n.min(4)) {
                    match c {
                        0 | 1 => {
                            // A quad's first centre, and the next pixel's one more: exact, as a
                            // target is at most MAX_TARGET_DIMENSION (far below 2^23) wide and high.
                            const _: () = assert!(crate::pipeline::target::MAX_TARGET_DIMENSION < 1 << 23);
                            let (out, _) = out.as_chunks_mut::<4>();
                            for (q, &(qx, qy, _)) in out.iter_mut().zip(quads.iter()) {
                                let at = |p: u32| (p as i32 as f32 + 0.5).to_bits();
                                let centres = if c == 0 {
                                    let x = at(qx);
                                    let x1 = (f32::from_bits(x) + 1.0).to_bits();
                                    [x, x1, x, x1]
                                } else {
                                    let y = at(qy);
                                    let y1 = (f32::from_bits(y) + 1.0).to_bits();
                                    [y, y, y1, y1]
                                };
                                *q = centres;
                            }
                        }
                        2 => out.iter_mut().zip(&lane.z[..lanes]).for_each(|(v, z)| *v = z.to_bits()),
                        _ => out.iter_mut().zip(&lane.inv_w[..lanes]).for_each(|(v, w)| *v = w.to_bits()),
                    }
                }
            }
            FragmentSource::FrontFacing => values[..lanes].fill(u32::from(front)),
            FragmentSource::SampleIndex => values[..lanes].fill(0),
            FragmentSource::SampleMask => values[..lanes].fill(u32::MAX),
        }
    }
    fs.run(inv, inputs.resources);
    write_lanes(p, inputs, quads, lane, Some(&*inv), band, width, colour);
}

/// The writes: depth (tested late and lane by lane in quad order where the stage writes
/// `frag_depth`), then each target's blend and write for the lanes that passed. The lanes of a run are
/// distinct pixels, so writing target by target changes no byte.
#[allow(clippy::too_many_arguments)]
fn write_lanes(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    quads: &[(u32, u32, u8)],
    lane: &RunLanes,
    shaded: Option<&Invocations>,
    band: &mut Band<'_>,
    width: u32,
    encode: &mut Encode,
) {
    // A run is at most `RUN` (128) lanes, a bit each below.
    let lanes = lane.len.min(RUN);
    let fragment_depth = p.fragment.is_some_and(|f| f.writes_depth);
    let discards = p.fragment.is_some_and(|f| f.may_discard);
    let depth_output = p.linkage.depth_output.and_then(|slot| shaded.and_then(|s| s.outputs.get(slot)));
    // Which lanes write their colour, per quad (bit i for its lane i): covered, not discarded, past
    // the late depth test.
    let mut written = [0u8; RUN / 4];
    let discarded = shaded.filter(|_| discards).map(|s| &s.discarded[..]);
    // `depth_output` is Some exactly where the stage writes frag_depth (both come from its outputs).
    if !fragment_depth {
        // No late test and no frag_depth: a lane writes where it is covered and not discarded, its
        // depth as computed (and tested early).
        for (k, &(_, _, mask)) in quads.iter().enumerate().take(RUN / 4) {
            let gone = discarded
                .map_or(0, |d| (0..4).fold(0, |g, i| g | u8::from(d.get(4 * k + i).copied().unwrap_or(false)) << i));
            written[k] = mask & !gone;
        }
        if let (Some((_, true)), Some((format, bytes))) = (p.depth, band.depth.as_mut()) {
            write_depths(quads, &written, &lane.z, *format, bytes, band.y0, width);
        }
    } else {
        late_depth(p, inputs, quads, lane, (depth_output, discarded), band, width, &mut written);
    }
    let Some(shaded) = shaded else { return };
    for &(slot, location) in &p.linkage.color_outputs {
        let Some(Some((blend, mask))) = p.targets.get(location as usize) else { continue };
        let Some(Some((t, bytes))) = band.colors.get_mut(location as usize) else { continue };
        let Some(out) = shaded.outputs.get(slot) else { continue };
        // Unblended 8-bit RGBA written whole: every lane's codes at once by the oracle's lane
        // encoder (`pipeline::encode`: `write_color`'s clamp and codes for these formats).
        let srgb = match t.format {
            wgpu::TextureFormat::Rgba8UnormSrgb => Some(true),
            wgpu::TextureFormat::Rgba8Unorm => Some(false),
            _ => None,
        };
        if let Some(srgb) = srgb.filter(|_| blend.is_none() && *mask == wgpu::ColorWrites::ALL) {
            if lanes <= MAX_BATCH_LANES && out.len() >= 4 * lanes {
                // The encoder reads lanes up to a multiple of 16; those past `lanes` hold an
                // earlier run's values, and their codes are not written.
                let Encode { colour, codes } = encode;
                for (c, channel) in colour.iter_mut().enumerate() {
                    for (v, &b) in channel.iter_mut().zip(&out[c * lanes..(c + 1) * lanes]) {
                        *v = f32::from_bits(b);
                    }
                }
                encode_lanes(colour, lanes, srgb, codes, crate::simd::level());
                // A quad row's two lanes are adjacent texels: written as one where both write.
                for (k, (&(qx, qy, _), &w)) in quads.iter().zip(&written).enumerate() {
                    for row in 0..2 {
                        let (bits, first) = (w >> (2 * row) & 3, 4 * k + 2 * row);
                        let idx = index(qx, qy, 2 * row, band.y0, width);
                        match bits {
                            0 => {}
                            3 => bytes[idx * 4..idx * 4 + 8].copy_from_slice(codes[first..first + 2].as_flattened()),
                            _ => {
                                let i = usize::from(bits == 2);
                                bytes[(idx + i) * 4..(idx + i) * 4 + 4].copy_from_slice(&codes[first + i]);
                            }
                        }
                    }
                }
                continue;
            }
        }
        let bpp = t.bpp;
        for (k, (&(qx, qy, _), &w)) in quads.iter().zip(&written).enumerate() {
            for i in 0..4 {
                let l = 4 * k + i;
                if w & (1 << i) == 0 {
                    continue;
                }
                let idx = index(qx, qy, i, band.y0, width);
                let texel = &mut bytes[idx * bpp..idx * bpp + bpp];
                let value: [u32; 4] = std::array::from_fn(|c| out.get(c * lanes + l).copied().unwrap_or(0));
                write_color(*t, texel, value, *blend, *mask);
            }
        }
    }
}

/// `write_lanes`' depth pass where the stage writes `frag_depth`: lane by lane in quad order, the
/// depth (`write_lanes`' `depth_output`) clamped and quantised, tested late, then written; lanes
/// `discarded` are skipped; `written` gets the lanes that pass.
#[allow(clippy::too_many_arguments)]
fn late_depth(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    quads: &[(u32, u32, u8)],
    lane: &RunLanes,
    (depth_output, discarded): (Option<&Vec<u32>>, Option<&[bool]>),
    band: &mut Band<'_>,
    width: u32,
    written: &mut [u8; RUN / 4],
) {
    let (lo, hi) = inputs.depth_range;
    let depth_format = band.depth.as_ref().map(|d| d.0);
    let fragment_depth = p.fragment.is_some_and(|f| f.writes_depth);
    let depth_bpp = depth_format.map_or(0, formats::bytes_per_texel);
    for (k, &(qx, qy, mask)) in quads.iter().enumerate().take(RUN / 4) {
        for i in 0..4 {
            let l = 4 * k + i;
            if mask & (1 << i) == 0 || discarded.is_some_and(|d| d.get(l).copied().unwrap_or(false)) {
                continue;
            }
            let idx = index(qx, qy, i, band.y0, width);
            let mut z = lane.z[l];
            if let Some(d) = depth_output {
                // frag_depth is clamped to the viewport's depth range (Vulkan's depth clamp on
                // fragment depth), then stored in the attachment's format.
                let v = d.get(l).map_or(z, |&b| f32::from_bits(b));
                z = clamp_depth(v, lo, hi);
                if let Some(f) = depth_format {
                    z = quantize_depth(f, z);
                }
            }
            if let (Some((compare, write)), Some((format, bytes))) = (p.depth, band.depth.as_mut()) {
                let bpp = depth_bpp;
                let at = &mut bytes[idx * bpp..idx * bpp + bpp];
                if fragment_depth && !passes(compare, z, texture::decode_depth(*format, at)) {
                    continue;
                }
                if write {
                    match format {
                        // `encode_depth`'s depth32float arm without its match.
                        wgpu::TextureFormat::Depth32Float => at.copy_from_slice(&z.to_le_bytes()),
                        _ => texture::encode_depth(*format, z, at),
                    }
                }
            }
            written[k] |= 1 << i;
        }
    }
}

/// The depths of the lanes `written` marks, into the attachment: depth32float a quad row at a time
/// where both of its lanes write (its texel is the value's bits), other formats by `encode_depth`.
fn write_depths(
    quads: &[(u32, u32, u8)],
    written: &[u8; RUN / 4],
    z: &[f32; RUN],
    format: wgpu::TextureFormat,
    bytes: &mut [u8],
    y0: u32,
    width: u32,
) {
    let bpp = formats::bytes_per_texel(format);
    for (k, (&(qx, qy, _), &w)) in quads.iter().zip(written).enumerate() {
        for row in 0..2 {
            let (bits, first) = (w >> (2 * row) & 3, 4 * k + 2 * row);
            let idx = index(qx, qy, 2 * row, y0, width);
            if bits == 3 && format == wgpu::TextureFormat::Depth32Float {
                let pair = [z[first].to_le_bytes(), z[first + 1].to_le_bytes()];
                bytes[idx * 4..idx * 4 + 8].copy_from_slice(pair.as_flattened());
                continue;
            }
            for i in 0..2 {
                if bits & (1 << i) != 0 {
                    let at = &mut bytes[(idx + i) * bpp..(idx + i + 1) * bpp];
                    texture::encode_depth(format, z[first + i], at);
                }
            }
        }
    }
}

/// Pixel `i` of the quad at (qx, qy) as an index into a band starting at row `y0`.
#[inline]
fn index(qx: u32, qy: u32, i: usize, y0: u32, width: u32) -> usize {
    ((qy + (i as u32 >> 1) - y0) * width + qx + (i as u32 & 1)) as usize
}
