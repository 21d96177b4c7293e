//! The programmable stages: a [`Shader`] turns a vertex into a clip-space position and varyings, and
//! shades fragments a 2x2 [`Quad`] at a time so it can take fine derivatives, as GPU fragment shaders do.

use glam::Vec4;

/// Values interpolated from vertices to fragments: the clipper blends them with one parameter, the
/// rasterizer with perspective-correct barycentrics. Implemented for `[f32; N]`.
pub trait Varyings: Copy + Send + Sync + 'static {
    /// `a + t * (b - a)`, per component (the clipper's blend).
    #[must_use]
    fn lerp(a: &Self, b: &Self, t: f32) -> Self;
    /// `a - b`, per component.
    #[must_use]
    fn sub(a: &Self, b: &Self) -> Self;
    /// `v0 + b1 * d1 + b2 * d2`, per component, in that order: a constant attribute stays exact.
    #[must_use]
    fn interpolate(v0: &Self, d1: &Self, d2: &Self, b1: f32, b2: f32) -> Self;
    /// How many f32 components it has.
    const COMPONENTS: usize;
    /// Component `j`.
    #[must_use]
    fn component(&self, j: usize) -> f32;
    /// The value whose component `j` is `f(j)`.
    #[must_use]
    fn from_components(f: impl FnMut(usize) -> f32) -> Self;
}

impl<const N: usize> Varyings for [f32; N] {
    #[inline]
    fn lerp(a: &Self, b: &Self, t: f32) -> Self {
        std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
    }
    #[inline]
    fn sub(a: &Self, b: &Self) -> Self {
        std::array::from_fn(|i| a[i] - b[i])
    }
    #[inline]
    fn interpolate(v0: &Self, d1: &Self, d2: &Self, b1: f32, b2: f32) -> Self {
        std::array::from_fn(|i| v0[i] + b1 * d1[i] + b2 * d2[i])
    }
    const COMPONENTS: usize = N;
    #[inline]
    fn component(&self, j: usize) -> f32 {
        self[j]
    }
    #[inline]
    fn from_components(f: impl FnMut(usize) -> f32) -> Self {
        std::array::from_fn(f)
    }
}

/// A 2x2 block of fragments. Lanes are numbered `0 = (x, y)`, `1 = (x + 1, y)`, `2 = (x, y + 1)`,
/// `3 = (x + 1, y + 1)`; `x` and `y` are even. Lanes not in `live` are helpers: their varyings are
/// extrapolated from the same plane equations and they exist only for derivatives.
#[derive(Clone, Copy, Debug)]
pub struct Quad<V> {
    /// Column of lane 0 (even).
    pub x: u32,
    /// Row of lane 0 (even).
    pub y: u32,
    /// Bit i set: lane i is covered, passed the depth test, and its output is written.
    pub live: u8,
    /// Each lane's interpolated varyings (helpers' extrapolated).
    pub varyings: [V; 4],
    /// Each lane's depth (z/w interpolated in screen space, clamped to [0, 1]).
    pub depth: [f32; 4],
}

impl<V> Quad<V> {
    /// The pixel of lane `i`.
    #[must_use]
    pub fn lane_position(&self, i: usize) -> (u32, u32) {
        (self.x + (i as u32 & 1), self.y + (i as u32 >> 1))
    }

    /// True when lane `i` is a helper lane.
    #[must_use]
    pub fn is_helper(&self, i: usize) -> bool {
        self.live & (1 << i) == 0
    }
}

/// WGSL `dpdxFine` over a quad's four lane values: the difference along the lane's row.
#[inline]
#[must_use]
pub fn dpdx_fine(v: [f32; 4]) -> [f32; 4] {
    let top = v[1] - v[0];
    let bottom = v[3] - v[2];
    [top, top, bottom, bottom]
}

/// WGSL `dpdyFine` over a quad's four lane values: the difference along the lane's column.
#[inline]
#[must_use]
pub fn dpdy_fine(v: [f32; 4]) -> [f32; 4] {
    let left = v[2] - v[0];
    let right = v[3] - v[1];
    [left, right, left, right]
}

/// The most quads [`Shader::fragment_batch`] is given at once (a 64-pixel tile row).
pub const MAX_BATCH_QUADS: usize = 32;

/// Their lanes: four a quad.
pub const MAX_BATCH_LANES: usize = 4 * MAX_BATCH_QUADS;

/// A vertex and a fragment stage.
pub trait Shader: Sync {
    /// One vertex's input.
    type Vertex: Sync;
    /// What the vertex stage passes to the fragment stage.
    type Varyings: Varyings;

    /// Returns the clip-space position and the varyings of one vertex.
    fn vertex(&self, input: &Self::Vertex) -> (Vec4, Self::Varyings);

    /// Returns the linear colour of each of the quad's four lanes (helper lanes' results are
    /// discarded, but they must not panic on extrapolated varyings).
    fn fragment(&self, quad: &Quad<Self::Varyings>) -> [Vec4; 4];

    /// Shades several quads of one triangle at once: `out[k]` must be exactly `fragment(&quads[k])`.
    /// The rasterizer hands over a row of quads at a time so that a shader can work on their lanes
    /// side by side (structure of arrays, which the compiler turns into SIMD); the default shades
    /// them one by one. At most [`MAX_BATCH_QUADS`] at a time.
    fn fragment_batch(&self, quads: &[Quad<Self::Varyings>], out: &mut [[Vec4; 4]]) {
        for (q, o) in quads.iter().zip(out) {
            *o = self.fragment(q);
        }
    }

    /// Whether [`fragment_lanes`](Self::fragment_lanes) reads the varyings from the lanes alone: the
    /// rasterizer then leaves the quads' `varyings` unset.
    const READS_LANES: bool = false;

    /// [`fragment_batch`](Self::fragment_batch) with the varyings also given as lanes, and the
    /// colours returned as lanes: `lanes[j][4 * k + i]` is component `j` of lane `i` of `quads[k]`,
    /// the same values, and `out[c][4 * k + i]` must be channel `c` of `fragment(&quads[k])[i]`.
    fn fragment_lanes(&self, quads: &[Quad<Self::Varyings>], lanes: &VaryingLanes, out: &mut ColorLanes) {
        let _ = lanes;
        let mut colours = [[Vec4::ZERO; 4]; MAX_BATCH_QUADS];
        self.fragment_batch(quads, &mut colours[..quads.len()]);
        for (k, quad) in colours[..quads.len()].iter().enumerate() {
            store_quad(out, k, quad.map(|c| c.to_array()));
        }
    }
}

/// Quad `k` of `quads` with its varyings read from `lanes` (the quads a shader that reads lanes is
/// given leave their own `varyings` unset).
#[must_use]
pub(crate) fn quad_from_lanes<V: Varyings>(quads: &[Quad<V>], lanes: &VaryingLanes, k: usize) -> Quad<V> {
    let varyings = std::array::from_fn(|i| V::from_components(|j| lanes[j][4 * k + i]));
    Quad { varyings, ..quads[k] }
}

/// Quad `k`'s four colours into lanes `4 * k..4 * k + 4` of `out`.
#[inline]
pub(crate) fn store_quad(out: &mut ColorLanes, k: usize, colours: [[f32; 4]; 4]) {
    for (i, colour) in colours.iter().enumerate() {
        for (channel, &value) in out.iter_mut().zip(colour) {
            channel[4 * k + i] = value;
        }
    }
}

/// `fragment` of every quad, its varyings read from `lanes`, into colour lanes: the quad-by-quad
/// path of a shader that reads lanes (its reference level, and what its lane loops do not cover).
pub(crate) fn fragment_from_lanes<S: Shader>(
    shader: &S,
    quads: &[Quad<S::Varyings>],
    lanes: &VaryingLanes,
    out: &mut ColorLanes,
) {
    for k in 0..quads.len() {
        store_quad(out, k, shader.fragment(&quad_from_lanes(quads, lanes, k)).map(|c| c.to_array()));
    }
}

/// The most varying components the rasterizer interpolates as lanes (more go lane by lane).
pub const MAX_LANE_COMPONENTS: usize = 8;

/// Varyings of a batch's lanes, one array per component (structure of arrays).
pub type VaryingLanes = [[f32; MAX_BATCH_LANES]; MAX_LANE_COMPONENTS];

/// Colours of a batch's lanes, one array per channel (r, g, b, a): linear values.
pub type ColorLanes = [[f32; MAX_BATCH_LANES]; 4];
