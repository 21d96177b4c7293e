//! Texture views: what a `wgpu::TextureViewDescriptor` selects of a texture, with wgpu's defaults
//! and checks ([`ViewDesc`]), and a view bound to a shader ([`BoundView`], the interpreter's
//! [`SampledView`]).

use wgpu::{TextureAspect, TextureDimension, TextureFormat, TextureViewDimension};

use super::format::{is_depth, is_integer};
use super::{SampleKind, TextureData};
use crate::backend::shader::{Lod, SampledView, SamplerState, ViewDimension};

/// The part of a texture a view selects, and how it reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ViewDesc {
    /// The texture's format, or its sRGB or linear twin listed in the texture's `view_formats`.
    pub format: TextureFormat,
    pub dimension: ViewDimension,
    pub base_mip: u32,
    pub mip_count: u32,
    pub base_layer: u32,
    /// Array layers (6 per cube).
    pub layer_count: u32,
    pub aspect: TextureAspect,
}

fn dimension_of(d: TextureViewDimension) -> ViewDimension {
    match d {
        TextureViewDimension::D1 => ViewDimension::D1,
        TextureViewDimension::D2 => ViewDimension::D2,
        TextureViewDimension::D2Array => ViewDimension::D2Array,
        TextureViewDimension::Cube => ViewDimension::Cube,
        TextureViewDimension::CubeArray => ViewDimension::CubeArray,
        TextureViewDimension::D3 => ViewDimension::D3,
    }
}

impl ViewDesc {
    /// The view `desc` asks of `texture`, with wgpu's defaults (the texture's format; 1D, 3D, or 2D
    /// with one layer, else 2D array; the remaining levels and layers) and checks.
    pub(crate) fn new(texture: &TextureData, desc: &wgpu::TextureViewDescriptor<'_>) -> Result<ViewDesc, String> {
        let name = desc.label.unwrap_or("");
        let err = |what: String| Err(format!("texture view `{name}`: {what}"));
        let tf = texture.format();
        let format = desc.format.unwrap_or(tf);
        if format != tf
            && (format.remove_srgb_suffix() != tf.remove_srgb_suffix() || !texture.view_formats().contains(&format))
        {
            return err(format!("format {format:?} is not {tf:?} nor one of the texture's view formats"));
        }
        match desc.aspect {
            TextureAspect::All => {}
            TextureAspect::DepthOnly if is_depth(tf) => {}
            a => return err(format!("aspect {a:?} does not exist in {tf:?}")),
        }
        let layers = texture.array_layer_count();
        let dimension = match desc.dimension {
            Some(d) => dimension_of(d),
            None => match texture.dimension() {
                TextureDimension::D1 => ViewDimension::D1,
                TextureDimension::D3 => ViewDimension::D3,
                TextureDimension::D2 if layers == 1 => ViewDimension::D2,
                TextureDimension::D2 => ViewDimension::D2Array,
            },
        };
        let fits = match dimension {
            ViewDimension::D1 => texture.dimension() == TextureDimension::D1,
            ViewDimension::D3 => texture.dimension() == TextureDimension::D3,
            _ => texture.dimension() == TextureDimension::D2,
        };
        if !fits {
            return err(format!("a {dimension:?} view of a {:?} texture", texture.dimension()));
        }
        let levels = texture.mip_level_count();
        let base_mip = desc.base_mip_level;
        if base_mip >= levels {
            return err(format!("base mip level {base_mip} of {levels} levels"));
        }
        let mip_count = desc.mip_level_count.unwrap_or(levels - base_mip);
        if mip_count == 0 || mip_count > levels - base_mip {
            return err(format!("{mip_count} mip levels from {base_mip} of {levels}"));
        }
        let base_layer = desc.base_array_layer;
        if base_layer >= layers {
            return err(format!("base array layer {base_layer} of {layers} layers"));
        }
        let layer_count = desc.array_layer_count.unwrap_or(layers - base_layer);
        if layer_count == 0 || layer_count > layers - base_layer {
            return err(format!("{layer_count} array layers from {base_layer} of {layers}"));
        }
        let ok = match dimension {
            ViewDimension::D1 | ViewDimension::D2 | ViewDimension::D3 => layer_count == 1,
            ViewDimension::D2Array => true,
            ViewDimension::Cube => layer_count == 6,
            ViewDimension::CubeArray => layer_count.is_multiple_of(6),
        };
        if !ok {
            return err(format!("{layer_count} array layers for a {dimension:?} view"));
        }
        let size = texture.size();
        if matches!(dimension, ViewDimension::Cube | ViewDimension::CubeArray) && size.width != size.height {
            return err(format!("a cube view of {}x{} (not square) faces", size.width, size.height));
        }
        Ok(ViewDesc { format, dimension, base_mip, mip_count, base_layer, layer_count, aspect: desc.aspect })
    }
}

/// A view bound to a shader: what the interpreter samples.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BoundView<'a> {
    pub data: &'a TextureData,
    pub view: ViewDesc,
}

impl BoundView<'_> {
    /// The decoded texels of view level `level`, plane `z` (a layer or slice of the view; cube
    /// faces are layers), empty outside the view.
    pub(super) fn plane(&self, level: u32, z: u32) -> &[[u32; 4]] {
        if level >= self.view.mip_count {
            return &[];
        }
        let z = match self.view.dimension {
            ViewDimension::D3 => z,
            _ if z >= self.view.layer_count => return &[],
            _ => self.view.base_layer + z,
        };
        self.data.decoded(self.view.format, self.view.base_mip + level, z)
    }

    /// Width, height and depth (slices for 3D, else 1) of view level `level`; zeros past the last.
    pub(super) fn extent(&self, level: u32) -> [u32; 3] {
        if level >= self.view.mip_count {
            return [0; 3];
        }
        self.data.mip_size(self.view.base_mip + level).map_or([0; 3], |e| match self.view.dimension {
            ViewDimension::D3 => [e.width, e.height, e.depth_or_array_layers],
            _ => [e.width, e.height, 1],
        })
    }

    /// Whether taps are read without filtering: integer formats, and depth outside comparisons, which
    /// wgpu lets no filtering sampler reach (so nearest, never a panic).
    pub(super) fn unfilterable(&self, compare: bool) -> bool {
        // 32-bit floats filter: the adapter has FLOAT32_FILTERABLE, and a bind group on a device
        // without it refuses them where a filtering sampler could reach them.
        self.is_integer() || (is_depth(self.view.format) && !compare)
    }

    /// Whether the view's format holds integers: from the texture's stored info when the view reads
    /// the texture's own format (`format_info` is a long match, and sampling asks per call).
    pub(super) fn is_integer(&self) -> bool {
        let f = self.view.format;
        if f == self.data.format() {
            matches!(self.data.format_info().sample, SampleKind::Uint | SampleKind::Sint)
        } else {
            is_integer(f)
        }
    }
}

impl SampledView for BoundView<'_> {
    /// Depth-or-layers: a 3D level's depth, a 2D array's layers, a cube array's cubes, else 1.
    fn size(&self, level: u32) -> [u32; 3] {
        let [w, h, d] = self.extent(level);
        match self.view.dimension {
            ViewDimension::D3 => [w, h, d],
            ViewDimension::D1 => [w, (w > 0).into(), (w > 0).into()],
            _ if w == 0 => [0; 3],
            _ => [w, h, self.layer_count()],
        }
    }

    fn level_count(&self) -> u32 {
        self.view.mip_count
    }

    /// Array elements the shader indexes: a 2D array's layers, a cube array's cubes, else 1.
    fn layer_count(&self) -> u32 {
        match self.view.dimension {
            ViewDimension::D2Array => self.view.layer_count,
            ViewDimension::CubeArray => self.view.layer_count / 6,
            _ => 1,
        }
    }

    fn load(&self, coords: [i32; 3], layer: i32, level: i32) -> [u32; 4] {
        let Ok(level) = u32::try_from(level) else { return [0; 4] };
        let [w, h, d] = self.extent(level);
        let inside = |c: i32, n: u32| u32::try_from(c).ok().filter(|&c| c < n);
        let (x, y) = match self.view.dimension {
            ViewDimension::D1 => (inside(coords[0], w), Some(0)),
            _ => (inside(coords[0], w), inside(coords[1], h)),
        };
        let z = match self.view.dimension {
            ViewDimension::D3 => inside(coords[2], d),
            ViewDimension::D2Array => u32::try_from(layer).ok(),
            // Cubes are not loaded in WGSL; a cube view's face as a layer, should one ask.
            ViewDimension::Cube | ViewDimension::CubeArray => u32::try_from(layer).ok(),
            _ => Some(0),
        };
        let (Some(x), Some(y), Some(z)) = (x, y, z) else { return [0; 4] };
        self.plane(level, z).get(y as usize * w as usize + x as usize).copied().unwrap_or([0; 4])
    }

    fn sample_quad(
        &self,
        sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        lod: Lod,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        super::sample::sample_quad(self, sampler, coords, layers, lod, offset, depth_ref)
    }

    fn sample_lanes(
        &self,
        sampler: &SamplerState,
        coords: [&[u32]; 3],
        bias: Option<&[u32]>,
        active: u128,
        n: usize,
        out: &mut [&mut [u32]; 4],
    ) -> bool {
        super::cube_lanes::sample(self, sampler, coords, bias, active, n, out)
    }

    fn gather_quad(
        &self,
        sampler: &SamplerState,
        coords: &[[f32; 3]; 4],
        layers: [i32; 4],
        component: u32,
        offset: [i32; 3],
        depth_ref: Option<[f32; 4]>,
    ) -> [[f32; 4]; 4] {
        super::sample::gather_quad(self, sampler, coords, layers, component, offset, depth_ref)
    }
}
