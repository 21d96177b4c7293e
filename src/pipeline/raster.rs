//! The draw call: vertex stage, clipping, setup, binning into tiles, and rasterizing tiles in
//! parallel in 2x2 quads (docs/DESIGN.md §2).
//!
//! Tiles are square, `tile_size` pixels (even, so quads never straddle tiles); each row of tiles (each
//! half row, where halves hold whole quads: docs/DESIGN.md §7) is a contiguous band of the targets,
//! handed to one rayon task. Within a tile the triangles that touch it
//! apply in submission order, and nothing a pixel computes depends on its tile: edge functions are
//! exact integers at absolute pixel positions and the plane equations are per triangle. So the bytes
//! are the same for every thread count and tile size.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::pipeline::batch::{Band, Batch};
use crate::pipeline::clip::{ClipVertex, ClipVolume};
use crate::pipeline::encode::clamp_unorm;
use crate::pipeline::setup::{setup, Setup, Triangle};
use crate::pipeline::shader::Shader;
use crate::pipeline::state::PipelineState;
use crate::pipeline::stats::PipelineStatistics;
use crate::pipeline::target::{ColorBand, ColorTarget, DepthFormat, DepthTarget};

/// How a frame is rasterized: the tile size, and how many threads (neither changes the bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RasterConfig {
    /// Tile width and height in pixels: even, in `2..=4096`.
    pub tile_size: u32,
    /// Worker threads for [`Scene::render`](crate::Scene::render) and
    /// [`Scene::bake_cube`](crate::Scene::bake_cube); 0 (the default) runs on rayon's current pool,
    /// otherwise at most [`MAX_THREADS`](crate::limits::MAX_THREADS).
    pub threads: usize,
    /// The memory budget in bytes: a render whose estimate ([`Scene::memory_estimate`](crate::Scene::memory_estimate))
    /// is over it is refused before it allocates. Default [`DEFAULT_MAX_MEMORY`](crate::limits::DEFAULT_MAX_MEMORY).
    pub max_memory: u64,
}

impl RasterConfig {
    /// The tile size of `RasterConfig::default()`.
    pub const DEFAULT_TILE_SIZE: u32 = 64;

    /// Checks the tile size.
    pub fn try_new(tile_size: u32) -> Result<Self> {
        if !(2..=4096).contains(&tile_size) || !tile_size.is_multiple_of(2) {
            return Err(Error::InvalidArgument(format!(
                "tile size {tile_size} must be even and within 2..=4096 (tiles hold whole 2x2 quads)"
            )));
        }
        Ok(Self { tile_size, threads: 0, max_memory: crate::limits::DEFAULT_MAX_MEMORY })
    }

    /// The same configuration on `threads` worker threads (0: rayon's current pool).
    #[must_use]
    pub fn with_threads(self, threads: usize) -> Self {
        Self { threads, ..self }
    }

    /// The same configuration with a memory budget of `bytes`.
    #[must_use]
    pub fn with_max_memory(self, bytes: u64) -> Self {
        Self { max_memory: bytes, ..self }
    }

    /// Runs `f` on this configuration's threads.
    pub(crate) fn install<T: Send>(&self, f: impl FnOnce() -> Result<T> + Send) -> Result<T> {
        match self.threads {
            0 => f(),
            n => crate::with_threads(crate::limits::check_threads(n)?, f)?,
        }
    }
}

impl Default for RasterConfig {
    fn default() -> Self {
        Self { tile_size: Self::DEFAULT_TILE_SIZE, threads: 0, max_memory: crate::limits::DEFAULT_MAX_MEMORY }
    }
}

/// A render pass over one colour target and an optional depth buffer. Draws run on rayon's current
/// thread pool (install a pool to choose the thread count).
pub struct RenderPass<'a> {
    color: &'a mut ColorTarget,
    depth: Option<&'a mut DepthTarget>,
    config: RasterConfig,
}

impl<'a> RenderPass<'a> {
    /// Begins a pass; the depth buffer, if any, must have the colour target's size.
    pub fn try_new(
        color: &'a mut ColorTarget,
        depth: Option<&'a mut DepthTarget>,
        config: RasterConfig,
    ) -> Result<Self> {
        RasterConfig::try_new(config.tile_size)?;
        if let Some(d) = &depth {
            if (d.width(), d.height()) != (color.width(), color.height()) {
                return Err(Error::InvalidArgument(format!(
                    "depth buffer {}x{} does not match colour target {}x{}",
                    d.width(),
                    d.height(),
                    color.width(),
                    color.height()
                )));
            }
        }
        Ok(Self { color, depth, config })
    }

    /// Draws an indexed triangle list and returns its statistics.
    pub fn draw<S: Shader>(
        &mut self,
        pipeline: &PipelineState,
        shader: &S,
        vertices: &[S::Vertex],
        indices: &[u32],
    ) -> Result<PipelineStatistics> {
        if pipeline.depth.is_some() && self.depth.is_none() {
            return Err(Error::InvalidArgument("the pipeline tests depth but the pass has no depth buffer".into()));
        }
        if !indices.len().is_multiple_of(3) {
            return Err(Error::InvalidArgument(format!(
                "{} indices is not a whole number of triangles",
                indices.len()
            )));
        }
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(Error::InvalidArgument(format!("index {bad} is out of range for {} vertices", vertices.len())));
        }
        // Vulkan clamps blend factors of fixed-point attachments to [0, 1]; the only one that can
        // leave that range is the constant, so it is clamped once here, not per fragment.
        let mut pipeline = *pipeline;
        if self.color.format().is_unorm() {
            pipeline.blend_constant = clamp_unorm(pipeline.blend_constant);
        }
        let pipeline = &pipeline;
        let (width, height) = (self.color.width(), self.color.height());
        let mut stats = PipelineStatistics {
            vertex_shader_invocations: vertices.len() as u64,
            primitives_in: (indices.len() / 3) as u64,
            ..Default::default()
        };

        // 1. Vertex stage (order-preserving, so parallel is deterministic).
        let shaded: Vec<ClipVertex<S::Varyings>> = vertices
            .par_iter()
            .with_min_len(256)
            .map(|v| {
                let (pos, var) = shader.vertex(v);
                ClipVertex { pos: pos.to_array(), var }
            })
            .collect();

        // 2-3. Clip and set up, in submission order.
        let volume = ClipVolume::new(width, height, !pipeline.primitive.unclipped_depth);
        let mut triangles: Vec<Triangle<S::Varyings>> = Vec::new();
        for tri in indices.chunks_exact(3) {
            let verts = [shaded[tri[0] as usize], shaded[tri[1] as usize], shaded[tri[2] as usize]];
            let mut rejected = false;
            let clipped = volume.clip(verts, |t| match setup(t, &pipeline.primitive, width, height) {
                Setup::Triangle(t) => triangles.push(t),
                Setup::Culled => stats.primitives_culled += 1,
                Setup::Rejected => rejected = true,
                Setup::Outside => {}
            });
            if clipped || rejected {
                stats.primitives_clipped += 1;
            }
        }
        stats.primitives_rasterized = triangles.len() as u64;

        // 4. Bin: each tile lists the triangles that may cover one of its pixels, in submission order,
        // flagged when the triangle covers the whole tile (then no pixel needs edge tests).
        let ts = self.config.tile_size;
        let tiles_x = width.div_ceil(ts) as usize;
        let bins = bin(&triangles, width, height, ts);

        // 5. Rasterize bands in parallel: half a row of tiles each where halves hold whole quads
        //    (twice the tasks of rows of tiles, so that two threads share 1080 rows as 17 : 17
        //    bands, not 9 : 8), each half of a tile rasterized as a tile of its own.
        let rows = if ts.is_multiple_of(4) { ts / 2 } else { ts };
        let band_len = width as usize * rows as usize;
        let format = self.color.format();
        let depth_format = self.depth.as_deref().map_or(DepthFormat::Depth32Float, DepthTarget::format);
        // A deferred clear stays deferred through a pass that only tests depth: it compares with
        // the clear value and reads nothing (every texel holds it).
        let writes_depth = pipeline.depth.is_some_and(|d| d.depth_write_enabled);
        let depth_clear = match self.depth.as_deref() {
            Some(d) if !writes_depth => d.pending_clear(),
            _ => None,
        };
        let depth_bands: Vec<Option<&mut [f32]>> = match self.depth.as_deref_mut() {
            Some(d) if depth_clear.is_none() => d.texels_mut().chunks_mut(band_len).map(Some).collect(),
            _ => (0..height.div_ceil(rows)).map(|_| None).collect(),
        };
        let band_stats: PipelineStatistics = self
            .color
            .bands_mut(rows)
            .into_par_iter()
            .zip(depth_bands.into_par_iter())
            .enumerate()
            // Every band a task of its own, so that a thread left without work takes the next
            // band, not the half of a half: with cores of unequal speed (a shared machine) the
            // bands go to whichever is free.
            .with_max_len(1)
            .map(|(band_index, (mut color, mut depth))| {
                let mut s = PipelineStatistics::default();
                // One batch (and its scratch lanes) for the whole band, reused by every triangle.
                let Some(first) = triangles.first() else { return s };
                let mut batch = Box::new(Batch::new(first.v0));
                let y0 = band_index as u32 * rows;
                let y1 = (y0 + rows).min(height);
                let ty = (y0 / ts) as usize;
                for tx in 0..tiles_x {
                    let x0 = tx as u32 * ts;
                    let x1 = (x0 + ts).min(width);
                    let color = match &mut color {
                        ColorBand::Eight(c) => ColorBand::Eight(c),
                        ColorBand::Float(c) => ColorBand::Float(c),
                    };
                    let mut band =
                        Band { color, depth: depth.as_deref_mut(), depth_clear, width, y0, format, depth_format };
                    for &entry in &bins[ty * tiles_x + tx] {
                        let tri = &triangles[(entry & !FULL_TILE) as usize];
                        let full = entry & FULL_TILE != 0;
                        let target = (&mut band, &mut *batch);
                        raster_triangle(tri, (x0, y0, x1, y1), full, pipeline, shader, target, &mut s);
                    }
                }
                s
            })
            .reduce(PipelineStatistics::default, |a, b| a + b);
        stats += band_stats;
        Ok(stats)
    }
}

/// Bin entries with this bit set cover their whole tile.
const FULL_TILE: u32 = 1 << 31;

enum TileCoverage {
    None,
    Partial,
    Full,
}

/// Each tile's list of the triangles that may cover one of its pixels, in submission order, flagged
/// with [`FULL_TILE`] when the triangle covers all of it. Tiles are `ts` pixels square, row-major.
fn bin<V>(triangles: &[Triangle<V>], width: u32, height: u32, ts: u32) -> Vec<Vec<u32>> {
    let tiles_x = width.div_ceil(ts) as usize;
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * height.div_ceil(ts) as usize];
    for (i, t) in triangles.iter().enumerate() {
        for ty in (t.min_y / ts)..=(t.max_y / ts) {
            for tx in (t.min_x / ts)..=(t.max_x / ts) {
                let (x0, y0) = (tx * ts, ty * ts);
                let (x1, y1) = ((x0 + ts).min(width) - 1, (y0 + ts).min(height) - 1);
                let bin = &mut bins[ty as usize * tiles_x + tx as usize];
                match classify_tile(t, x0, y0, x1, y1) {
                    TileCoverage::None => {}
                    TileCoverage::Partial => bin.push(i as u32),
                    TileCoverage::Full => bin.push(i as u32 | FULL_TILE),
                }
            }
        }
    }
    bins
}

/// Where a triangle stands relative to the pixel centres of the tile with corner pixels (x0, y0) and
/// (x1, y1), inclusive. Edge functions are linear, so the four corner pixels bound every pixel between.
fn classify_tile<V>(t: &Triangle<V>, x0: u32, y0: u32, x1: u32, y1: u32) -> TileCoverage {
    let mut full = true;
    for e in &t.edges {
        let corners = [
            e.at(x0 as i64, y0 as i64),
            e.at(x1 as i64, y0 as i64),
            e.at(x0 as i64, y1 as i64),
            e.at(x1 as i64, y1 as i64),
        ];
        if corners.iter().all(|&c| c < e.threshold) {
            return TileCoverage::None;
        }
        full &= corners.iter().all(|&c| c >= e.threshold);
    }
    if full {
        TileCoverage::Full
    } else {
        TileCoverage::Partial
    }
}

/// Rasterizes one triangle within one tile, `(x0, y0, x1, y1)` with exclusive ends; `full` when the
/// triangle covers every pixel of the tile.
#[inline]
#[allow(clippy::too_many_arguments)]
fn raster_triangle<S: Shader>(
    tri: &Triangle<S::Varyings>,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    full: bool,
    pipeline: &PipelineState,
    shader: &S,
    (band, batch): (&mut Band<'_>, &mut Batch<S::Varyings>),
    stats: &mut PipelineStatistics,
) {
    let qx0 = tri.min_x.max(x0) & !1;
    let qy0 = tri.min_y.max(y0) & !1;
    let qx1 = tri.max_x.min(x1 - 1);
    let qy1 = tri.max_y.min(y1 - 1);
    if qx0 > qx1 || qy0 > qy1 {
        return;
    }
    let mut masks = [0u8; crate::pipeline::batch::BATCH];
    let mut qy = qy0;
    while qy <= qy1 {
        // Edge values at lane 0 of the row's first quad; lanes add a (x + 1) and b (y + 1).
        let mut r = tri.edges.map(|e| e.at(qx0 as i64, qy as i64));
        // The quads' second row, unless it lies past the tile (an odd target height's last row).
        let second_row = qy + 1 < y1;
        let mut qx = qx0;
        while qx <= qx1 {
            // Up to a batch of quads side by side; the last one's second column may lie past the
            // tile (an odd target width's last column).
            let count = (((qx1 - qx) / 2 + 1) as usize).min(crate::pipeline::batch::BATCH);
            let cut_col = qx + 2 * count as u32 > x1;
            if full && second_row && !cut_col {
                // Whole quads of a tile the triangle covers: no test can fail.
                if batch.room() < count {
                    batch.flush(tri, qy, pipeline, shader, band, stats);
                }
                batch.push_run(qx, count, r, &tri.edges, tri.inv_area);
            } else if let Some((first, last)) =
                batch.span_coverage(count, r, &tri.edges, full, second_row, cut_col, &mut masks)
            {
                // The quads from the first to the last that cover a pixel (a hole between, only in
                // a sliver, is dropped at the flush).
                if batch.room() < last - first + 1 {
                    batch.flush(tri, qy, pipeline, shader, band, stats);
                }
                let at = std::array::from_fn(|i| r[i] + 2 * first as i64 * tri.edges[i].a);
                batch.push_masked(qx + 2 * first as u32, at, &tri.edges, tri.inv_area, &masks[first..=last]);
            }
            qx += 2 * count as u32;
            for (r, e) in r.iter_mut().zip(&tri.edges) {
                *r += 2 * count as i64 * e.a;
            }
        }
        // The quads of one row are distinct pixels: testing them all before writing any is the
        // same as one by one.
        batch.flush(tri, qy, pipeline, shader, band, stats);
        qy += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::clip::ClipVertex;
    use crate::pipeline::state::PrimitiveState;

    #[test]
    fn tile_sizes_are_checked_and_kept() {
        for ok in [2, 16, 64, 4096] {
            assert_eq!(RasterConfig::try_new(ok).unwrap().tile_size, ok);
        }
        for bad in [0, 1, 3, 15, 4097, 4098] {
            assert!(RasterConfig::try_new(bad).is_err(), "{bad}");
        }
    }

    /// A triangle set up from window coordinates on a `w` x `h` target.
    fn triangle(p: [(f32, f32); 3], w: u32, h: u32) -> Triangle<[f32; 0]> {
        let v = p.map(|(x, y)| ClipVertex {
            pos: [x / (w as f32 * 0.5) - 1.0, 1.0 - y / (h as f32 * 0.5), 0.5, 1.0],
            var: [],
        });
        let prim = PrimitiveState { cull_mode: crate::pipeline::state::CullMode::None, ..PrimitiveState::DEFAULT };
        match setup(v, &prim, w, h) {
            Setup::Triangle(t) => t,
            _ => panic!("not a visible triangle"),
        }
    }

    /// A tile is full exactly when every pixel centre in it is covered: a triangle whose right edge
    /// is the vertical x = 16 covers all of tile 0 (centres up to 15.5), so no edge test runs there,
    /// and only part of tile 1 (nothing), while a tile it crosses is partial.
    #[test]
    fn binning_flags_exactly_the_fully_covered_tiles() {
        let (w, h) = (48, 32);
        let t = triangle([(-100.0, -100.0), (16.0, -100.0), (16.0, 200.0)], w, h);
        let bins = bin(&[t], w, h, 16);
        assert_eq!(bins.len(), 3 * 2);
        assert_eq!(bins[0], [FULL_TILE], "tile (0, 0) is covered to its last column");
        assert_eq!(bins[3], [FULL_TILE], "and so is tile (0, 1)");
        assert!(bins[1].is_empty() && bins[2].is_empty() && bins[4].is_empty() && bins[5].is_empty());
        assert_ne!(bins[0][0] & FULL_TILE, 0, "the flag is a bit of its own");
        // Shifted half a pixel left, the edge passes through column 15's centres: partial.
        let t = triangle([(-100.0, -100.0), (15.5, -100.0), (15.5, 200.0)], w, h);
        assert_eq!(bin(&[t], w, h, 16)[0], [0]);
        // The same in y: a bottom edge along y = 16 covers the first row of tiles to its last row.
        let t = triangle([(-100.0, 16.0), (200.0, 16.0), (-100.0, -300.0)], w, h);
        let bins = bin(&[t], w, h, 16);
        assert_eq!(bins[..3], [[FULL_TILE]; 3].map(|b| b.to_vec()));
        assert!(bins[3..].iter().all(Vec::is_empty));
    }
}
