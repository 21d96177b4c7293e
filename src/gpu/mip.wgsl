// One mip level of a rendered cube face from the level above: the 2x2 box rule of src/texture.rs,
// ((a + b) + (c + d)) * 0.25 with indices clamped to the source (odd sizes repeat their last row or
// column), on the values the source stores.

@group(0) @binding(0) var source: texture_2d<f32>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the target.
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let last = vec2<i32>(textureDimensions(source)) - vec2<i32>(1, 1);
    let x = 2 * i32(p.x);
    let y = 2 * i32(p.y);
    let a = textureLoad(source, min(vec2<i32>(x, y), last), 0);
    let b = textureLoad(source, min(vec2<i32>(x + 1, y), last), 0);
    let c = textureLoad(source, min(vec2<i32>(x, y + 1), last), 0);
    let d = textureLoad(source, min(vec2<i32>(x + 1, y + 1), last), 0);
    return ((a + b) + (c + d)) * 0.25;
}
