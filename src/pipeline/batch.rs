//! Shading a row of quads of one triangle together (docs/DESIGN.md §7): their barycentrics held as
//! lanes, depth and the perspective-correct weights as lane loops, the early depth test, the
//! varyings' plane as lane loops, the shader's batch, and the colour and depth writes.

use glam::Vec4;

use crate::math::i64_to_f32;
use crate::pipeline::encode::{clamp_unorm, encode_lanes};
use crate::pipeline::setup::{Edge, Triangle};
use crate::pipeline::shader::{
    quad_from_lanes, store_quad, ColorLanes, Quad, Shader, VaryingLanes, Varyings, MAX_LANE_COMPONENTS,
};
use crate::pipeline::state::{CompareFunction, PipelineState};
use crate::pipeline::stats::PipelineStatistics;
use crate::pipeline::target::{ColorBand, DepthFormat, TextureFormat};

/// One band of the targets (a row of tiles).
pub(super) struct Band<'b> {
    pub(super) color: ColorBand<'b>,
    pub(super) depth: Option<&'b mut [f32]>,
    /// In place of `depth` in a pass that only tests depth: the value of a deferred clear, which
    /// every texel holds.
    pub(super) depth_clear: Option<f32>,
    pub(super) width: u32,
    pub(super) y0: u32,
    pub(super) format: TextureFormat,
    pub(super) depth_format: DepthFormat,
}

/// Quads shaded together, at most a 64-pixel tile row's worth.
pub(super) const BATCH: usize = crate::pipeline::shader::MAX_BATCH_QUADS;

/// Covered quads of one row of one triangle, waiting to be depth-tested and shaded together: their
/// barycentrics in structure-of-arrays form, so the per-lane arithmetic of the scalar path (depth,
/// perspective correction) runs as loops over lanes that vectorise (docs/DESIGN.md §7).
pub(super) struct Batch<V> {
    len: usize,
    qx: [u32; BATCH],
    covered: [u8; BATCH],
    /// Whether a quad pushed since the last flush has a lane uncovered.
    partial: bool,
    /// The runs of quads side by side pushed since the last flush: each one's first quad and the
    /// edge values at its lane 0; a lane's edge values are those plus its offsets in the run
    /// (helpers included, for their varyings).
    runs: [(usize, [i64; 3]); BATCH],
    n_runs: usize,
    /// The triangle's `1 / area`: `e * inv_area` are the screen-space barycentrics.
    inv_area: f32,
    /// Each lane's edge values in a run of whole quads, relative to the run's first lane, and the
    /// edges' (a, b) they were computed for.
    run_offsets: [[i64; MAX_LANES]; 3],
    run_edges: [(i64, i64); 3],
    /// How many lanes of `run_offsets` hold those edges' offsets.
    run_valid: usize,
    quads: [Quad<V>; BATCH],
    // Scratch of `flush`, kept here so that a flush does not clear kilobytes of stack each time.
    depth: [f32; MAX_LANES],
    w: [[f32; MAX_LANES]; 2],
    /// The perspective weights of the lanes that pass, in shading order.
    c: [[f32; MAX_LANES]; 2],
    lanes: VaryingLanes,
    out: [[Vec4; 4]; BATCH],
    colours: ColorLanes,
    codes: [[u8; 4]; MAX_LANES],
}

const MAX_LANES: usize = 4 * BATCH;

impl<V: Varyings> Batch<V> {
    /// An empty batch; `filler` stands in for the varyings of the slots not yet used.
    pub(super) fn new(filler: V) -> Self {
        let empty = Quad { x: 0, y: 0, live: 0, varyings: [filler; 4], depth: [0.0; 4] };
        Self {
            len: 0,
            qx: [0; BATCH],
            covered: [0; BATCH],
            partial: false,
            runs: [(0, [0; 3]); BATCH],
            n_runs: 0,
            inv_area: 0.0,
            run_offsets: [[0; MAX_LANES]; 3],
            run_edges: [(0, 0); 3],
            run_valid: 0,
            quads: [empty; BATCH],
            depth: [0.0; MAX_LANES],
            w: [[0.0; MAX_LANES]; 2],
            c: [[0.0; MAX_LANES]; 2],
            lanes: [[0.0; MAX_LANES]; MAX_LANE_COMPONENTS],
            out: [[Vec4::ZERO; 4]; BATCH],
            colours: [[0.0; MAX_LANES]; 4],
            codes: [[0; 4]; MAX_LANES],
        }
    }

    /// How many more quads it takes.
    pub(super) fn room(&self) -> usize {
        BATCH - self.len
    }

    /// The first `lanes` lanes' offsets of a run for these edges (computed as far as asked: a
    /// small triangle's runs are short).
    fn run_offsets_for(&mut self, edges: &[Edge; 3], lanes: usize) {
        let ab = edges.map(|e| (e.a, e.b));
        if self.run_edges != ab {
            self.run_edges = ab;
            self.run_valid = 0;
        }
        if self.run_valid < lanes {
            for (offsets, (a, b)) in self.run_offsets.iter_mut().zip(ab) {
                for (k, o) in offsets.iter_mut().enumerate().take(lanes).skip(self.run_valid) {
                    // Lane i of quad q sits at (2q + (i & 1), i >> 1) from the run's first pixel.
                    *o = (2 * (k as i64 >> 2) + (k as i64 & 1)) * a + ((k as i64 >> 1) & 1) * b;
                }
            }
            self.run_valid = lanes;
        }
    }

    /// The coverage of `count` (at most [`BATCH`]) quads side by side, lane 0 of the first at edge
    /// values `base`, as lane loops: each quad's mask into `masks` (lane i at bit i), lanes past
    /// the tile cleared (the second row unless `second_row`, the last quad's second column when
    /// `cut_col`), no edge tested when the triangle covers the whole tile (`full`). Returns the
    /// first and last quads that cover a pixel.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn span_coverage(
        &mut self,
        count: usize,
        base: [i64; 3],
        edges: &[Edge; 3],
        full: bool,
        second_row: bool,
        cut_col: bool,
        masks: &mut [u8; BATCH],
    ) -> Option<(usize, usize)> {
        debug_assert!((1..=BATCH).contains(&count));
        if full {
            masks[..count].fill(0b1111);
        } else {
            self.run_offsets_for(edges, 4 * count);
            let mut inside = [0u8; MAX_LANES];
            let thresholds = edges.map(|e| e.threshold);
            crate::simd::dispatch!(cover_lanes(&self.run_offsets, base, thresholds, 4 * count, &mut inside));
            for (q, mask) in masks[..count].iter_mut().enumerate() {
                // Four 0-or-1 bytes to four bits: byte i (bit 8i) moves to bit 24 + i, and no two
                // of the sixteen partial products meet.
                let bytes =
                    u32::from_le_bytes([inside[4 * q], inside[4 * q + 1], inside[4 * q + 2], inside[4 * q + 3]]);
                *mask = (bytes.wrapping_mul(0x0102_0408) >> 24) as u8 & 0b1111;
            }
        }
        if !second_row {
            masks[..count].iter_mut().for_each(|m| *m &= 0b0011);
        }
        if cut_col {
            masks[count - 1] &= 0b0101;
        }
        let first = masks[..count].iter().position(|&m| m != 0)?;
        let last = masks[..count].iter().rposition(|&m| m != 0)?;
        Some((first, last))
    }

    /// [`push_run`](Self::push_run) of quads with these coverage masks (dropped at the flush when
    /// 0).
    pub(super) fn push_masked(&mut self, qx: u32, base: [i64; 3], edges: &[Edge; 3], inv_area: f32, masks: &[u8]) {
        let start = self.len;
        self.push_run(qx, masks.len(), base, edges, inv_area);
        self.covered[start..start + masks.len()].copy_from_slice(masks);
        self.partial |= masks.iter().any(|&m| m != 0b1111);
    }

    /// Adds `count` (at most [`room`](Self::room)) whole covered quads side by side from column `qx`,
    /// `base` the edge values at the first one's lane 0: a run, whose lanes' values the flush adds
    /// up from `base` and the offsets.
    pub(super) fn push_run(&mut self, qx: u32, count: usize, base: [i64; 3], edges: &[Edge; 3], inv_area: f32) {
        self.run_offsets_for(edges, 4 * count);
        debug_assert!(count > 0 && self.len + count <= BATCH);
        self.runs[self.n_runs] = (self.len, base);
        self.n_runs += 1;
        for (q, x) in self.qx[self.len..self.len + count].iter_mut().enumerate() {
            *x = qx + 2 * q as u32;
        }
        self.covered[self.len..self.len + count].fill(0b1111);
        self.inv_area = inv_area;
        self.len += count;
    }

    /// Depth-tests, shades and writes the waiting quads (of row `qy`).
    pub(super) fn flush<S: Shader<Varyings = V>>(
        &mut self,
        tri: &Triangle<V>,
        qy: u32,
        pipeline: &PipelineState,
        shader: &S,
        band: &mut Band<'_>,
        stats: &mut PipelineStatistics,
    ) {
        if self.len == 0 {
            return;
        }
        // All of it compiled for the level: its lane loops, and its bookkeeping (POPCNT).
        let level = crate::simd::level();
        crate::simd::dispatch!(@ level, self.flush_at(level, tri, qy, pipeline, shader, band, stats));
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn flush_at<S: Shader<Varyings = V>>(
        &mut self,
        level: crate::simd::Level,
        tri: &Triangle<V>,
        qy: u32,
        pipeline: &PipelineState,
        shader: &S,
        band: &mut Band<'_>,
        stats: &mut PipelineStatistics,
    ) {
        let n_lanes = 4 * self.len;
        let Self {
            len,
            qx: qxs,
            covered: coverage,
            partial,
            runs,
            n_runs,
            run_offsets,
            inv_area,
            quads: slots,
            depth,
            w,
            c,
            lanes,
            out,
            colours,
            codes,
            ..
        } = self;
        let [w1, w2] = w;
        let runs = &runs[..std::mem::take(n_runs)];
        crate::simd::dispatch!(@ level, lane_setup(tri, runs, *len, run_offsets, *inv_area, depth, w1, w2));
        // A unorm depth attachment tests and stores the fragment's depth as its own code.
        let has_depth = band.depth.is_some() || band.depth_clear.is_some();
        if band.depth_format != DepthFormat::Depth32Float && has_depth {
            depth[..n_lanes].iter_mut().for_each(|z| *z = band.depth_format.quantize(*z));
        }
        let [c1, c2] = c;
        // Early depth test (the shader cannot change depth, so testing first is invisible): the
        // stored depths gathered as lanes, then one comparison loop per compare function.
        let mut pass = [true; MAX_LANES];
        if let (Some(ds), Some(value)) = (pipeline.depth, band.depth_clear) {
            let stored = [value; MAX_LANES];
            crate::simd::dispatch!(@ level, depth_lanes(ds.depth_compare, depth, &stored, n_lanes, &mut pass));
        } else if let (Some(ds), Some(buf)) = (pipeline.depth, band.depth.as_deref()) {
            let mut stored = [0f32; MAX_LANES];
            for q in 0..*len {
                let row0 = ((qy - band.y0) * band.width + qxs[q]) as usize;
                let row1 = row0 + band.width as usize;
                if row1 + 1 < buf.len() {
                    stored[4 * q..4 * q + 2].copy_from_slice(&buf[row0..row0 + 2]);
                    stored[4 * q + 2..4 * q + 4].copy_from_slice(&buf[row1..row1 + 2]);
                } else {
                    // The quad's second row and column may lie past the band: uncovered lanes.
                    for (i, idx) in [row0, row0 + 1, row1, row1 + 1].into_iter().enumerate() {
                        stored[4 * q + i] = buf.get(idx).copied().unwrap_or(0.0);
                    }
                }
            }
            crate::simd::dispatch!(@ level, depth_lanes(ds.depth_compare, depth, &stored, n_lanes, &mut pass));
        }
        let mut shaded = 0;
        let mut first_drop = None;
        // Every lane covered and passing (a sky, a covered tile's quads in front): no quad to drop,
        // every quad live, the statistics counted at once.
        // (A fold, not `all`: it vectorises, where `all`'s early exit runs a lane at a time.)
        let all_live = !std::mem::take(partial) && pass[..n_lanes].iter().fold(true, |all, &p| all & p);
        if all_live {
            stats.fragments_rasterized += n_lanes as u64;
            stats.depth_passed += n_lanes as u64;
            for (q, slot) in slots[..*len].iter_mut().enumerate() {
                (slot.x, slot.y, slot.live) = (qxs[q], qy, 0b1111);
                slot.depth.copy_from_slice(&depth[4 * q..4 * q + 4]);
            }
            shaded = *len;
        }
        for q in 0..if all_live { 0 } else { *len } {
            let (qx, covered) = (qxs[q], coverage[q]);
            stats.fragments_rasterized += covered.count_ones() as u64;
            let z: [f32; 4] = std::array::from_fn(|i| depth[4 * q + i]);
            let passing = (0..4).fold(0u8, |m, i| m | (u8::from(pass[4 * q + i]) << i));
            let live = covered & passing;
            let passed = live.count_ones() as u64;
            stats.depth_passed += passed;
            stats.depth_failed += covered.count_ones() as u64 - passed;
            if live == 0 {
                first_drop.get_or_insert(shaded);
                continue;
            }
            if first_drop.is_some() {
                // A quad before was dropped: this one's weights move down to its shading slot.
                c1[4 * shaded..4 * shaded + 4].copy_from_slice(&w1[4 * q..4 * q + 4]);
                c2[4 * shaded..4 * shaded + 4].copy_from_slice(&w2[4 * q..4 * q + 4]);
            }
            let varyings = slots[shaded].varyings;
            slots[shaded] = Quad { x: qx, y: qy, live, varyings, depth: z };
            shaded += 1;
        }
        *len = 0;
        if shaded == 0 {
            return;
        }
        // The varyings' plane, `v0 + p1 * dv1 + p2 * dv2` per component, as lane loops (the same
        // operations as `Varyings::interpolate`, in its order).
        let n = 4 * shaded;
        // Until the first dropped quad the weights are in place in w; after it they were moved to c.
        let (c1, c2): (&[f32; MAX_LANES], &[f32; MAX_LANES]) = match first_drop {
            Some(d) => {
                c1[..4 * d].copy_from_slice(&w1[..4 * d]);
                c2[..4 * d].copy_from_slice(&w2[..4 * d]);
                (c1, c2)
            }
            None => (w1, w2),
        };
        if V::COMPONENTS <= MAX_LANE_COMPONENTS {
            for (j, lane) in lanes.iter_mut().enumerate().take(V::COMPONENTS) {
                let (v0, d1, d2) = (tri.v0.component(j), tri.dv1.component(j), tri.dv2.component(j));
                crate::simd::dispatch!(@ level, plane_lanes(v0, d1, d2, c1, c2, n, lane));
            }
            if !S::READS_LANES {
                for k in 0..shaded {
                    slots[k] = quad_from_lanes(&slots[..shaded], lanes, k);
                }
            }
        } else {
            for (k, quad) in slots[..shaded].iter_mut().enumerate() {
                quad.varyings =
                    std::array::from_fn(|i| V::interpolate(&tri.v0, &tri.dv1, &tri.dv2, c1[4 * k + i], c2[4 * k + i]));
            }
        }
        let quads = &slots[..shaded];
        let depth_writes = pipeline.depth.is_some_and(|d| d.depth_write_enabled) && band.depth.is_some();
        let direct = pipeline.blend.is_none() && matches!(band.color, ColorBand::Eight(_));
        let lane_colours = S::READS_LANES && V::COMPONENTS <= MAX_LANE_COMPONENTS;
        if lane_colours {
            shader.fragment_lanes(quads, lanes, colours);
        } else {
            shader.fragment_batch(quads, &mut out[..shaded]);
        }
        if direct {
            // Every unblended draw into an 8-bit target (the sky, opaque objects): codes encoded as
            // lanes and written straight, with the depth of the lanes written.
            if !lane_colours {
                for (k, quad) in out[..shaded].iter().enumerate() {
                    store_quad(colours, k, quad.map(|c| c.to_array()));
                }
            }
            encode_lanes(colours, n, band.format == TextureFormat::Rgba8UnormSrgb, codes, level);
            let ColorBand::Eight(target) = &mut band.color else { unreachable!("checked above") };
            let (y0, width) = (band.y0, band.width as usize);
            let mut depth_target = if depth_writes { band.depth.as_deref_mut() } else { None };
            if all_live {
                // The batch's runs as they were pushed, every lane live: each run's two rows of
                // codes (and depths) written as two spans.
                stats.fragments_shaded += n as u64;
                for (i, &(first, _)) in runs.iter().enumerate() {
                    let end = runs.get(i + 1).map_or(shaded, |r| r.0);
                    let row0 = (qy - y0) as usize * width + qxs[first] as usize;
                    let lanes = &codes[4 * first..4 * end];
                    write_run(&mut target[row0..row0 + 2 * (end - first)], lanes, 0);
                    write_run(&mut target[row0 + width..row0 + width + 2 * (end - first)], lanes, 2);
                    if let Some(d) = depth_target.as_deref_mut() {
                        let lanes = &depth[4 * first..4 * end];
                        write_run(&mut d[row0..row0 + 2 * (end - first)], lanes, 0);
                        write_run(&mut d[row0 + width..row0 + width + 2 * (end - first)], lanes, 2);
                    }
                }
                return;
            }
            for (k, quad) in quads.iter().enumerate() {
                let passed = quad.live.count_ones() as u64;
                stats.fragments_shaded += passed;
                stats.helper_invocations += 4 - passed;
                let row0 = (quad.y - y0) as usize * width + quad.x as usize;
                if quad.live == 0b1111 {
                    target[row0..row0 + 2].copy_from_slice(&codes[4 * k..4 * k + 2]);
                    target[row0 + width..row0 + width + 2].copy_from_slice(&codes[4 * k + 2..4 * k + 4]);
                    if let Some(d) = depth_target.as_deref_mut() {
                        d[row0..row0 + 2].copy_from_slice(&quad.depth[..2]);
                        d[row0 + width..row0 + width + 2].copy_from_slice(&quad.depth[2..]);
                    }
                    continue;
                }
                for i in 0..4 {
                    if quad.live & (1 << i) != 0 {
                        let idx = row0 + (i >> 1) * width + (i & 1);
                        target[idx] = codes[4 * k + i];
                        if let Some(d) = depth_target.as_deref_mut() {
                            d[idx] = quad.depth[i];
                        }
                    }
                }
            }
            return;
        }
        if lane_colours {
            for (k, quad) in out[..shaded].iter_mut().enumerate() {
                *quad = std::array::from_fn(|i| Vec4::from_array(std::array::from_fn(|ch| colours[ch][4 * k + i])));
            }
        }
        for (quad, colours) in quads.iter().zip(&*out) {
            write_quad(quad, colours, pipeline, band, stats);
        }
    }
}

/// One row of a run of quads from their lanes (four a quad): lanes `row` and `row + 1` of each.
#[inline(always)]
fn write_run<T: Copy>(span: &mut [T], lanes: &[T], row: usize) {
    for (pair, quad) in span.chunks_exact_mut(2).zip(lanes.chunks_exact(4)) {
        pair.copy_from_slice(&quad[row..row + 2]);
    }
}

/// Whether each of `lanes` lanes, at `base + offsets`, is inside all three edges.
#[inline(always)]
fn cover_lanes(
    offsets: &[[i64; MAX_LANES]; 3],
    base: [i64; 3],
    thresholds: [i64; 3],
    lanes: usize,
    inside: &mut [u8; MAX_LANES],
) {
    for k in 0..lanes.min(MAX_LANES) {
        let each = |e: usize| base[e] + offsets[e][k] >= thresholds[e];
        inside[k] = u8::from(each(0) & each(1) & each(2));
    }
}

/// Each lane's depth test, the compare function chosen once for all lanes (`CompareFunction::passes`).
#[inline(always)]
fn depth_lanes(
    compare: CompareFunction,
    new: &[f32; MAX_LANES],
    stored: &[f32; MAX_LANES],
    n: usize,
    pass: &mut [bool; MAX_LANES],
) {
    let n = n.min(MAX_LANES);
    let mut each = |test: fn(f32, f32) -> bool| {
        for k in 0..n {
            pass[k] = test(new[k], stored[k]);
        }
    };
    match compare {
        CompareFunction::Never => each(|_, _| false),
        CompareFunction::Less => each(|a, b| a < b),
        CompareFunction::Equal => each(|a, b| a == b),
        CompareFunction::LessEqual => each(|a, b| a <= b),
        CompareFunction::Greater => each(|a, b| a > b),
        CompareFunction::NotEqual => each(|a, b| a != b),
        CompareFunction::GreaterEqual => each(|a, b| a >= b),
        CompareFunction::Always => each(|_, _| true),
    }
}

/// One varying component over `n` lanes: `v0 + w1 * d1 + w2 * d2`, `Varyings::interpolate`'s order.
#[inline(always)]
fn plane_lanes(
    v0: f32,
    d1: f32,
    d2: f32,
    w1: &[f32; MAX_LANES],
    w2: &[f32; MAX_LANES],
    n: usize,
    out: &mut [f32; MAX_LANES],
) {
    // Whole vectors, as in lane_setup.
    for k in 0..n.next_multiple_of(16).min(MAX_LANES) {
        out[k] = v0 + w1[k] * d1 + w2[k] * d2;
    }
}

/// Each lane's depth (clamped to the viewport's [0, 1]) and perspective-correct barycentrics
/// (docs/DESIGN.md §2.6), the scalar path's operations in its order, over the lanes of `quads`
/// quads in `runs` (each one's first quad and edge values at its lane 0, its lanes' values those
/// plus `offsets`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lane_setup<V>(
    tri: &Triangle<V>,
    runs: &[(usize, [i64; 3])],
    quads: usize,
    offsets: &[[i64; MAX_LANES]; 3],
    inv_area: f32,
    depth: &mut [f32; MAX_LANES],
    w1: &mut [f32; MAX_LANES],
    w2: &mut [f32; MAX_LANES],
) {
    let (z0, dz1, dz2) = (tri.z0, tri.dz1, tri.dz2);
    let [iw0, iw1, iw2] = tri.inv_w;
    // Two loops: the barycentrics first, held in the outputs' arrays (i64 lanes: 4 a vector on
    // AVX2), then the rest in f32 (8 a vector), where one loop of both ran at the i64 width.
    for (i, &(first, base)) in runs.iter().enumerate() {
        let (start, end) = (4 * first, 4 * runs.get(i + 1).map_or(quads, |r| r.0));
        for (n, b) in [&mut depth[start..end], &mut w1[start..end], &mut w2[start..end]].into_iter().enumerate() {
            // Screen-space barycentrics: the exact edge values, rounded once, times 1 / area (edge
            // values stay far inside i64_to_f32's range: setup's EDGE_LIMIT).
            for (b, &offset) in b.iter_mut().zip(&offsets[n]) {
                *b = i64_to_f32(base[n] + offset) * inv_area;
            }
        }
    }
    // Whole vectors: lanes past the last in use compute on what they hold and are never read.
    let n = (4 * quads).next_multiple_of(16).min(MAX_LANES);
    let lanes = depth.iter_mut().zip(w1.iter_mut()).zip(w2.iter_mut()).take(n);
    for ((depth, w1), w2) in lanes {
        let b = [*depth, *w1, *w2];
        let z = z0 + b[1] * dz1 + b[2] * dz2;
        // A NaN (only from overflowing unclipped depth) becomes 0.
        *depth = if z > 0.0 { z.min(1.0) } else { 0.0 };
        let p0 = b[0] * iw0;
        let p1 = b[1] * iw1;
        let p2 = b[2] * iw2;
        let sum = p0 + p1 + p2;
        *w1 = p1 / sum;
        *w2 = p2 / sum;
    }
}

/// Blends and writes a shaded quad's live lanes (and their depth).
#[inline]
fn write_quad<V>(
    quad: &Quad<V>,
    out: &[Vec4; 4],
    pipeline: &PipelineState,
    band: &mut Band<'_>,
    stats: &mut PipelineStatistics,
) {
    let passed = quad.live.count_ones() as u64;
    stats.fragments_shaded += passed;
    stats.helper_invocations += 4 - passed;
    let (qx, qy) = (quad.x, quad.y);
    let index = |i: usize| ((qy + (i as u32 >> 1) - band.y0) * band.width + qx + (i as u32 & 1)) as usize;
    let format = band.format;
    for (i, color) in out.iter().enumerate() {
        if quad.live & (1 << i) == 0 {
            continue;
        }
        let idx = index(i);
        let src = color.to_array();
        match &mut band.color {
            ColorBand::Eight(c) => {
                let src = clamp_unorm(src);
                c[idx] = match pipeline.blend {
                    Some(blend) => format.encode8(blend.blend(src, format.decode8(c[idx]), pipeline.blend_constant)),
                    None => format.encode8_clamped(src),
                };
            }
            ColorBand::Float(c) => {
                let value = match pipeline.blend {
                    Some(blend) => blend.blend(src, c[idx], pipeline.blend_constant),
                    None => src,
                };
                c[idx] = format.quantize(value);
            }
        }
        if let (Some(ds), Some(buf)) = (pipeline.depth, band.depth.as_deref_mut()) {
            if ds.depth_write_enabled {
                buf[idx] = quad.depth[i];
            }
        }
    }
}
