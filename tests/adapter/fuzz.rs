//! No panic, whatever the program does (docs/DESIGN.md §13.2): WGSL programs mutated token by token
//! (numbers to extremes, operators and builtins swapped, indices pushed out of range) are compiled
//! and drawn; each either is refused with an error through the device's channel or renders, and the
//! adapter never panics, never hangs. Deterministic: a fixed seed and a fixed number of cases.

use std::sync::{Arc, Mutex};

use crate::device;

const SEEDS: &[&str] = &[
    r#"
struct U { m: mat4x4<f32>, v: vec4<f32>, i: vec4<i32> }
@group(0) @binding(0) var<uniform> u: U;
@group(0) @binding(1) var t: texture_2d<f32>;
@group(0) @binding(2) var s: sampler;
struct O { @builtin(position) p: vec4<f32>, @location(0) c: vec2<f32>, @location(1) @interpolate(flat) k: i32 }
@vertex fn vs(@builtin(vertex_index) i: u32) -> O {
    var a = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    let p = a[i % 3u];
    return O(u.m * vec4<f32>(p, 0.5, 1.0) + u.v * 0.0, p * 0.5 + 0.5, u.i.x + i32(i));
}
@fragment fn fs(o: O) -> @location(0) vec4<f32> {
    var acc = vec4<f32>(0.0);
    for (var j = 0; j < 4; j = j + 1) {
        if (o.k % 3 == j) { continue; }
        acc = acc + textureSample(t, s, o.c * f32(j + 1)) * sin(f32(j) * 1.5) + vec4<f32>(dpdx(o.c.x), fwidth(o.c.y), 0.0, 0.0);
        if (acc.x > 2.0) { break; }
    }
    switch (o.k) {
        case 0: { acc = acc * exp2(o.c.x); }
        case 1, 2: { acc = vec4<f32>(pow(acc.x, 2.2), log2(acc.y + 1.0), atan2(o.c.y, o.c.x), 1.0); }
        default: { if (o.c.x < 0.25) { discard; } }
    }
    return clamp(acc, vec4<f32>(0.0), vec4<f32>(1.0)) + vec4<f32>(f32(u.i.y) / 7.0, 0.0, 0.0, 0.0);
}
"#,
    r#"
@group(0) @binding(0) var<uniform> u: mat4x4<f32>;
@group(0) @binding(1) var t: texture_2d<f32>;
@group(0) @binding(2) var s: sampler;
fn shade(x: f32, y: ptr<function, f32>) -> f32 {
    *y = *y + inverseSqrt(x) - length(vec3<f32>(x, *y, 1.0));
    return smoothstep(0.0, 1.0, *y) + f32(u32(x * 255.0) >> 3u) / 32.0;
}
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i32(i) - 1);
    return u * vec4<f32>(x, f32(i & 1u) * 2.0 - 1.0, 0.25, 1.0);
}
@fragment fn fs(@builtin(position) p: vec4<f32>, @builtin(front_facing) f: bool) -> @location(0) vec4<f32> {
    var y = p.y / 16.0;
    let r = shade(p.x / 16.0, &y);
    let q = textureSampleLevel(t, s, vec2<f32>(r, y), f32(i32(p.x) % 4));
    let m = mat2x2<f32>(q.x, q.y, q.z, q.w) * vec2<f32>(r, y);
    return select(vec4<f32>(m, reflect(vec3<f32>(m, 1.0), normalize(vec3<f32>(1.0, 2.0, 3.0))).xy), vec4<f32>(1.0), f);
}
"#,
];

/// Values a mutated number can take, by its type: the limits, zeros of both signs, tiny values.
const FLOATS: &[&str] = &["0.0", "-0.0", "1e38", "-1e38", "1e-38", "3.4e38", "-1.0", "0.5", "1e-45"];
const UNSIGNED: &[&str] = &["0u", "1u", "3u", "31u", "32u", "4294967295u"];
const INTEGERS: &[&str] = &["0", "1", "-1", "3", "7", "-2147483647", "2147483647", "65535"];
const OPERATORS: &[&str] = &["+", "-", "*", "/", "%"];
const UNARY: &[&str] = &[
    "sin",
    "cos",
    "exp2",
    "log2",
    "sqrt",
    "inverseSqrt",
    "abs",
    "floor",
    "fract",
    "tan",
    "exp",
    "log",
    "asin",
    "acos",
    "atan",
    "tanh",
    "sign",
];

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }
    fn pick<'a>(&mut self, from: &[&'a str]) -> &'a str {
        from[(self.next() as usize) % from.len()]
    }
}

/// One token-level mutation of `src`: a number replaced by an extreme, an operator or a unary builtin
/// swapped for another.
fn mutate(src: &str, rng: &mut Rng) -> String {
    let tokens: Vec<(usize, usize)> = {
        let b = src.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            let start = i;
            if b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.' {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                    i += 1;
                }
            } else {
                i += 1;
            }
            out.push((start, i));
        }
        out
    };
    for _ in 0..64 {
        let (a, b) = tokens[(rng.next() as usize) % tokens.len()];
        let t = &src[a..b];
        let replacement = if t.as_bytes()[0].is_ascii_digit() {
            if t.contains('.') || t.contains('e') {
                rng.pick(FLOATS)
            } else if t.ends_with('u') {
                rng.pick(UNSIGNED)
            } else {
                rng.pick(INTEGERS)
            }
        } else if OPERATORS.contains(&t) {
            rng.pick(OPERATORS)
        } else if UNARY.contains(&t) {
            rng.pick(UNARY)
        } else {
            continue;
        };
        return format!("{}{}{}", &src[..a], replacement, &src[b..]);
    }
    src.to_string()
}

/// Compiles and draws `wgsl` into a 16 x 16 target with a uniform buffer of `uniforms`, a 4x4 texture
/// with mips and a sampler; returns whether it rendered (errors go to the collected list).
fn draw(device: &wgpu::Device, queue: &wgpu::Queue, wgsl: &str, uniforms: &[u8]) -> bool {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let pipeline = crate::pipeline(device, wgsl, &[], Some(wgpu::TextureFormat::Rgba8UnormSrgb), None);
    let compiled = pollster::block_on(scope.pop()).is_none();
    if !compiled {
        return false;
    }
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let ub = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 256,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&ub, 0, uniforms);
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: 4, height: 4, depth_or_array_layers: 1 },
        mip_level_count: 3,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let tv = tex.create_view(&Default::default());
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        address_mode_u: wgpu::AddressMode::Repeat,
        ..Default::default()
    });
    let layout = pipeline.get_bind_group_layout(0);
    let mut entries = Vec::new();
    for e in [
        wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&tv) },
        wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
    ] {
        // The automatic layout holds only the bindings the mutated program still uses.
        if wgsl.contains(&format!("@binding({})", e.binding)) {
            entries.push(e);
        }
    }
    let group =
        device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries: &entries });
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
    let target = crate::texture(device, (16, 16), wgpu::TextureFormat::Rgba8UnormSrgb, usage);
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            color_attachments: &[crate::attachment(&view, wgpu::LoadOp::Clear(wgpu::Color::BLACK))],
            ..Default::default()
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
    queue.submit([encoder.finish()]);
    let _ = crate::read_texture(device, queue, &target, 4);
    pollster::block_on(scope.pop()).is_none()
}

#[test]
fn mutated_programs_are_refused_or_rendered_never_a_panic() {
    let (device, queue) = device();
    // Anything not caught by a scope is collected, not a panic of wgpu's default handler.
    let uncaught = Arc::new(Mutex::new(Vec::new()));
    let sink = uncaught.clone();
    device.on_uncaptured_error(Arc::new(move |e| sink.lock().unwrap().push(e.to_string())));
    for (k, seed) in SEEDS.iter().enumerate() {
        assert!(draw(&device, &queue, seed, &[0; 256]), "seed {k} renders unmutated");
    }
    let mut rng = Rng(0x5eed);
    let (mut rendered, mut refused) = (0, 0);
    // SKYRAST_FUZZ_CASES runs a longer campaign (the default keeps `cargo test` quick).
    let cases = std::env::var("SKYRAST_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(60);
    for case in 0..cases {
        let mut src = SEEDS[case % SEEDS.len()].to_string();
        for _ in 0..1 + rng.next() % 4 {
            src = mutate(&src, &mut rng);
        }
        let uniforms: Vec<u8> = (0..256).map(|_| rng.next() as u8).collect();
        if std::env::var_os("SKYRAST_FUZZ_TRACE").is_some() {
            eprintln!("case {case}:\n{src}");
        }
        if draw(&device, &queue, &src, &uniforms) {
            rendered += 1;
        } else {
            refused += 1;
        }
    }
    eprintln!("fuzz: {cases} mutated programs, {rendered} rendered, {refused} refused");
    assert!(rendered > cases / 4, "most mutations still compile and run: {rendered} of {cases}");
    assert!(refused > 0, "and some are refused: {refused}");
    assert!(uncaught.lock().unwrap().is_empty(), "{:?}", uncaught.lock().unwrap());
}
