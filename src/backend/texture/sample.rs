//! Sampling a bound view by the oracle's rules: 1D, 2D and 3D taps and weights as
//! `Texture2D::sample_level` computes them (docs/DESIGN.md §4), cube maps as `CubeMap::sample_linear`
//! (§3.2-3.3: faces by `select_face`, taps across edges by `resolve_texel`, the corner rule), the
//! level of detail as `Texture2D::lod_quad` and `CubeTexture::lod_quad` (§3.4) and levels by
//! `Sampler::select`; plus what wgpu samplers add: clamp-to-border, texel offsets, comparison and
//! gathers. Only IEEE + - * / floor min max and comparisons, in a fixed order (§7).

use std::cell::Cell;

use glam::Vec3;
use wgpu::{AddressMode as Wrap, CompareFunction, SamplerBorderColor, TextureFormat};

use super::BoundView;
// Vulkan's depth comparison `reference OP texel` is the depth test's rule.
use crate::backend::depth::passes;
use crate::backend::shader::{Lod, SamplerState, ViewDimension};
use crate::cube::{cube_lod, cube_lod_x4, direction_to_face, face_coords, resolve_texel, select_face, CubeFace};
use crate::math::{filter_weight, floor};
use crate::pipeline::shader::{dpdx_fine, dpdy_fine};
use crate::texture::{lod_from_derivatives, log2, AddressMode, FilterMode, MipmapFilterMode, Sampler};

/// A plane looked up: (view level, plane, texels).
type PlaneMemo<'b> = Cell<(u32, u32, &'b [[u32; 4]])>;

/// One call's fixed state: the view, how taps wrap, the border, and the lane's comparison.
pub(super) struct Taps<'a, 'b> {
    view: &'b BoundView<'a>,
    /// Per axis; `None` is clamp-to-border.
    modes: [Option<AddressMode>; 3],
    border: [f32; 4],
    /// The compare function and the (clamped) reference: each tap becomes (pass, 0, 0, 0).
    compare: Option<(CompareFunction, f32)>,
    /// Whether the format is fixed-point depth (its reference clamps to [0, 1]).
    unorm_depth: bool,
    compare_fn: CompareFunction,
    /// The last plane and extent read per level parity: a trilinear lane alternates two adjacent
    /// levels, and a quad's taps mostly share them; the lookups (a `OnceLock` each) are not free.
    planes: [PlaneMemo<'b>; 2],
    extents: [Cell<(u32, [u32; 3])>; 2],
}

pub(super) fn lerp(x: [f32; 4], y: [f32; 4], w: f32) -> [f32; 4] {
    std::array::from_fn(|c| x[c] + (y[c] - x[c]) * w)
}

/// The oracle's saturating texel coordinate: NaN reads 0, huge values clamp before wrapping.
fn coord(v: f32) -> i64 {
    (floor(v) as i64).clamp(-(1 << 40), 1 << 40)
}

impl<'a, 'b> Taps<'a, 'b> {
    pub(super) fn new(view: &'b BoundView<'a>, sampler: &SamplerState) -> Self {
        let modes = sampler.address_modes.map(|m| match m {
            Wrap::ClampToEdge => Some(AddressMode::ClampToEdge),
            Wrap::Repeat => Some(AddressMode::Repeat),
            Wrap::MirrorRepeat => Some(AddressMode::MirrorRepeat),
            Wrap::ClampToBorder => None,
        });
        let format = view.view.format;
        // Integer formats hold bit patterns: their border's 1 is the integer 1.
        let one = if view.is_integer() { f32::from_bits(1) } else { 1.0 };
        let border = match sampler.border_color {
            Some(SamplerBorderColor::OpaqueBlack) => [0.0, 0.0, 0.0, one],
            Some(SamplerBorderColor::OpaqueWhite) => [one; 4],
            _ => [0.0; 4],
        };
        // Vulkan: a fixed-point depth format clamps the reference to [0, 1].
        let unorm_depth = matches!(format, TextureFormat::Depth16Unorm | TextureFormat::Depth24Plus);
        Taps {
            view,
            modes,
            border,
            compare: None,
            unorm_depth,
            compare_fn: sampler.compare.unwrap_or(CompareFunction::Always),
            planes: std::array::from_fn(|_| Cell::new((u32::MAX, u32::MAX, &[][..]))),
            extents: std::array::from_fn(|_| Cell::new((u32::MAX, [0; 3]))),
        }
    }

    /// Sets the lane's depth reference (`None`: no comparison).
    fn set_reference(&mut self, depth_ref: Option<f32>) {
        self.compare = depth_ref.map(|r| {
            let r = if !self.unorm_depth {
                r
            } else if r > 0.0 {
                r.min(1.0)
            } else {
                0.0
            };
            (self.compare_fn, r)
        });
    }

    /// [`BoundView::plane`], remembered.
    fn plane(&self, level: u32, z: u32) -> &'b [[u32; 4]] {
        let memo = &self.planes[(level & 1) as usize];
        let (l, k, p) = memo.get();
        if l == level && k == z {
            return p;
        }
        let p = self.view.plane(level, z);
        memo.set((level, z, p));
        p
    }

    /// [`BoundView::extent`], remembered.
    fn extent(&self, level: u32) -> [u32; 3] {
        let memo = &self.extents[(level & 1) as usize];
        let (l, e) = memo.get();
        if l == level {
            return e;
        }
        let e = self.view.extent(level);
        memo.set((level, e));
        e
    }

    /// Texel `i` of plane `p`, as the filter sees it.
    fn texel(&self, p: &[[u32; 4]], i: usize) -> [f32; 4] {
        self.map(p.get(i).copied().unwrap_or([0; 4]).map(f32::from_bits))
    }

    /// A tap's value as the filter sees it.
    fn map(&self, t: [f32; 4]) -> [f32; 4] {
        match self.compare {
            Some((f, r)) => [if passes(f, r, t[0]) { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0],
            None => t,
        }
    }

    /// Texel (x, y) of plane `z` of view level `level`; `None` coordinates read the border.
    fn fetch(&self, level: u32, z: u32, x: Option<i64>, y: Option<i64>, w: u32) -> [f32; 4] {
        let (Some(x), Some(y)) = (x, y) else { return self.map(self.border) };
        self.texel(self.plane(level, z), y as usize * w as usize + x as usize)
    }

    fn wrap(&self, axis: usize, i: i64, n: u32) -> Option<i64> {
        let n = i64::from(n);
        match self.modes[axis] {
            Some(m) => Some(m.wrap(i, n)),
            None => (0..n).contains(&i).then_some(i),
        }
    }

    /// The two taps and the weight of linear filtering along `axis` (`Texture2D::sample_level`:
    /// `u = s * n - 0.5`, taps `floor(u)` and the next, weight `u - floor(u)`), offset by `off`.
    fn linear_axis(&self, axis: usize, s: f32, n: u32, off: i32) -> (Option<i64>, Option<i64>, f32) {
        let u = s * n as f32 - 0.5;
        let fu = floor(u);
        let i = coord(u) + i64::from(off);
        (self.wrap(axis, i, n), self.wrap(axis, i + 1, n), filter_weight(u, fu))
    }

    /// One level of a 1D, 2D (array `layer`) or 3D view at `c` with `filter`.
    fn level(&self, level: u32, layer: u32, c: [f32; 3], filter: FilterMode, off: [i32; 3]) -> [f32; 4] {
        let [w, h, d] = self.extent(level);
        if w == 0 || h == 0 || d == 0 {
            return [0.0; 4];
        }
        let n = [w, h, d];
        let dims = match self.view.view.dimension {
            ViewDimension::D1 => 1,
            ViewDimension::D3 => 3,
            _ => 2,
        };
        // The plane of 3D slice index `k`, or the layer.
        let plane = |k: Option<i64>| if dims == 3 { k.map(|k| k as u32) } else { Some(layer) };
        let read = |x: Option<i64>, y: Option<i64>, k: Option<i64>| match plane(k) {
            Some(z) => self.fetch(level, z, x, y, w),
            None => self.map(self.border),
        };
        match filter {
            FilterMode::Nearest => {
                let at = |k: usize| {
                    if k < dims {
                        self.wrap(k, coord(c[k] * n[k] as f32) + i64::from(off[k]), n[k])
                    } else {
                        Some(0)
                    }
                };
                read(at(0), at(1), at(2))
            }
            FilterMode::Linear => {
                let at =
                    |k: usize| if k < dims { self.linear_axis(k, c[k], n[k], off[k]) } else { (Some(0), Some(0), 0.0) };
                let (x, y, z) = (at(0), at(1), at(2));
                // Nested lerps in the oracle's order: along u in each row, then v, then w.
                let slice = |k: Option<i64>| {
                    let top = lerp(read(x.0, y.0, k), read(x.1, y.0, k), x.2);
                    if dims == 1 {
                        return top;
                    }
                    let bottom = lerp(read(x.0, y.1, k), read(x.1, y.1, k), x.2);
                    lerp(top, bottom, y.2)
                };
                let near = slice(z.0);
                if dims < 3 {
                    near
                } else {
                    lerp(near, slice(z.1), z.2)
                }
            }
        }
    }

    /// The bilinear footprint of face coordinates `(face, s, t)` (`direction_to_face`) on an
    /// `n`-texel cube level: the four taps (i0j0, i1j0, i0j1, i1j1), cube `cube`'s faces, with the
    /// corner rule, and the weights (`CubeMap::sample_linear`, docs/DESIGN.md §3.3).
    fn cube_footprint(&self, level: u32, cube: u32, fst: FaceCoord, n: u32) -> ([[f32; 4]; 4], f32, f32) {
        let (face, s, t) = fst;
        let size = i64::from(n);
        let nf = n as f32;
        let u = s * nf - 0.5;
        let v = t * nf - 0.5;
        let fu = floor(u);
        let fv = floor(v);
        let a = filter_weight(u, fu);
        let b = filter_weight(v, fv);
        let i0 = (fu as i64).clamp(-1, size - 1);
        let j0 = (fv as i64).clamp(-1, size - 1);
        if i0 >= 0 && j0 >= 0 && i0 + 1 < size && j0 + 1 < size {
            // All four inside the face: `resolve_texel` would return each unchanged.
            let p = self.plane(level, cube * 6 + face.index() as u32);
            let (w, i, j) = (n as usize, i0 as usize, j0 as usize);
            let (r0, r1) = (j * w + i, (j + 1) * w + i);
            return ([self.texel(p, r0), self.texel(p, r0 + 1), self.texel(p, r1), self.texel(p, r1 + 1)], a, b);
        }
        let taps = [(i0, j0), (i0 + 1, j0), (i0, j0 + 1), (i0 + 1, j0 + 1)];
        let mut t = [[0.0f32; 4]; 4];
        let mut corner = None;
        for (k, &(i, j)) in taps.iter().enumerate() {
            match resolve_texel(face, i, j, size) {
                Some((f, x, y)) => t[k] = self.fetch(level, cube * 6 + f.index() as u32, Some(x), Some(y), n),
                None => corner = Some(k),
            }
        }
        if let Some(c) = corner {
            // The dropped tap stands in as the mean of the other three, as an offset from one.
            let [p, q, r] = [(c + 1) % 4, (c + 2) % 4, (c + 3) % 4].map(|k| t[k]);
            t[c] = std::array::from_fn(|ch| p[ch] + ((q[ch] - p[ch]) + (r[ch] - p[ch])) / 3.0);
        }
        (t, a, b)
    }

    /// One level of a cube (array) view at face coordinates `fst` (`direction_to_face`).
    pub(super) fn cube_level(&self, level: u32, cube: u32, fst: FaceCoord, filter: FilterMode) -> [f32; 4] {
        let n = self.extent(level)[0];
        if n == 0 {
            return [0.0; 4];
        }
        match filter {
            FilterMode::Nearest => {
                // `nearest_texel`, from the lane's face coordinates.
                let (face, s, t) = fst;
                let (nf, last) = (n as f32, i64::from(n) - 1);
                let i = (floor(s * nf) as i64).clamp(0, last);
                let j = (floor(t * nf) as i64).clamp(0, last);
                self.fetch(level, cube * 6 + face.index() as u32, Some(i), Some(j), n)
            }
            FilterMode::Linear => {
                let ([t00, t10, t01, t11], a, b) = self.cube_footprint(level, cube, fst, n);
                lerp(lerp(t00, t10, a), lerp(t01, t11, a), b)
            }
        }
    }
}

/// A direction's face and face coordinates (s, t), as `direction_to_face` gives them.
pub(super) type FaceCoord = (CubeFace, f32, f32);

/// Whether `dimension` is a cube or cube array.
fn is_cube(dimension: ViewDimension) -> bool {
    matches!(dimension, ViewDimension::Cube | ViewDimension::CubeArray)
}

/// Lane `l`'s array element, clamped to the view's (WGSL), and 0 for views without layers.
fn layer_of(view: &BoundView<'_>, layer: i32) -> u32 {
    match view.view.dimension {
        ViewDimension::D2Array | ViewDimension::CubeArray => {
            let count = crate::backend::shader::SampledView::layer_count(view);
            layer.clamp(0, i32::try_from(count.saturating_sub(1)).unwrap_or(i32::MAX)) as u32
        }
        _ => 0,
    }
}

/// The level of detail of one lane from its screen derivatives `dx`, `dy` (texture coordinates, or
/// a cube's direction), in texels of the view's level 0, of size `size`.
#[inline(always)]
fn lambda(dimension: ViewDimension, size: [f32; 3], c: [f32; 3], dx: [f32; 3], dy: [f32; 3]) -> f32 {
    let [w, h, d] = size;
    match dimension {
        ViewDimension::Cube | ViewDimension::CubeArray => cube_lod(Vec3::from_array(c), dx, dy, w),
        ViewDimension::D1 => lod_from_derivatives(dx[0] * w, 0.0, dy[0] * w, 0.0),
        ViewDimension::D2 | ViewDimension::D2Array => lod_from_derivatives(dx[0] * w, dx[1] * h, dy[0] * w, dy[1] * h),
        ViewDimension::D3 => {
            let (ux, vx, wx) = (dx[0] * w, dx[1] * h, dx[2] * d);
            let (uy, vy, wy) = (dy[0] * w, dy[1] * h, dy[2] * d);
            let rx = ux * ux + vx * vx + wx * wx;
            let ry = uy * uy + vy * vy + wy * wy;
            0.5 * log2(rx.max(ry))
        }
    }
}

/// The oracle's sampler for level selection (`Sampler::select`), nearest throughout where the
/// format cannot be filtered.
pub(super) fn oracle_sampler(s: &SamplerState, unfilterable: bool) -> Sampler {
    let filter = |f: wgpu::FilterMode| match f {
        wgpu::FilterMode::Linear if !unfilterable => FilterMode::Linear,
        _ => FilterMode::Nearest,
    };
    Sampler {
        address_mode_u: AddressMode::ClampToEdge,
        address_mode_v: AddressMode::ClampToEdge,
        mag_filter: filter(s.mag_filter),
        min_filter: filter(s.min_filter),
        mipmap_filter: match s.mipmap_filter {
            wgpu::MipmapFilterMode::Linear if !unfilterable => MipmapFilterMode::Linear,
            _ => MipmapFilterMode::Nearest,
        },
        lod_min_clamp: s.lod_min_clamp,
        lod_max_clamp: s.lod_max_clamp,
    }
}

/// [`SampledView::sample_quad`](crate::backend::shader::SampledView::sample_quad) of `view`.
pub(super) fn sample_quad(
    view: &BoundView<'_>,
    sampler: &SamplerState,
    coords: &[[f32; 3]; 4],
    layers: [i32; 4],
    lod: Lod,
    offset: [i32; 3],
    depth_ref: Option<[f32; 4]>,
) -> [[f32; 4]; 4] {
    let dimension = view.view.dimension;
    let mut coords = *coords;
    if dimension == ViewDimension::D1 {
        coords.iter_mut().for_each(|c| [c[1], c[2]] = [0.0, 0.0]);
    }
    let size = view.extent(0).map(|v| v as f32);
    let cube = is_cube(dimension);
    // A cube lane's face, selected once for its level of detail and its taps.
    let sel =
        if cube { coords.map(|c| select_face(Vec3::from_array(c))) } else { [(CubeFace::PositiveX, 0.0, 0.0, 0.0); 4] };
    let lambdas: [f32; 4] = match lod {
        Lod::Implicit { bias } => {
            let comp = |k: usize| coords.map(|c| c[k]);
            let dx = [dpdx_fine(comp(0)), dpdx_fine(comp(1)), dpdx_fine(comp(2))];
            let dy = [dpdy_fine(comp(0)), dpdy_fine(comp(1)), dpdy_fine(comp(2))];
            if cube {
                let lod = cube_lod_x4(
                    sel,
                    std::array::from_fn(|l| dx.map(|d| d[l])),
                    std::array::from_fn(|l| dy.map(|d| d[l])),
                    size[0],
                );
                std::array::from_fn(|l| lod[l] + bias[l])
            } else {
                std::array::from_fn(|l| {
                    lambda(dimension, size, coords[l], dx.map(|d| d[l]), dy.map(|d| d[l])) + bias[l]
                })
            }
        }
        Lod::Level(level) => level,
        Lod::Gradient { ddx, ddy } if cube => cube_lod_x4(sel, ddx, ddy, size[0]),
        Lod::Gradient { ddx, ddy } => std::array::from_fn(|l| lambda(dimension, size, coords[l], ddx[l], ddy[l])),
    };
    let oracle = oracle_sampler(sampler, view.unfilterable(depth_ref.is_some()));
    let levels = view.view.mip_count as usize;
    let mut taps = Taps::new(view, sampler);
    std::array::from_fn(|l| {
        taps.set_reference(depth_ref.map(|r| r[l]));
        let layer = layer_of(view, layers[l]);
        // The face is the same at every level.
        let fst = face_coords(sel[l]);
        let at = |level: usize, filter: FilterMode| {
            if cube {
                taps.cube_level(level as u32, layer, fst, filter)
            } else {
                taps.level(level as u32, layer, coords[l], filter, offset)
            }
        };
        let (filter, lo, hi, frac) = oracle.select(lambdas[l], levels);
        let a = at(lo, filter);
        let v = if hi == lo || frac == 0.0 { a } else { lerp(a, at(hi, filter), frac) };
        if depth_ref.is_some() {
            [v[0], 0.0, 0.0, 0.0]
        } else {
            v
        }
    })
}

/// [`SampledView::gather_quad`](crate::backend::shader::SampledView::gather_quad) of `view`: the
/// level-0 bilinear footprint's `component` (a depth format's depth, or the comparison's result),
/// in WGSL's order (i0j1, i1j1, i1j0, i0j0). 1D and 3D views gather nothing (zeros).
pub(super) fn gather_quad(
    view: &BoundView<'_>,
    sampler: &SamplerState,
    coords: &[[f32; 3]; 4],
    layers: [i32; 4],
    component: u32,
    offset: [i32; 3],
    depth_ref: Option<[f32; 4]>,
) -> [[f32; 4]; 4] {
    let dimension = view.view.dimension;
    let c =
        if depth_ref.is_some() || super::format::is_depth(view.view.format) { 0 } else { component.min(3) as usize };
    let mut taps = Taps::new(view, sampler);
    std::array::from_fn(|l| {
        taps.set_reference(depth_ref.map(|r| r[l]));
        let layer = layer_of(view, layers[l]);
        let [t00, t10, t01, t11] = if is_cube(dimension) {
            let n = view.extent(0)[0];
            if n == 0 {
                return [0.0; 4];
            }
            taps.cube_footprint(0, layer, direction_to_face(Vec3::from_array(coords[l])), n).0
        } else if matches!(dimension, ViewDimension::D2 | ViewDimension::D2Array) {
            let [w, h, _] = view.extent(0);
            if w == 0 || h == 0 {
                return [0.0; 4];
            }
            let x = taps.linear_axis(0, coords[l][0], w, offset[0]);
            let y = taps.linear_axis(1, coords[l][1], h, offset[1]);
            let read = |i, j| taps.fetch(0, layer, i, j, w);
            [read(x.0, y.0), read(x.1, y.0), read(x.0, y.1), read(x.1, y.1)]
        } else {
            return [0.0; 4];
        };
        [t01[c], t11[c], t10[c], t00[c]]
    })
}
