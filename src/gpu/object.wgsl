// Objects on the GPU: unlit, lit (Lambert plus Blinn-Phong from directional and point lights, with
// cube shadow maps of point lights) and reflective (the environment sampled with reflect(i, n) in
// world space, tint, Schlick Fresnel); the base colour optionally multiplied by a 2D texture.
// Mirrors src/material.rs and src/light.rs term for term.

struct Light {
    kind: vec4<f32>,    // x: 0 directional, 1 point
    vector: vec4<f32>,  // xyz: direction the light travels, or its position
    color: vec4<f32>,   // rgb: colour, w: intensity
    shadow: vec4<f32>,  // x: 1 when shadowed, y: face size, z: atlas row (texels), w: atlas tile size
};

struct Object {
    world: mat4x4<f32>,
    view_proj: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,
    env_rotation: mat4x4<f32>,  // world to environment: the animated sky's inverse, else identity
    color: vec4<f32>,
    eye: vec4<f32>,
    ambient: vec4<f32>,
    tint: vec4<f32>,
    emissive: vec4<f32>, // rgb: linear light added after shading
    params: vec4<f32>,  // x: kind (0 unlit, 1 lit, 2 reflective), y: specular, z: shininess, w: fresnel F0 or -1
    counts: vec4<f32>,  // x: number of lights
    extra: vec4<f32>,   // x: 1 when textured, y, z: the shadow faces' depth a, b (z = a + b / w), w: 1 with an environment
    lights: array<Light, 8>,
};

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var env_texture: texture_cube<f32>;
@group(0) @binding(2) var env_sampler: sampler;
@group(0) @binding(3) var base_texture: texture_2d<f32>;
@group(0) @binding(4) var base_sampler: sampler;
// Every shadowed light's six faces side by side (face f at column f * tile), one light per row: the
// depth each texel kept, as the bits of the f32 in r32uint: naga's GLSL output cannot textureLoad a
// depth texture, and GLES cannot render to r32float.
@group(0) @binding(5) var shadow_atlas: texture_2d<u32>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
};

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) uv: vec2<f32>) -> VertexOut {
    var out: VertexOut;
    let world = object.world * vec4<f32>(position, 1.0);
    out.clip = object.view_proj * world;
    out.world = world.xyz;
    out.normal = (object.normal_matrix * vec4<f32>(normal, 0.0)).xyz;
    out.uv = uv;
    return out;
}

fn powi(x: f32, n: u32) -> f32 {
    var r = 1.0;
    var b = x;
    var e = n;
    while (e > 0u) {
        if ((e & 1u) == 1u) {
            r = r * b;
        }
        b = b * b;
        e = e >> 1u;
    }
    return r;
}

// nearest_texel (src/cube/sample.rs) for a shadow cube of n x n faces: the face and texel nearest
// to d (Vulkan's face table, ties z > y > x) and |ma|. `GpuRenderer::shadow_texels` runs this very
// function on chosen directions, so its ties are tested against the CPU's.
struct ShadowTexel {
    face: i32,
    i: i32,
    j: i32,
    ma: f32,
}

fn shadow_texel(d: vec3<f32>, n: f32) -> ShadowTexel {
    let a = abs(d);
    var face = 0;
    var ma = 0.0;
    var sc = 0.0;
    var tc = 0.0;
    if (a.z >= a.x && a.z >= a.y) {
        ma = a.z;
        tc = -d.y;
        if (d.z < 0.0) { face = 5; sc = -d.x; } else { face = 4; sc = d.x; }
    } else if (a.y >= a.x) {
        ma = a.y;
        sc = d.x;
        if (d.y < 0.0) { face = 3; tc = -d.z; } else { face = 2; tc = d.z; }
    } else {
        ma = a.x;
        tc = -d.y;
        if (d.x < 0.0) { face = 1; sc = d.z; } else { face = 0; sc = -d.z; }
    }
    let last = i32(n) - 1;
    // Only meaningful when ma > 0; callers test that first.
    let i = clamp(i32(floor(((sc / ma) * 0.5 + 0.5) * n)), 0, last);
    let j = clamp(i32(floor(((tc / ma) * 0.5 + 0.5) * n)), 0, last);
    return ShadowTexel(face, i, j, ma);
}

// ShadowCube::is_lit: the texel nearest to d, then lit unless |ma| > stored + bias + slope |ma|
// (SHADOW_BIAS_CONSTANT and SHADOW_BIAS_SLOPE, declared from render/light.rs before this file).
fn is_lit(light: Light, p: vec3<f32>) -> bool {
    let t = shadow_texel(p - light.vector.xyz, light.shadow.y);
    if (!(t.ma > 0.0)) {
        return true;
    }
    let tile = i32(light.shadow.w);
    let z = bitcast<f32>(textureLoad(shadow_atlas, vec2<i32>(t.face * tile + t.i, i32(light.shadow.z) + t.j), 0).r);
    let stored = object.extra.z / (z - object.extra.y);
    return !(t.ma > stored + SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * t.ma);
}

fn lit(base: vec4<f32>, p: vec3<f32>, n: vec3<f32>) -> vec4<f32> {
    var diffuse = object.ambient.rgb;
    var spec = vec3<f32>(0.0);
    let count = u32(object.counts.x);
    for (var i = 0u; i < count; i = i + 1u) {
        let light = object.lights[i];
        var l: vec3<f32>;
        var strength: f32;
        if (light.kind.x == 0.0) {
            l = normalize(-light.vector.xyz);
            strength = light.color.w;
        } else {
            let d = light.vector.xyz - p;
            let dist2 = dot(d, d);
            l = d / sqrt(dist2);
            strength = light.color.w / dist2;
        }
        let ndl = max(dot(n, l), 0.0);
        if (ndl <= 0.0) {
            continue;
        }
        if (light.shadow.x > 0.0 && !is_lit(light, p)) {
            continue;
        }
        diffuse = diffuse + light.color.rgb * strength * ndl;
        if (object.params.y > 0.0) {
            let v = normalize(object.eye.xyz - p);
            let h = normalize(l + v);
            let s = powi(max(dot(n, h), 0.0), u32(object.params.z)) * object.params.y * strength;
            spec = spec + light.color.rgb * s;
        }
    }
    return vec4<f32>(base.rgb * diffuse + spec, base.a);
}

// Shadow faces: the fragment's depth, which the depth test (less, written) keeps for the nearest.
@fragment
fn fs_depth(@builtin(position) p: vec4<f32>) -> @location(0) vec4<u32> {
    return vec4<u32>(bitcast<u32>(p.z), 0u, 0u, 0u);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Emission is added after shading, as src/render/material.rs adds it.
    return shade(in) + vec4<f32>(object.emissive.rgb, 0.0);
}

fn shade(in: VertexOut) -> vec4<f32> {
    // Both textures are sampled in uniform control flow (implicit derivatives), used where they apply.
    let texel = textureSample(base_texture, base_sampler, in.uv);
    var base = object.color;
    if (object.extra.x > 0.0) {
        base = object.color * texel;
    }
    let n = normalize(in.normal);
    let incident = normalize(in.world - object.eye.xyz);
    let r = (object.env_rotation * vec4<f32>(reflect(incident, n), 0.0)).xyz;
    let env = textureSample(env_texture, env_sampler, r).rgb * object.tint.rgb;
    let kind = object.params.x;
    if (kind == 0.0) {
        return base;
    }
    if (kind == 1.0) {
        return lit(base, in.world, n);
    }
    if (object.extra.w == 0.0) {
        return base;
    }
    let f0 = object.params.w;
    if (f0 < 0.0) {
        return vec4<f32>(env, base.a);
    }
    let c = max(-dot(incident, n), 0.0);
    let k = 1.0 - c;
    let f = f0 + (1.0 - f0) * (k * k * k * k * k);
    return vec4<f32>(base.rgb + (env - base.rgb) * f, base.a);
}
