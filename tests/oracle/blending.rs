//! Blending reads back what the target format stores and clamps fixed-point inputs (Vulkan
//! "Blending": fixed-point attachments clamp source, destination and factors to [0, 1]).

use glam::Vec4;
use skyrast::pipeline::{BlendState, PipelineState, PrimitiveState, Quad, RenderPass, Shader};
use skyrast::{ColorTarget, RasterConfig, TextureFormat};

struct Solid([f32; 4]);

impl Shader for Solid {
    type Vertex = [f32; 4];
    type Varyings = [f32; 1];
    fn vertex(&self, v: &[f32; 4]) -> (Vec4, [f32; 1]) {
        (Vec4::from_array(*v), [0.0])
    }
    fn fragment(&self, _: &Quad<[f32; 1]>) -> [Vec4; 4] {
        [Vec4::from_array(self.0); 4]
    }
}

const SCREEN: [[f32; 4]; 4] =
    [[-1.0, -1.0, 0.5, 1.0], [1.0, -1.0, 0.5, 1.0], [1.0, 1.0, 0.5, 1.0], [-1.0, 1.0, 0.5, 1.0]];

fn fill(
    format: TextureFormat,
    clear: [f32; 4],
    blend: Option<BlendState>,
    color: [f32; 4],
    times: usize,
) -> ColorTarget {
    let mut target = ColorTarget::try_new(6, 4, format).unwrap();
    target.clear(clear);
    {
        let mut pass = RenderPass::try_new(&mut target, None, RasterConfig::default()).unwrap();
        let pipe = PipelineState { primitive: PrimitiveState::DEFAULT, depth: None, blend, blend_constant: [0.0; 4] };
        for _ in 0..times {
            pass.draw(&pipe, &Solid(color), &SCREEN, &[0, 1, 2, 0, 2, 3]).unwrap();
        }
    }
    target
}

#[test]
fn alpha_blending_reads_the_stored_srgb_value() {
    let f = TextureFormat::Rgba8UnormSrgb;
    let src = [1.0, 0.2, 0.0, 0.5];
    let target = fill(f, [0.3, 0.3, 0.3, 1.0], Some(BlendState::ALPHA_BLENDING), src, 1);
    let dst = f.quantize([0.3, 0.3, 0.3, 1.0]);
    assert_ne!(dst[0], 0.3, "the clear value itself is quantized");
    let expected = f.quantize(BlendState::ALPHA_BLENDING.blend(src, dst, [0.0; 4]));
    assert!(target.texels().iter().all(|t| *t == expected), "{:?} vs {expected:?}", target.pixel(0, 0));
}

#[test]
fn repeated_blending_accumulates_in_format_precision() {
    // Ten 10% additions of white over black, each rounded to 8 bits in between.
    let f = TextureFormat::Rgba8Unorm;
    let src = [1.0, 1.0, 1.0, 0.1];
    let target = fill(f, [0.0, 0.0, 0.0, 1.0], Some(BlendState::ALPHA_BLENDING), src, 10);
    let mut v = f.quantize([0.0, 0.0, 0.0, 1.0]);
    for _ in 0..10 {
        v = f.quantize(BlendState::ALPHA_BLENDING.blend(src, v, [0.0; 4]));
    }
    assert_eq!(target.pixel(3, 2), v);
    // ...which differs from blending at full precision, so quantization really happens in between.
    let mut exact = [0.0f32, 0.0, 0.0, 1.0];
    for _ in 0..10 {
        exact = BlendState::ALPHA_BLENDING.blend(src, exact, [0.0; 4]);
    }
    let float = fill(TextureFormat::Rgba32Float, [0.0, 0.0, 0.0, 1.0], Some(BlendState::ALPHA_BLENDING), src, 10);
    assert_eq!(float.pixel(3, 2), exact);
    assert_ne!(f.encode8(v), f.encode8(exact));
}

#[test]
fn fixed_point_targets_clamp_the_source_before_blending() {
    let add = BlendState {
        color: skyrast::pipeline::BlendComponent {
            src_factor: skyrast::pipeline::BlendFactor::One,
            dst_factor: skyrast::pipeline::BlendFactor::One,
            operation: skyrast::pipeline::BlendOperation::Add,
        },
        alpha: skyrast::pipeline::BlendComponent::REPLACE,
    };
    // -1 clamps to 0 on unorm, so dst survives; on a float target it subtracts.
    let unorm = fill(TextureFormat::Rgba8Unorm, [0.6, 0.6, 0.6, 1.0], Some(add), [-1.0, -1.0, -1.0, 1.0], 1);
    assert_eq!(unorm.pixel(0, 0), TextureFormat::Rgba8Unorm.quantize([0.6, 0.6, 0.6, 1.0]));
    let float = fill(TextureFormat::Rgba16Float, [0.6, 0.6, 0.6, 1.0], Some(add), [-1.0, -1.0, -1.0, 1.0], 1);
    assert!(float.pixel(0, 0)[0] < -0.39);
}

#[test]
fn no_blend_replaces_and_quantizes() {
    let f = TextureFormat::Rgba16Float;
    let t = fill(f, [0.0; 4], None, [0.1, 0.2, 0.3, 0.4], 1);
    assert_eq!(t.pixel(5, 3), [0.1, 0.2, 0.3, 0.4].map(skyrast::texture::round_to_f16));
    assert_eq!(t.to_bytes().len(), 6 * 4 * 8);
}

/// The blend constant is a factor: fixed-point targets clamp it to [0, 1] (what lavapipe and
/// llvmpipe do too: `golden/passes/blend_custom.toml` fails on both without this clamp); float
/// targets take it as given.
#[test]
fn the_blend_constant_clamps_on_unorm_targets_only() {
    use skyrast::pipeline::{BlendComponent, BlendFactor, BlendOperation};
    let by_constant = BlendComponent {
        src_factor: BlendFactor::Constant,
        dst_factor: BlendFactor::Zero,
        operation: BlendOperation::Add,
    };
    let blend = BlendState { color: by_constant, alpha: BlendComponent::REPLACE };
    let draw = |format: TextureFormat| {
        let mut target = ColorTarget::try_new(4, 4, format).unwrap();
        target.clear([0.0, 0.0, 0.0, 1.0]);
        {
            let mut pass = RenderPass::try_new(&mut target, None, RasterConfig::default()).unwrap();
            let pipe = PipelineState {
                primitive: PrimitiveState::DEFAULT,
                depth: None,
                blend: Some(blend),
                blend_constant: [3.0, 0.5, -1.0, 1.0],
            };
            pass.draw(&pipe, &Solid([0.2, 0.4, 0.6, 1.0]), &SCREEN, &[0, 1, 2, 0, 2, 3]).unwrap();
        }
        target.pixel(1, 1)
    };
    let unorm = draw(TextureFormat::Rgba8Unorm);
    assert_eq!(unorm, TextureFormat::Rgba8Unorm.quantize([0.2, 0.2, 0.0, 1.0]), "3.0 -> 1.0, -1.0 -> 0.0");
    let float = draw(TextureFormat::Rgba32Float);
    assert_eq!(float, [0.6, 0.2, -0.6, 1.0], "unclamped on float targets");
}

/// Every blend factor against Vulkan's "Blend Factors" table, written out here by hand: a source
/// with its factor, nothing of the destination (`dst_factor` zero), on an `rgba32float` target so no
/// rounding hides a wrong channel. Source, destination and constant differ in every channel, so a
/// factor reading the wrong one shows.
#[test]
fn every_blend_factor_takes_its_table_value() {
    use skyrast::pipeline::{BlendComponent, BlendFactor as F, BlendOperation};
    let (s, d, k) = ([0.2f32, 0.3, 0.4, 0.5], [0.6f32, 0.7, 0.8, 0.9], [0.11f32, 0.13, 0.17, 0.19]);
    let table: [(F, [f32; 4]); 13] = [
        (F::Zero, [0.0; 4]),
        (F::One, [1.0; 4]),
        (F::Src, s),
        (F::OneMinusSrc, s.map(|v| 1.0 - v)),
        (F::SrcAlpha, [s[3]; 4]),
        (F::OneMinusSrcAlpha, [1.0 - s[3]; 4]),
        (F::Dst, d),
        (F::OneMinusDst, d.map(|v| 1.0 - v)),
        (F::DstAlpha, [d[3]; 4]),
        (F::OneMinusDstAlpha, [1.0 - d[3]; 4]),
        // min(As, 1 - Ad) for colour, 1 for alpha.
        (F::SrcAlphaSaturated, [s[3].min(1.0 - d[3]), s[3].min(1.0 - d[3]), s[3].min(1.0 - d[3]), 1.0]),
        (F::Constant, k),
        (F::OneMinusConstant, k.map(|v| 1.0 - v)),
    ];
    for (factor, want) in table {
        let component = BlendComponent { src_factor: factor, dst_factor: F::Zero, operation: BlendOperation::Add };
        let blend = BlendState { color: component, alpha: component };
        let mut target = ColorTarget::try_new(6, 4, TextureFormat::Rgba32Float).unwrap();
        target.clear(d);
        {
            let mut pass = RenderPass::try_new(&mut target, None, RasterConfig::default()).unwrap();
            let pipe = PipelineState {
                primitive: PrimitiveState::DEFAULT,
                depth: None,
                blend: Some(blend),
                blend_constant: k,
            };
            pass.draw(&pipe, &Solid(s), &SCREEN, &[0, 1, 2, 0, 2, 3]).unwrap();
        }
        let expected: [f32; 4] = std::array::from_fn(|c| s[c] * want[c]);
        assert_eq!(target.pixel(2, 2), expected, "{factor:?}");
    }
}
