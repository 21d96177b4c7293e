//! A draw of a wgpu render pipeline on the oracle (docs/DESIGN.md §13.4): vertex fetch, the vertex
//! program over lanes, primitive assembly, the oracle's clipper and fixed-point setup, then rows of 2x2
//! quads through the fragment program, the depth test, blending and the colour writes.
//!
//! Bands of rows are rasterized in parallel; within a band every triangle applies in submission
//! order and nothing a pixel computes depends on its band, so the bytes are the same for every thread
//! count and band height (`RasterConfig::tile_size`).

use rayon::prelude::*;

use crate::backend::draw::*;
use crate::backend::fragment::raster_bands;
use crate::backend::shader::{Invocations, IoBinding, ScalarKind};
use crate::pipeline::clip::{ClipVertex, ClipVolume};
use crate::pipeline::setup::{setup_in, Setup, Triangle};
use crate::pipeline::shader::Varyings;

/// Lanes of one vertex run.
const VERTEX_LANES: usize = 64;

/// Runs one draw into the attachments (`width` x `height`); `band_rows` is the height of the bands
/// rasterized in parallel (even).
pub(crate) fn draw(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    call: &DrawCall,
    colors: &mut [Option<ColorAttachment<'_>>],
    depth: Option<&mut DepthAttachment<'_>>,
    (width, height, band_rows): (u32, u32, u32),
) {
    // Varyings are [f32; N] for the smallest N that holds them: the clipper and setup are the
    // oracle's, generic over the varyings' type.
    macro_rules! with_n {
        ($($n:literal),*) => {
            $(if p.linkage.varyings <= $n {
                return draw_n::<$n>(p, inputs, call, colors, depth, (width, height, band_rows));
            })*
        };
    }
    with_n!(0, 4, 8, 16, 32, 64);
}

/// A shaded vertex: clip position, interpolated and flat components.
#[derive(Clone, Copy)]
struct Shaded<const N: usize> {
    pos: [f32; 4],
    var: [f32; N],
    flat_start: usize,
}

fn draw_n<const N: usize>(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    call: &DrawCall,
    colors: &mut [Option<ColorAttachment<'_>>],
    depth: Option<&mut DepthAttachment<'_>>,
    (width, height, band_rows): (u32, u32, u32),
) where
    [f32; N]: Varyings,
{
    let (vertex_ids, instances) = match call {
        DrawCall::Vertices { vertices, instances } => (vertices.clone().collect::<Vec<u32>>(), instances.clone()),
        DrawCall::Indexed { indices, base_vertex, instances } => {
            // Primitive restart (strips only, as WebGPU has it) at the format's all-ones value;
            // other indices add the base vertex with wrapping, as a GPU's 32-bit adder does.
            let restart = matches!(p.topology, wgpu::PrimitiveTopology::TriangleStrip);
            let all_ones = match inputs.index.map(|i| i.1) {
                Some(wgpu::IndexFormat::Uint16) => u32::from(u16::MAX),
                _ => u32::MAX,
            };
            let ids = indices
                .clone()
                .map(|i| match read_index(inputs.index, i) {
                    Some(v) if restart && v == all_ones => u32::MAX,
                    Some(v) => v.wrapping_add(*base_vertex as u32),
                    // Past the end (refused when the draw was recorded): vertex 0.
                    None => 0,
                })
                .collect();
            (ids, instances.clone())
        }
    };
    let mut triangles: Vec<(Triangle<[f32; N]>, usize, bool)> = Vec::new();
    let mut flats: Vec<u32> = Vec::new();
    for instance in instances {
        // 1. Vertex stage over the distinct vertices of the draw (a vertex's outputs depend only
        //    on its index and instance).
        let shaded = shade_vertices::<N>(p, inputs, &vertex_ids, instance, &mut flats);
        // 2. Assembly, clipping and setup in submission order.
        assemble(p, &vertex_ids, &shaded, inputs, &mut triangles);
    }
    if triangles.is_empty() || p.fragment.is_none() && depth.is_none() {
        return;
    }
    raster_bands(p, inputs, &triangles, &flats, colors, depth, (width, height, band_rows));
}

/// Index `i` of the bound index buffer, `None` past its end.
fn read_index(index: Option<(&[u8], wgpu::IndexFormat)>, i: u32) -> Option<u32> {
    let (bytes, format) = index?;
    match format {
        wgpu::IndexFormat::Uint16 => {
            let at = i as usize * 2;
            Some(u32::from(u16::from_le_bytes(bytes.get(at..at + 2)?.try_into().ok()?)))
        }
        wgpu::IndexFormat::Uint32 => {
            let at = i as usize * 4;
            Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
        }
    }
}

/// Runs the vertex program on every distinct vertex of `ids` (restart markers excluded) and returns
/// each id's shaded vertex, in a table indexed like `ids`.
fn shade_vertices<const N: usize>(
    p: &PipelineDraw<'_>,
    inputs: &DrawInputs<'_>,
    ids: &[u32],
    instance: u32,
    flats: &mut Vec<u32>,
) -> Vec<Option<Shaded<N>>> {
    let program = p.vertex;
    let mut distinct: Vec<u32> = ids.iter().copied().filter(|&i| i != u32::MAX).collect();
    distinct.sort_unstable();
    distinct.dedup();
    let mut out_of: Vec<Shaded<N>> = Vec::with_capacity(distinct.len());
    let chunks: Vec<&[u32]> = distinct.chunks(VERTEX_LANES).collect();
    let results: Vec<Invocations> = chunks
        .par_iter()
        .map(|chunk| {
            let mut inv = Invocations { lanes: chunk.len(), ..Default::default() };
            inv.inputs = program
                .inputs
                .iter()
                .enumerate()
                .map(|(slot, io)| {
                    let mut values = vec![0u32; io.components as usize * chunk.len()];
                    match io.binding {
                        IoBinding::BuiltIn(naga::BuiltIn::VertexIndex) => values.copy_from_slice(chunk),
                        IoBinding::BuiltIn(naga::BuiltIn::InstanceIndex) => values.fill(instance),
                        IoBinding::Location { .. } => {
                            if let Some(a) = p.attributes.iter().find(|a| a.slot == slot) {
                                fetch(
                                    a,
                                    p.buffers,
                                    inputs,
                                    chunk,
                                    instance,
                                    io.components as usize,
                                    io.kind,
                                    &mut values,
                                );
                            }
                        }
                        _ => {}
                    }
                    values
                })
                .collect();
            program.run(&mut inv, inputs.resources);
            inv
        })
        .collect();
    for (chunk, inv) in chunks.iter().zip(&results) {
        for lane in 0..chunk.len() {
            let get = |slot: usize, c: usize| {
                inv.outputs.get(slot).and_then(|o| o.get(c * chunk.len() + lane)).copied().unwrap_or(0)
            };
            let pos = std::array::from_fn(|c| f32::from_bits(get(p.linkage.position, c)));
            let mut var = [0.0f32; N];
            let flat_start = flats.len();
            for &(slot, is_flat, first) in &p.linkage.vertex_to_varying {
                let n = program.outputs[slot].components as usize;
                for c in 0..n {
                    if is_flat {
                        flats.push(get(slot, c));
                    } else if first + c < N {
                        var[first + c] = f32::from_bits(get(slot, c));
                    }
                }
            }
            out_of.push(Shaded { pos, var, flat_start });
        }
    }
    // Ids to table rows by binary search over the sorted distinct ids.
    let mut table: Vec<Option<Shaded<N>>> = Vec::with_capacity(ids.len());
    for &id in ids {
        table.push(distinct.binary_search(&id).ok().map(|k| out_of[k]));
    }
    table
}

/// Reads one attribute for every vertex of `ids` into `values` (component-major), as the shader's
/// scalar kind. Past the end of the buffer reads zeros (a draw that would was refused when checked;
/// indexed draws are not checked per vertex by wgpu either, and a GPU's robust access gives zeros).
#[allow(clippy::too_many_arguments)]
fn fetch(
    a: &AttributeFetch,
    buffers: &[BufferLayout],
    inputs: &DrawInputs<'_>,
    ids: &[u32],
    instance: u32,
    components: usize,
    kind: ScalarKind,
    values: &mut [u32],
) {
    let Some(layout) = buffers.get(a.buffer) else { return };
    let bytes = inputs.vertex_buffers.get(a.buffer).copied().unwrap_or(&[]);
    let n = ids.len();
    for (lane, &id) in ids.iter().enumerate() {
        let element = match layout.step {
            wgpu::VertexStepMode::Vertex => u64::from(id),
            wgpu::VertexStepMode::Instance => u64::from(instance),
        };
        let at = element.saturating_mul(layout.stride).saturating_add(a.offset);
        let v = crate::backend::vertex::decode(a.format, bytes, at);
        for c in 0..components {
            // Missing components are (0, 0, 0, 1), as WebGPU's vertex fetch defines.
            let value = v.get(c).copied().unwrap_or(match (c, kind) {
                (3, ScalarKind::F32) => 1.0f32.to_bits(),
                (3, _) => 1,
                _ => 0,
            });
            values[c * n + lane] = value;
        }
    }
}

/// Triangles of the draw, in submission order: each vertex triple of the topology, clipped and set
/// up. Each triangle keeps the flat table index of its provoking (first) vertex and its facing.
fn assemble<const N: usize>(
    p: &PipelineDraw<'_>,
    ids: &[u32],
    shaded: &[Option<Shaded<N>>],
    inputs: &DrawInputs<'_>,
    triangles: &mut Vec<(Triangle<[f32; N]>, usize, bool)>,
) where
    [f32; N]: Varyings,
{
    let vp = inputs.viewport;
    let volume = ClipVolume::new(
        vp.width.ceil().max(1.0) as u32,
        vp.height.ceil().max(1.0) as u32,
        !p.primitive.unclipped_depth,
    );
    let mut emit = |k: [usize; 3]| {
        let (Some(a), Some(b), Some(c)) = (&shaded[k[0]], &shaded[k[1]], &shaded[k[2]]) else { return };
        let verts = [a, b, c].map(|s| ClipVertex { pos: s.pos, var: s.var });
        let flat = a.flat_start;
        volume.clip(verts, |t| {
            if let Setup::Triangle(t) = setup_in(t, &p.primitive, &vp) {
                let front = t.front;
                triangles.push((t, flat, front));
            }
        });
    };
    match p.topology {
        wgpu::PrimitiveTopology::TriangleList => {
            for k in 0..ids.len() / 3 {
                emit([3 * k, 3 * k + 1, 3 * k + 2]);
            }
        }
        wgpu::PrimitiveTopology::TriangleStrip => {
            // Vulkan's strip order: triangle i is (i, i + 1 + i % 2, i + 2 - i % 2), restarting after
            // each primitive-restart index.
            let mut start = 0;
            while start < ids.len() {
                let end = ids[start..].iter().position(|&i| i == u32::MAX).map_or(ids.len(), |e| start + e);
                for i in 0..(end - start).saturating_sub(2) {
                    let odd = i % 2;
                    emit([start + i, start + i + 1 + odd, start + i + 2 - odd]);
                }
                start = end + 1;
            }
        }
        // Other topologies are refused when the pipeline is made.
        _ => {}
    }
}
