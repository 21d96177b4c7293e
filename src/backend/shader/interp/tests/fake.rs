//! A fake resource set whose texture view answers with what it was asked (coordinates, levels,
//! offsets), so sampling calls are checked too.

use std::collections::HashMap;
use std::sync::Mutex;

use crate::backend::shader::{Lod, Resources, SampledView, SamplerState, ViewDimension};

/// What the fake view was asked.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Call {
    Sample { coords: [[f32; 3]; 4], layers: [i32; 4], lod: Lod, offset: [i32; 3], depth_ref: Option<[f32; 4]> },
    Gather { coords: [[f32; 3]; 4], component: u32, offset: [i32; 3], depth_ref: Option<[f32; 4]> },
    Load { coords: [i32; 3], layer: i32, level: i32 },
}

pub(super) struct FakeView {
    pub(super) dim: ViewDimension,
    pub(super) calls: Mutex<Vec<Call>>,
}

impl FakeView {
    pub(super) fn new(dim: ViewDimension) -> FakeView {
        FakeView { dim, calls: Mutex::new(Vec::new()) }
    }
    pub(super) fn calls(&self) -> Vec<Call> {
        self.calls.lock().unwrap().clone()
    }
}

impl SampledView for FakeView {
    fn size(&self, level: u32) -> [u32; 3] {
        if level >= 5 {
            [0; 3]
        } else {
            [16 >> level, 8 >> level, 6]
        }
    }
    fn level_count(&self) -> u32 {
        5
    }
    fn layer_count(&self) -> u32 {
        // Cube arrays count cubes (the contract); every other fake counts six layers.
        if self.dim == ViewDimension::CubeArray {
            1
        } else {
            6
        }
    }
    fn load(&self, coords: [i32; 3], layer: i32, level: i32) -> [u32; 4] {
        self.calls.lock().unwrap().push(Call::Load { coords, layer, level });
        [coords[0] as f32, coords[1] as f32, layer as f32, level as f32].map(f32::to_bits)
    }
    /// Lane `l` gets `(u, v, lod, layer + 10 * offset.x + 100 * offset.y)`, where lod is `1000 + bias`
    /// for implicit, the level, or `ddx.x + 10 * ddy.y` for gradients; a comparison gives `ref + u`.
    fn sample_quad(
        &self,
        _sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        lod: Lod,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        self.calls.lock().unwrap().push(Call::Sample { coords: *coords, layers, lod, offset, depth_ref });
        std::array::from_fn(|l| {
            let lod = match lod {
                Lod::Implicit { bias } => 1000.0 + bias[l],
                Lod::Level(v) => v[l],
                Lod::Gradient { ddx, ddy } => ddx[l][0] + 10.0 * ddy[l][1],
            };
            match depth_ref {
                Some(d) => [d[l] + coords[l][0], 0.0, 0.0, 0.0],
                None => [
                    coords[l][0],
                    coords[l][1],
                    lod,
                    (layers[l] + 10 * offset[0] + 100 * offset[1]) as f32 + coords[l][2] * 1000.0,
                ],
            }
        })
    }
    fn gather_quad(
        &self,
        _sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        _layers: [i32; 4],
        component: u32,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        self.calls.lock().unwrap().push(Call::Gather { coords: *coords, component, offset, depth_ref });
        std::array::from_fn(|l| [coords[l][0], coords[l][1], component as f32, depth_ref.map_or(-1.0, |d| d[l])])
    }
}

#[derive(Default)]
pub(super) struct FakeRes {
    pub(super) buffers: HashMap<(u32, u32), Vec<u8>>,
    pub(super) textures: HashMap<(u32, u32), FakeView>,
    pub(super) samplers: HashMap<(u32, u32), SamplerState>,
}

impl Resources for FakeRes {
    fn buffer(&self, group: u32, binding: u32) -> Option<&[u8]> {
        self.buffers.get(&(group, binding)).map(|b| &b[..])
    }
    fn texture(&self, group: u32, binding: u32) -> Option<&dyn SampledView> {
        self.textures.get(&(group, binding)).map(|t| t as &dyn SampledView)
    }
    fn sampler(&self, group: u32, binding: u32) -> Option<&SamplerState> {
        self.samplers.get(&(group, binding))
    }
}

pub(super) fn sampler() -> SamplerState {
    SamplerState {
        address_modes: [wgpu::AddressMode::ClampToEdge; 3],
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        lod_min_clamp: 0.0,
        lod_max_clamp: 32.0,
        compare: None,
        border_color: None,
    }
}

pub(super) fn tex_res(dim: ViewDimension) -> FakeRes {
    let mut res = FakeRes::default();
    res.textures.insert((0, 0), FakeView::new(dim));
    res.samplers.insert((0, 1), sampler());
    res
}
