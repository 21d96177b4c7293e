// The lecture's sky on the GPU: the box's vertices are the sampling directions, the view has no
// translation and no world matrix, and clip z = w so depth is exactly 1.0. Mirrors src/render/sky.rs:
// the sky's cube map, then up to four layers drawn over it in this pass, each direction turned into
// its own sky's space in the fragment (docs/DESIGN.md §6).

// The pipeline's variant (docs/DESIGN.md §6): how many layers are drawn over the sky, and which cube
// maps turn (bit k for cube map k). As constants the branches fold away when the pipeline is made,
// so a sky without layers or rotation runs the lecture's one lookup.
override LAYERS: u32 = 0u;
override ROTATED: u32 = 0u;

struct Sample {
    // World-to-sky rotation (columns), applied when ROTATED has this cube map's bit.
    rotation: mat4x4<f32>,
    // y: blend (0 cross-fade, 1 over), z: cross-fade factor.
    params: vec4<f32>,
};

struct Sky {
    view_proj: mat4x4<f32>,
    // x: how many cube maps (the sky and its layers), as LAYERS + 1.
    counts: vec4<u32>,
    samples: array<Sample, 5>,
};

@group(0) @binding(0) var<uniform> sky: Sky;
@group(0) @binding(1) var cube0: texture_cube<f32>;
@group(0) @binding(2) var sampler0: sampler;
@group(0) @binding(3) var cube1: texture_cube<f32>;
@group(0) @binding(4) var sampler1: sampler;
@group(0) @binding(5) var cube2: texture_cube<f32>;
@group(0) @binding(6) var sampler2: sampler;
@group(0) @binding(7) var cube3: texture_cube<f32>;
@group(0) @binding(8) var sampler3: sampler;
@group(0) @binding(9) var cube4: texture_cube<f32>;
@group(0) @binding(10) var sampler4: sampler;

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

fn direction(k: u32, world: vec3<f32>) -> vec3<f32> {
    if (ROTATED & (1u << k)) == 0u {
        return world;
    }
    let m = sky.samples[k].rotation;
    return m[0].xyz * world.x + m[1].xyz * world.y + m[2].xyz * world.z;
}

// `below` with `layer` over it, as LayerBlend::apply.
fn blend(k: u32, below: vec4<f32>, layer: vec4<f32>) -> vec4<f32> {
    let p = sky.samples[k].params;
    if p.y == 0.0 {
        return below * (1.0 - p.z) + layer * p.z;
    }
    let a = layer.a;
    let rgb = below.rgb * (1.0 - a) + layer.rgb * a;
    return vec4<f32>(rgb, below.a * (1.0 - a) + a);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // The layer count is a constant, so every lookup is in uniform control flow (derivatives).
    let n = LAYERS + 1u;
    var c = textureSample(cube0, sampler0, direction(0u, in.direction));
    if n > 1u {
        c = blend(1u, c, textureSample(cube1, sampler1, direction(1u, in.direction)));
    }
    if n > 2u {
        c = blend(2u, c, textureSample(cube2, sampler2, direction(2u, in.direction)));
    }
    if n > 3u {
        c = blend(3u, c, textureSample(cube3, sampler3, direction(3u, in.direction)));
    }
    if n > 4u {
        c = blend(4u, c, textureSample(cube4, sampler4, direction(4u, in.direction)));
    }
    return c;
}
