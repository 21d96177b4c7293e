// The lecture's sky on the GPU: the box's vertices are the sampling directions, the view has no
// translation and no world matrix, and clip z = w so depth is exactly 1.0. Mirrors src/sky.rs.

struct Sky {
    view_proj: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> sky: Sky;
@group(0) @binding(1) var sky_texture: texture_cube<f32>;
@group(0) @binding(2) var sky_sampler: sampler;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) direction: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> VertexOut {
    var out: VertexOut;
    let clip = sky.view_proj * vec4<f32>(position, 1.0);
    out.clip = clip.xyww;
    out.direction = position;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return textureSample(sky_texture, sky_sampler, in.direction);
}
