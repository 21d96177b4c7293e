// One mip level of a cube face from the level above: the 2x2 box rule of src/texture.rs,
// ((a + b) + (c + d)) * 0.25 with indices clamped to the source (odd sizes repeat their last row or
// column), on the values the source stores.
//
// The source is read through a one-level cube view with a nearest sampler at texel centres (which
// returns each texel exactly), not through a 2D view of the face: wgpu's GL backend cannot bind one
// face of a cube map as a 2D texture, and there the mip chain came out black.

struct Mip {
    face: vec4<u32>,  // x: the face being written, 0..6 = +X -X +Y -Y +Z -Z
};

@group(0) @binding(0) var source: texture_cube<f32>;
@group(0) @binding(1) var source_sampler: sampler;
@group(0) @binding(2) var<uniform> mip: Mip;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the target.
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

// Texel (i, j) of the source face, clamped: the direction through its centre (the face table of
// src/cube/face.rs, face_to_direction), sampled nearest.
fn texel(i: i32, j: i32, m: i32) -> vec4<f32> {
    let sc = (f32(min(i, m - 1)) + 0.5) / f32(m) * 2.0 - 1.0;
    let tc = (f32(min(j, m - 1)) + 0.5) / f32(m) * 2.0 - 1.0;
    var d: vec3<f32>;
    switch mip.face.x {
        case 0u: { d = vec3<f32>(1.0, -tc, -sc); }
        case 1u: { d = vec3<f32>(-1.0, -tc, sc); }
        case 2u: { d = vec3<f32>(sc, 1.0, tc); }
        case 3u: { d = vec3<f32>(sc, -1.0, -tc); }
        case 4u: { d = vec3<f32>(sc, -tc, 1.0); }
        default: { d = vec3<f32>(-sc, -tc, -1.0); }
    }
    return textureSampleLevel(source, source_sampler, d, 0.0);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let m = i32(textureDimensions(source).x);
    let x = 2 * i32(p.x);
    let y = 2 * i32(p.y);
    let a = texel(x, y, m);
    let b = texel(x + 1, y, m);
    let c = texel(x, y + 1, m);
    let d = texel(x + 1, y + 1, m);
    return ((a + b) + (c + d)) * 0.25;
}
