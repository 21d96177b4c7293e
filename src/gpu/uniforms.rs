//! The uniform blocks of `object.wgsl` and `sky.wgsl`, as `#[repr(C)]` structs that mirrors the WGSL declaration
//! field for field (WGSL's uniform layout: `mat4x4<f32>` and `vec4<f32>` are 16-byte aligned, so
//! plain `[f32; 16]` and `[f32; 4]` fields in declaration order have the same offsets).

use bytemuck::{Pod, Zeroable};

use super::MAX_GPU_LIGHTS;
use crate::render::light::LightKind;
use crate::render::material::MaterialKind;
use crate::render::view::View;
use crate::scene::{LayerBlend, Object, Scene, Sky, MAX_SKY_LAYERS};

/// `struct Light` in `object.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(super) struct LightBlock {
    /// x: 0 directional, 1 point.
    pub(super) kind: [f32; 4],
    /// xyz: the direction the light travels, or its position.
    pub(super) vector: [f32; 4],
    /// rgb: colour, w: intensity.
    pub(super) color: [f32; 4],
    /// x: 1 when shadowed, y: face size, z: atlas row (texels), w: atlas tile size.
    pub(super) shadow: [f32; 4],
}

/// `struct Object` in `object.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub(super) struct ObjectBlock {
    pub(super) world: [f32; 16],
    pub(super) view_proj: [f32; 16],
    pub(super) normal_matrix: [f32; 16],
    /// World-to-environment rotation of reflected directions (the animated sky's inverse), or the
    /// identity for an environment in world space.
    pub(super) env_rotation: [f32; 16],
    pub(super) color: [f32; 4],
    pub(super) eye: [f32; 4],
    pub(super) ambient: [f32; 4],
    pub(super) tint: [f32; 4],
    /// rgb: linear light added after shading.
    pub(super) emissive: [f32; 4],
    /// x: kind (0 unlit, 1 lit, 2 reflective), y: specular, z: shininess, w: fresnel F0 or -1.
    pub(super) params: [f32; 4],
    /// x: the number of lights.
    pub(super) counts: [f32; 4],
    /// x: 1 when textured; y, z: the shadow faces' depth a, b (z = a + b / w); w: 1 with an
    /// environment.
    pub(super) extra: [f32; 4],
    pub(super) lights: [LightBlock; MAX_GPU_LIGHTS],
}

// The WGSL block is 4 mat4 + 8 vec4 + 8 lights of 4 vec4: 896 bytes, lights at 384.
const _: () = assert!(std::mem::size_of::<ObjectBlock>() == 896);
const _: () = assert!(std::mem::offset_of!(ObjectBlock, lights) == 384);
const _: () = assert!(std::mem::size_of::<LightBlock>() == 64);

/// The block for `ob` seen through `view`; `light_shadows` holds each light's `shadow` vec4 (none
/// for the depth-only shadow passes, which read only the matrices).
pub(super) fn object_uniforms(
    scene: &Scene,
    view: &View,
    ob: &Object,
    extra: [f32; 4],
    light_shadows: &[[f32; 4]],
    env_rotation: glam::Mat3,
) -> ObjectBlock {
    let m = &ob.material;
    let kind = match m.kind {
        MaterialKind::Unlit => 0.0,
        MaterialKind::Lit => 1.0,
        MaterialKind::Reflective => 2.0,
    };
    let mut lights = [LightBlock::default(); MAX_GPU_LIGHTS];
    for (k, (block, l)) in lights.iter_mut().zip(&scene.lights).enumerate() {
        let (kind, v) = match l.kind {
            LightKind::Directional { direction } => (0.0, direction),
            LightKind::Point { position } => (1.0, position),
        };
        *block = LightBlock {
            kind: [kind, 0.0, 0.0, 0.0],
            vector: [v.x, v.y, v.z, 0.0],
            color: [l.color[0], l.color[1], l.color[2], l.intensity],
            shadow: light_shadows.get(k).copied().unwrap_or([0.0; 4]),
        };
    }
    ObjectBlock {
        world: ob.world.to_cols_array(),
        view_proj: view.view_projection.to_cols_array(),
        normal_matrix: crate::render::material::normal_matrix(ob.world).to_cols_array(),
        env_rotation: glam::Mat4::from_mat3(env_rotation).to_cols_array(),
        color: m.color,
        eye: [view.eye.x, view.eye.y, view.eye.z, 1.0],
        ambient: [scene.ambient[0], scene.ambient[1], scene.ambient[2], 0.0],
        tint: [m.tint[0], m.tint[1], m.tint[2], 1.0],
        emissive: [m.emissive[0], m.emissive[1], m.emissive[2], 0.0],
        params: [kind, m.specular, m.shininess as f32, m.fresnel.unwrap_or(-1.0)],
        counts: [scene.lights.len() as f32, 0.0, 0.0, 0.0],
        extra,
        lights,
    }
}

/// `struct Sample` in `sky.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct SkySampleBlock {
    rotation: [f32; 16],
    params: [f32; 4],
}

/// `struct Sky` in `sky.wgsl`: the sky's cube map and its layers.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct SkyBlock {
    view_proj: [f32; 16],
    counts: [u32; 4],
    samples: [SkySampleBlock; 1 + MAX_SKY_LAYERS],
}

const _: () = assert!(std::mem::offset_of!(SkyBlock, samples) == 80);
const _: () = assert!(std::mem::size_of::<SkySampleBlock>() == 80);

/// The sky pipeline's variant for `sky` with the plan's `rotations` (one per cube map): its layer
/// count, and which cube maps turn.
pub(super) fn sky_variant(sky: &Sky, rotations: &[Option<glam::Mat3>]) -> super::pipelines::PipelineKind {
    let rotated: u32 = rotations.iter().enumerate().filter(|(_, r)| r.is_some()).map(|(k, _)| 1 << k).sum();
    super::pipelines::PipelineKind::Sky { layers: sky.layers.len() as u32, rotated }
}

/// The sky block for `sky` with the plan's `rotations` through a direction-to-clip matrix, as
/// `Sky::shader` sets it up on the CPU.
pub(super) fn sky_uniforms(view_proj: glam::Mat4, sky: &Sky, rotations: &[Option<glam::Mat3>]) -> SkyBlock {
    let mut samples = [SkySampleBlock::zeroed(); 1 + MAX_SKY_LAYERS];
    let blends = std::iter::once(None).chain(sky.layers.iter().map(|l| Some(l.blend)));
    for (block, (&m, blend)) in samples.iter_mut().zip(rotations.iter().zip(blends)) {
        let (mode, factor) = match blend {
            Some(LayerBlend::Over) => (1.0, 0.0),
            Some(LayerBlend::CrossFade { factor }) => (0.0, factor),
            None => (0.0, 1.0),
        };
        *block = SkySampleBlock {
            rotation: glam::Mat4::from_mat3(m.unwrap_or(glam::Mat3::IDENTITY)).to_cols_array(),
            params: [0.0, mode, factor, 0.0],
        };
    }
    SkyBlock { view_proj: view_proj.to_cols_array(), counts: [1 + sky.layers.len() as u32, 0, 0, 0], samples }
}
