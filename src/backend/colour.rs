//! A fragment's colour write (docs/DESIGN.md §13.4): a target's format and blend constant worked out
//! once per draw, the blend and the write under the mask, and wgpu's blend and primitive state as the
//! oracle's.

use crate::backend::{formats, texture};
use crate::pipeline::encode::clamp_unorm;
use crate::pipeline::state::{
    BlendComponent, BlendFactor, BlendOperation, BlendState, CullMode, FrontFace, PrimitiveState,
};

/// What the colour write needs of a target, worked out once per draw, not per pixel: its format's
/// layout and the blend constant as it applies (Vulkan clamps it to [0, 1] for fixed-point
/// attachments, as the oracle's `RenderPass::draw` does once per draw).
#[derive(Clone, Copy, Debug)]
pub(super) struct TargetFormat {
    pub(super) format: wgpu::TextureFormat,
    pub(super) bpp: usize,
    integer: bool,
    unorm: bool,
    constant: [f32; 4],
}

impl TargetFormat {
    pub(super) fn of(format: wgpu::TextureFormat, constant: [f32; 4]) -> Self {
        let unorm = formats::is_unorm(format);
        TargetFormat {
            format,
            bpp: formats::bytes_per_texel(format),
            integer: texture::is_integer(format),
            unorm,
            constant: if unorm { clamp_unorm(constant) } else { constant },
        }
    }
}

/// Blends (float formats: in f32; unorm formats: the source clamped first, as Vulkan clamps for
/// fixed-point attachments) and writes one texel under the write mask.
pub(super) fn write_color(
    t: TargetFormat,
    texel: &mut [u8],
    value: [u32; 4],
    blend: Option<BlendState>,
    mask: wgpu::ColorWrites,
) {
    let format = t.format;
    let keep = |c: usize| {
        !mask.contains(match c {
            0 => wgpu::ColorWrites::RED,
            1 => wgpu::ColorWrites::GREEN,
            2 => wgpu::ColorWrites::BLUE,
            _ => wgpu::ColorWrites::ALPHA,
        })
    };
    if t.integer {
        let mut v = value;
        if mask != wgpu::ColorWrites::ALL {
            let old = texture::decode_texel(format, texel);
            for c in 0..4 {
                if keep(c) {
                    v[c] = old[c];
                }
            }
        }
        texture::encode_uint(format, v, texel);
        return;
    }
    let mut src = value.map(f32::from_bits);
    if t.unorm {
        src = clamp_unorm(src);
    }
    let needs_dst = blend.is_some() || mask != wgpu::ColorWrites::ALL;
    let dst = if needs_dst { texture::decode_color(format, texel) } else { [0.0; 4] };
    let mut out = match blend {
        Some(b) => b.blend(src, dst, t.constant),
        None => src,
    };
    if mask != wgpu::ColorWrites::ALL {
        for c in 0..4 {
            if keep(c) {
                out[c] = dst[c];
            }
        }
    }
    texture::encode_color(format, out, texel);
}

/// wgpu's blend state as the oracle's (the names are one to one; dual-source factors are refused when
/// the pipeline is made).
pub(crate) fn blend_state(b: &wgpu::BlendState) -> Option<BlendState> {
    let factor = |f: wgpu::BlendFactor| -> Option<BlendFactor> {
        Some(match f {
            wgpu::BlendFactor::Zero => BlendFactor::Zero,
            wgpu::BlendFactor::One => BlendFactor::One,
            wgpu::BlendFactor::Src => BlendFactor::Src,
            wgpu::BlendFactor::OneMinusSrc => BlendFactor::OneMinusSrc,
            wgpu::BlendFactor::SrcAlpha => BlendFactor::SrcAlpha,
            wgpu::BlendFactor::OneMinusSrcAlpha => BlendFactor::OneMinusSrcAlpha,
            wgpu::BlendFactor::Dst => BlendFactor::Dst,
            wgpu::BlendFactor::OneMinusDst => BlendFactor::OneMinusDst,
            wgpu::BlendFactor::DstAlpha => BlendFactor::DstAlpha,
            wgpu::BlendFactor::OneMinusDstAlpha => BlendFactor::OneMinusDstAlpha,
            wgpu::BlendFactor::SrcAlphaSaturated => BlendFactor::SrcAlphaSaturated,
            wgpu::BlendFactor::Constant => BlendFactor::Constant,
            wgpu::BlendFactor::OneMinusConstant => BlendFactor::OneMinusConstant,
            _ => return None,
        })
    };
    let op = |o: wgpu::BlendOperation| match o {
        wgpu::BlendOperation::Add => BlendOperation::Add,
        wgpu::BlendOperation::Subtract => BlendOperation::Subtract,
        wgpu::BlendOperation::ReverseSubtract => BlendOperation::ReverseSubtract,
        wgpu::BlendOperation::Min => BlendOperation::Min,
        wgpu::BlendOperation::Max => BlendOperation::Max,
    };
    let comp = |c: &wgpu::BlendComponent| -> Option<BlendComponent> {
        Some(BlendComponent {
            src_factor: factor(c.src_factor)?,
            dst_factor: factor(c.dst_factor)?,
            operation: op(c.operation),
        })
    };
    Some(BlendState { color: comp(&b.color)?, alpha: comp(&b.alpha)? })
}

/// wgpu's primitive state as the oracle's.
pub(crate) fn primitive_state(p: &wgpu::PrimitiveState) -> PrimitiveState {
    PrimitiveState {
        front_face: match p.front_face {
            wgpu::FrontFace::Ccw => FrontFace::Ccw,
            wgpu::FrontFace::Cw => FrontFace::Cw,
        },
        cull_mode: match p.cull_mode {
            None => CullMode::None,
            Some(wgpu::Face::Front) => CullMode::Front,
            Some(wgpu::Face::Back) => CullMode::Back,
        },
        unclipped_depth: p.unclipped_depth,
    }
}
