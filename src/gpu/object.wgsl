// Objects on the GPU: unlit, lit (Lambert plus Blinn-Phong from directional and point lights) and
// reflective (the sky sampled with reflect(i, n) in world space, tint, Schlick Fresnel). Mirrors
// src/material.rs term for term.

struct Light {
    kind: vec4<f32>,    // x: 0 directional, 1 point
    vector: vec4<f32>,  // xyz: direction the light travels, or its position
    color: vec4<f32>,   // rgb: colour, w: intensity
};

struct Object {
    world: mat4x4<f32>,
    view_proj: mat4x4<f32>,
    normal_matrix: mat4x4<f32>,
    color: vec4<f32>,
    eye: vec4<f32>,
    ambient: vec4<f32>,
    tint: vec4<f32>,
    params: vec4<f32>,  // x: kind (0 unlit, 1 lit, 2 reflective), y: specular, z: shininess, w: fresnel F0 or -1
    counts: vec4<f32>,  // x: number of lights
    lights: array<Light, 8>,
};

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var env_texture: texture_cube<f32>;
@group(0) @binding(2) var env_sampler: sampler;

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

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let base = object.color;
    let n = normalize(in.normal);
    // Sampled in uniform control flow (derivatives), used only by reflective materials.
    let incident = normalize(in.world - object.eye.xyz);
    let r = reflect(incident, n);
    let env = textureSample(env_texture, env_sampler, r).rgb * object.tint.rgb;
    let kind = object.params.x;
    if (kind == 0.0) {
        return base;
    }
    if (kind == 1.0) {
        return lit(base, in.world, n);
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
