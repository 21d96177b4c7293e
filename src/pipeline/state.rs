//! Pipeline state, mirroring wgpu's types one to one.
//!
//! Names and semantics follow wgpu (`CompareFunction::LessEqual` passes when the new fragment's depth is
//! less than or equal to the stored one; `FrontFace::Ccw` means counter-clockwise as seen on screen),
//! so that a wgpu pipeline descriptor maps onto a [`PipelineState`] field by field. The `const` presets
//! are the states the lecture uses.

use serde::Deserialize;

/// Which faces to discard (wgpu `PrimitiveState::cull_mode`: `None`, `Some(Face::Front)`,
/// `Some(Face::Back)`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CullMode {
    /// Nothing is culled.
    #[default]
    None,
    /// Front faces are culled.
    Front,
    /// Back faces are culled.
    Back,
}

/// Which winding is the front face, in framebuffer space as seen on screen (wgpu `FrontFace`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrontFace {
    /// Counter-clockwise on screen is front.
    #[default]
    Ccw,
    /// Clockwise on screen is front.
    Cw,
}

/// Depth comparison (wgpu `CompareFunction`): `new` is the fragment's depth, `stored` the buffer's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CompareFunction {
    /// Never passes.
    Never,
    /// Passes when the new value is less than the stored one.
    Less,
    /// Passes when they are equal.
    Equal,
    /// Passes when the new value is less than or equal to the stored one.
    LessEqual,
    /// Passes when the new value is greater.
    Greater,
    /// Passes when they differ.
    NotEqual,
    /// Passes when the new value is greater or equal.
    GreaterEqual,
    /// Always passes.
    Always,
}

impl CompareFunction {
    /// Every function, in wgpu's declaration order.
    pub const ALL: [CompareFunction; 8] = [
        CompareFunction::Never,
        CompareFunction::Less,
        CompareFunction::Equal,
        CompareFunction::LessEqual,
        CompareFunction::Greater,
        CompareFunction::NotEqual,
        CompareFunction::GreaterEqual,
        CompareFunction::Always,
    ];

    /// The same function by wgpu's name (the adapter's depth tests and comparison samplers).
    #[cfg(feature = "backend")]
    #[must_use]
    pub(crate) fn from_wgpu(f: wgpu::CompareFunction) -> Self {
        match f {
            wgpu::CompareFunction::Never => CompareFunction::Never,
            wgpu::CompareFunction::Less => CompareFunction::Less,
            wgpu::CompareFunction::Equal => CompareFunction::Equal,
            wgpu::CompareFunction::LessEqual => CompareFunction::LessEqual,
            wgpu::CompareFunction::Greater => CompareFunction::Greater,
            wgpu::CompareFunction::NotEqual => CompareFunction::NotEqual,
            wgpu::CompareFunction::GreaterEqual => CompareFunction::GreaterEqual,
            wgpu::CompareFunction::Always => CompareFunction::Always,
        }
    }

    /// Does a fragment at depth `new` pass against `stored`? IEEE comparisons: a NaN passes only
    /// `NotEqual` and `Always`, as on hardware that compares in IEEE float.
    #[inline]
    #[must_use]
    pub fn passes(self, new: f32, stored: f32) -> bool {
        match self {
            CompareFunction::Never => false,
            CompareFunction::Less => new < stored,
            CompareFunction::Equal => new == stored,
            CompareFunction::LessEqual => new <= stored,
            CompareFunction::Greater => new > stored,
            CompareFunction::NotEqual => new != stored,
            CompareFunction::GreaterEqual => new >= stored,
            CompareFunction::Always => true,
        }
    }
}

/// The primitive stage's state (wgpu `PrimitiveState`, triangle lists only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PrimitiveState {
    /// Which winding is the front.
    pub front_face: FrontFace,
    /// Which faces are culled.
    pub cull_mode: CullMode,
    /// Skip near/far clipping and clamp depth to [0, 1] instead (wgpu `unclipped_depth`).
    pub unclipped_depth: bool,
}

impl PrimitiveState {
    /// wgpu's default: counter-clockwise front faces, no culling, depth clipped.
    pub const DEFAULT: Self = Self { front_face: FrontFace::Ccw, cull_mode: CullMode::None, unclipped_depth: false };
}

impl Default for PrimitiveState {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Depth test and write (the depth half of wgpu `DepthStencilState`; the format is always
/// `depth32float`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DepthState {
    /// How a fragment's depth is compared with the stored depth.
    pub depth_compare: CompareFunction,
    /// Whether passing fragments write their depth.
    pub depth_write_enabled: bool,
}

impl DepthState {
    /// Ordinary opaque geometry: nearer wins, and writes.
    pub const LESS: Self = Self { depth_compare: CompareFunction::Less, depth_write_enabled: true };
    /// The lecture's sky: depth is exactly 1.0 (the clear value), so only less-equal lets it through
    /// where nothing nearer was drawn. It need not write: 1.0 is already there.
    pub const SKY: Self = Self { depth_compare: CompareFunction::LessEqual, depth_write_enabled: false };
    /// Transparent geometry: tested against opaque depth, never written.
    pub const TEST_ONLY: Self = Self { depth_compare: CompareFunction::Less, depth_write_enabled: false };
}

/// A blend factor (wgpu `BlendFactor`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlendFactor {
    /// 0.
    Zero,
    /// 1.
    One,
    /// The source colour.
    Src,
    /// 1 - the source colour.
    OneMinusSrc,
    /// The source alpha.
    SrcAlpha,
    /// 1 - the source alpha.
    OneMinusSrcAlpha,
    /// The destination colour.
    Dst,
    /// 1 - the destination colour.
    OneMinusDst,
    /// The destination alpha.
    DstAlpha,
    /// 1 - the destination alpha.
    OneMinusDstAlpha,
    /// min(source alpha, 1 - destination alpha) for colour, 1 for alpha.
    SrcAlphaSaturated,
    /// The blend constant.
    Constant,
    /// 1 - the blend constant.
    OneMinusConstant,
}

/// A blend operation (wgpu `BlendOperation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlendOperation {
    /// src * src_factor + dst * dst_factor.
    Add,
    /// src * src_factor - dst * dst_factor.
    Subtract,
    /// dst * dst_factor - src * src_factor.
    ReverseSubtract,
    /// min(src, dst), factors one.
    Min,
    /// max(src, dst), factors one.
    Max,
}

/// One channel group's blend equation (wgpu `BlendComponent`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BlendComponent {
    /// The source's factor.
    pub src_factor: BlendFactor,
    /// The destination's factor.
    pub dst_factor: BlendFactor,
    /// How the two are combined.
    pub operation: BlendOperation,
}

impl BlendComponent {
    /// The source replaces the destination.
    pub const REPLACE: Self =
        Self { src_factor: BlendFactor::One, dst_factor: BlendFactor::Zero, operation: BlendOperation::Add };
    /// Premultiplied "over": src + dst * (1 - src alpha).
    pub const OVER: Self = Self {
        src_factor: BlendFactor::One,
        dst_factor: BlendFactor::OneMinusSrcAlpha,
        operation: BlendOperation::Add,
    };
}

/// Colour and alpha blend equations (wgpu `BlendState`), on linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BlendState {
    /// How colour channels blend.
    pub color: BlendComponent,
    /// How alpha blends.
    pub alpha: BlendComponent,
}

impl BlendState {
    /// No blending: the source replaces the destination.
    pub const REPLACE: Self = Self { color: BlendComponent::REPLACE, alpha: BlendComponent::REPLACE };
    /// Straight alpha blending, as wgpu's `ALPHA_BLENDING`.
    pub const ALPHA_BLENDING: Self = Self {
        color: BlendComponent {
            src_factor: BlendFactor::SrcAlpha,
            dst_factor: BlendFactor::OneMinusSrcAlpha,
            operation: BlendOperation::Add,
        },
        alpha: BlendComponent::OVER,
    };
    /// Premultiplied alpha blending, as wgpu's `PREMULTIPLIED_ALPHA_BLENDING`.
    pub const PREMULTIPLIED_ALPHA_BLENDING: Self = Self { color: BlendComponent::OVER, alpha: BlendComponent::OVER };

    /// Blends `src` (the fragment's output) over `dst` (the stored value), per the Vulkan spec's
    /// "Blend Operations": `op(src * sf, dst * df)`, factors evaluated on the inputs as given (the
    /// caller clamps for unorm targets first, as Vulkan requires).
    #[must_use]
    pub fn blend(&self, src: [f32; 4], dst: [f32; 4], constant: [f32; 4]) -> [f32; 4] {
        let mut out = [0.0; 4];
        for (c, o) in out.iter_mut().enumerate() {
            let comp = if c < 3 { &self.color } else { &self.alpha };
            let sf = factor(comp.src_factor, c, &src, &dst, &constant);
            let df = factor(comp.dst_factor, c, &src, &dst, &constant);
            *o = match comp.operation {
                BlendOperation::Add => src[c] * sf + dst[c] * df,
                BlendOperation::Subtract => src[c] * sf - dst[c] * df,
                BlendOperation::ReverseSubtract => dst[c] * df - src[c] * sf,
                // Vulkan: min and max ignore the factors.
                BlendOperation::Min => src[c].min(dst[c]),
                BlendOperation::Max => src[c].max(dst[c]),
            };
        }
        out
    }
}

/// The numbers blend factors are evaluated in: the renderer's f32, and the spec verdict's f64 (one
/// table for both, so the verdict judges the rule the oracle runs).
pub(crate) trait BlendValue: Copy + std::ops::Sub<Output = Self> {
    const ZERO: Self;
    const ONE: Self;
    #[must_use]
    fn min(self, other: Self) -> Self;
}

impl BlendValue for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
}

impl BlendValue for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
}

/// The factor for channel `c` (0..3 colour, 3 alpha), Vulkan's "Blend Factors" table.
#[inline]
pub(crate) fn factor<T: BlendValue>(f: BlendFactor, c: usize, src: &[T; 4], dst: &[T; 4], k: &[T; 4]) -> T {
    let one = T::ONE;
    match f {
        BlendFactor::Zero => T::ZERO,
        BlendFactor::One => one,
        BlendFactor::Src => src[c],
        BlendFactor::OneMinusSrc => one - src[c],
        BlendFactor::SrcAlpha => src[3],
        BlendFactor::OneMinusSrcAlpha => one - src[3],
        BlendFactor::Dst => dst[c],
        BlendFactor::OneMinusDst => one - dst[c],
        BlendFactor::DstAlpha => dst[3],
        BlendFactor::OneMinusDstAlpha => one - dst[3],
        BlendFactor::SrcAlphaSaturated => {
            if c == 3 {
                one
            } else {
                src[3].min(one - dst[3])
            }
        }
        BlendFactor::Constant => k[c],
        BlendFactor::OneMinusConstant => one - k[c],
    }
}

/// Everything a draw needs besides its shader: wgpu's `RenderPipelineDescriptor` for one colour
/// target and an optional depth attachment, plus the pass's blend constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipelineState {
    /// Winding, culling and unclipped depth.
    pub primitive: PrimitiveState,
    /// `None`: no depth test and no depth write, as a wgpu pipeline without `depth_stencil`.
    pub depth: Option<DepthState>,
    /// `None` writes the fragment's colour unchanged (wgpu `blend: None`).
    pub blend: Option<BlendState>,
    /// wgpu `RenderPass::set_blend_constant`.
    pub blend_constant: [f32; 4],
}

impl PipelineState {
    /// Opaque objects: back faces culled, depth less with writes, no blending.
    pub const OPAQUE: Self = Self {
        primitive: PrimitiveState { front_face: FrontFace::Ccw, cull_mode: CullMode::Back, unclipped_depth: false },
        depth: Some(DepthState::LESS),
        blend: None,
        blend_constant: [0.0; 4],
    };
    /// The lecture's sky: the box is seen from inside, so cull front faces; depth less-equal.
    pub const SKY: Self = Self {
        primitive: PrimitiveState { front_face: FrontFace::Ccw, cull_mode: CullMode::Front, unclipped_depth: false },
        depth: Some(DepthState::SKY),
        blend: None,
        blend_constant: [0.0; 4],
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_functions_follow_wgpu() {
        let table = [
            (CompareFunction::Never, [false, false, false]),
            (CompareFunction::Less, [true, false, false]),
            (CompareFunction::Equal, [false, true, false]),
            (CompareFunction::LessEqual, [true, true, false]),
            (CompareFunction::Greater, [false, false, true]),
            (CompareFunction::NotEqual, [true, false, true]),
            (CompareFunction::GreaterEqual, [false, true, true]),
            (CompareFunction::Always, [true, true, true]),
        ];
        for (f, [lt, eq, gt]) in table {
            assert_eq!(f.passes(0.25, 0.5), lt, "{f:?} new < stored");
            assert_eq!(f.passes(0.5, 0.5), eq, "{f:?} new == stored");
            assert_eq!(f.passes(0.75, 0.5), gt, "{f:?} new > stored");
        }
    }

    #[test]
    fn blend_presets_match_wgpu() {
        let src = [1.0, 0.5, 0.25, 0.25];
        let dst = [0.0, 1.0, 0.5, 1.0];
        assert_eq!(BlendState::REPLACE.blend(src, dst, [0.0; 4]), src);
        // ALPHA_BLENDING: colour = src * a + dst * (1 - a); alpha = a + dst_a * (1 - a).
        assert_eq!(BlendState::ALPHA_BLENDING.blend(src, dst, [0.0; 4]), [0.25, 0.875, 0.4375, 1.0]);
        // Premultiplied: colour = src + dst * (1 - a).
        assert_eq!(BlendState::PREMULTIPLIED_ALPHA_BLENDING.blend(src, dst, [0.0; 4]), [1.0, 1.25, 0.625, 1.0]);
    }

    #[test]
    fn blend_operations_and_factors() {
        let comp = |s, d, op| BlendState {
            color: BlendComponent { src_factor: s, dst_factor: d, operation: op },
            alpha: BlendComponent::REPLACE,
        };
        let src = [0.5, 0.25, 1.0, 0.5];
        let dst = [0.25, 0.5, 0.5, 0.25];
        let k = [0.5, 0.5, 0.5, 0.5];
        let b = comp(BlendFactor::One, BlendFactor::One, BlendOperation::Subtract).blend(src, dst, k);
        assert_eq!(&b[..3], &[0.25, -0.25, 0.5]);
        let b = comp(BlendFactor::One, BlendFactor::One, BlendOperation::ReverseSubtract).blend(src, dst, k);
        assert_eq!(&b[..3], &[-0.25, 0.25, -0.5]);
        // Min and max ignore the factors.
        let b = comp(BlendFactor::Zero, BlendFactor::Zero, BlendOperation::Min).blend(src, dst, k);
        assert_eq!(&b[..3], &[0.25, 0.25, 0.5]);
        let b = comp(BlendFactor::Zero, BlendFactor::Zero, BlendOperation::Max).blend(src, dst, k);
        assert_eq!(&b[..3], &[0.5, 0.5, 1.0]);
        let b = comp(BlendFactor::Constant, BlendFactor::OneMinusDst, BlendOperation::Add).blend(src, dst, k);
        assert_eq!(&b[..3], &[0.25 + 0.1875, 0.125 + 0.25, 0.5 + 0.25]);
        // SrcAlphaSaturated: min(src_a, 1 - dst_a) for colour.
        let b = comp(BlendFactor::SrcAlphaSaturated, BlendFactor::Zero, BlendOperation::Add).blend(src, dst, k);
        assert_eq!(&b[..3], &[0.25, 0.125, 0.5]);
    }
}
