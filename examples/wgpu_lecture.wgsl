// The skybox lecture as plain WGSL: a mirror sphere and a lit cube, then the sky box around the camera.
// World space is right-handed with +Y up; clip space is wgpu's (0 <= z <= w).

struct Camera {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    eye: vec4<f32>, // xyz: the camera's position in world space
    sun: vec4<f32>, // xyz: unit direction towards the sun (also drawn in the cube map)
};

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var sky_texture: texture_cube<f32>;
@group(0) @binding(2) var sky_sampler: sampler;

// Objects: the meshes are already in world space (no world matrix), so the normal needs no transform.

struct ObjectOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
};

@vertex
fn vs_object(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) color: vec3<f32>) -> ObjectOut {
    var out: ObjectOut;
    out.clip = camera.proj * camera.view * vec4<f32>(position, 1.0);
    out.world = position;
    out.normal = normal;
    out.color = color;
    return out;
}

// A mirror: the view ray reflected about the normal, in world space, looks the environment up.
// Schlick's Fresnel makes the rim more reflective than the centre, like polished metal.
@fragment
fn fs_mirror(in: ObjectOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let view_dir = normalize(in.world - camera.eye.xyz);
    let reflection = textureSample(sky_texture, sky_sampler, reflect(view_dir, n)).rgb;
    let fresnel = 0.6 + 0.4 * pow(1.0 - max(dot(-view_dir, n), 0.0), 5.0);
    return vec4<f32>(reflection * in.color * fresnel, 1.0);
}

// A diffuse surface lit by the sun, with some ambient light so its shadowed sides stay visible.
@fragment
fn fs_lit(in: ObjectOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let light = 0.25 + 0.75 * max(dot(n, camera.sun.xyz), 0.0);
    return vec4<f32>(in.color * light, 1.0);
}

// The sky: a unit box whose vertices are the sampling directions.

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) direction: vec3<f32>,
};

@vertex
fn vs_sky(@location(0) position: vec3<f32>) -> SkyOut {
    // The view matrix without its translation: the box moves with the camera, so the sky stays
    // infinitely far away however the camera moves, and only turns with it.
    let rotation = mat3x3<f32>(camera.view[0].xyz, camera.view[1].xyz, camera.view[2].xyz);
    let clip = camera.proj * vec4<f32>(rotation * position, 1.0);
    var out: SkyOut;
    // z = w: after the divide the depth is exactly 1.0, the far plane, behind everything drawn.
    out.clip = clip.xyww;
    out.direction = position;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    // Never lit: the sky is the light. The direction needs no normalising for a cube lookup.
    return textureSample(sky_texture, sky_sampler, in.direction);
}
