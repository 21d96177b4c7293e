//! Pipeline-statistics queries: one query set per render pass, each draw's counts under its
//! [`DrawId`](crate::DrawId).

use super::{GpuDrawStats, GpuPipelineStatistics, GpuRenderer};
use crate::error::Result;
use crate::frame::plan::DrawId;

/// Pipeline-statistics queries of a frame: one query set per render pass, resolved after it.
pub(super) struct Recorder {
    pub(super) enabled: bool,
    pub(super) passes: Vec<(wgpu::Buffer, Vec<DrawId>)>,
}

impl Recorder {
    pub(super) fn new(enabled: bool) -> Self {
        Self { enabled, passes: Vec::new() }
    }
}

/// One render pass's pipeline-statistics queries and the buffer their results are copied to.
pub(super) struct Queries {
    pub(super) set: wgpu::QuerySet,
    pub(super) count: u32,
    pub(super) readback: wgpu::Buffer,
}

pub(super) const STAT_BYTES: u64 = 4 * 8;

impl GpuRenderer {
    /// A query set for a pass of `ids.len()` draws, when statistics are recorded.
    pub(super) fn query_set(&self, rec: &mut Recorder, ids: Vec<DrawId>) -> Option<Queries> {
        if !rec.enabled || ids.is_empty() {
            return None;
        }
        let count = ids.len() as u32;
        let set = self.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pipeline statistics"),
            ty: wgpu::QueryType::PipelineStatistics(
                wgpu::PipelineStatisticsTypes::VERTEX_SHADER_INVOCATIONS
                    | wgpu::PipelineStatisticsTypes::CLIPPER_INVOCATIONS
                    | wgpu::PipelineStatisticsTypes::CLIPPER_PRIMITIVES_OUT
                    | wgpu::PipelineStatisticsTypes::FRAGMENT_SHADER_INVOCATIONS,
            ),
            count,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("statistics readback"),
            size: STAT_BYTES * u64::from(count),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        rec.passes.push((readback.clone(), ids));
        Some(Queries { set, count, readback })
    }

    /// Resolves a pass's queries into their readback buffer, which `read_stats` maps.
    pub(super) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, queries: Option<Queries>) {
        let Some(Queries { set, count, readback }) = queries else { return };
        let size = STAT_BYTES * u64::from(count);
        let resolved = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("statistics"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        encoder.resolve_query_set(&set, 0..count, &resolved, 0);
        encoder.copy_buffer_to_buffer(&resolved, 0, &readback, 0, size);
    }

    /// Maps every pass's statistics (after the frame's submission and wait).
    pub(super) fn read_stats(&self, rec: Recorder) -> Result<Option<Vec<GpuDrawStats>>> {
        if !rec.enabled {
            return Ok(None);
        }
        let mut out = Vec::new();
        for (buffer, ids) in rec.passes {
            let bytes = self.map(&buffer)?;
            for (k, id) in ids.into_iter().enumerate() {
                let v = |i: usize| {
                    let at = k * STAT_BYTES as usize + i * 8;
                    u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
                };
                let stats = GpuPipelineStatistics {
                    vertex_shader_invocations: v(0),
                    clipper_invocations: v(1),
                    clipper_primitives_out: v(2),
                    fragment_shader_invocations: v(3),
                };
                out.push(GpuDrawStats { id, stats });
            }
        }
        Ok(Some(out))
    }
}
