//! Spec verdicts on scenes with objects (docs/DESIGN.md §11.6-§11.9): the oracle's own frames lie
//! inside the intervals for random objects, materials, lights, textures and formats; deliberately
//! wrong renders fail, each with the share of pixels it fails.

use std::path::Path;

use proptest::prelude::*;
use skyrast::glam::{DVec3, Vec3};
use skyrast::pipeline::BlendComponent;
use skyrast::verdict::{self, Precision};
use skyrast::{
    AddressMode, BlendMode, Camera, FilterMode, Light, MaterialKind, MeshKind, MipmapFilterMode, ObjectBuilder,
    ProceduralSky, RasterConfig, Sampler, Scene, Texture2D, TextureFormat,
};

fn golden(name: &str) -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(name)).unwrap()
}

fn frame(scene: &Scene) -> skyrast::ColorTarget {
    scene.render(RasterConfig::default()).unwrap().color
}

/// The share of `wrong`'s pixels outside `scene`'s intervals under `p`.
fn share(scene: &Scene, wrong: &skyrast::ColorTarget, p: &Precision) -> f64 {
    let iv = verdict::intervals(scene, p).unwrap();
    let s = verdict::judge_target(&iv, wrong, Path::new("wrong.png")).unwrap().share_failing();
    eprintln!("{} under {}: {s:.4} failing", scene.path().display(), p.name);
    s
}

/// A target of `scene`'s size and format holding `texels` (linear values, stored as the format
/// stores them).
fn target(scene: &Scene, texels: &[[f32; 4]]) -> skyrast::ColorTarget {
    let f = scene.format;
    let bytes: Vec<u8> = match f {
        TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
            texels.iter().flat_map(|t| f.encode8(*t)).collect()
        }
        TextureFormat::Rgba16Float => {
            texels.iter().flatten().flat_map(|c| half::f16::from_f32(*c).to_le_bytes()).collect()
        }
        TextureFormat::Rgba32Float => texels.iter().flatten().flat_map(|c| c.to_le_bytes()).collect(),
    };
    skyrast::ColorTarget::try_from_bytes(scene.width, scene.height, f, &bytes).unwrap()
}

fn checker(n: u32) -> Texture2D {
    Texture2D::try_from_fn(n, n, TextureFormat::Rgba8UnormSrgb, |x, y| {
        if (x + y) % 2 == 0 {
            [0.9, 0.8, 0.2, 1.0]
        } else {
            [0.1, 0.3, 0.8, 1.0]
        }
    })
    .unwrap()
    .with_mip_levels(0)
}

#[derive(Debug, Clone)]
struct Ob {
    mesh: MeshKind,
    at: (f32, f32, f32),
    rot: (f32, f32, f32),
    scale: f32,
    kind: MaterialKind,
    color: [f32; 4],
    spec: Option<(f32, u32)>,
    fresnel: Option<f32>,
    emissive: bool,
    blend: bool,
    texture: Option<(AddressMode, FilterMode, MipmapFilterMode, f32)>,
}

fn object_strategy() -> impl Strategy<Value = Ob> {
    (
        prop_oneof![Just(MeshKind::Cube), Just(MeshKind::Sphere), Just(MeshKind::Plane)],
        (-1.2f32..1.2, -0.8f32..0.8, -1.5f32..0.8),
        (0.0f32..360.0, 0.0f32..360.0, 0.0f32..360.0),
        0.3f32..1.6,
        prop_oneof![Just(MaterialKind::Unlit), Just(MaterialKind::Lit), Just(MaterialKind::Reflective)],
        (0.0f32..1.0, 0.0f32..1.0, 0.0f32..1.0, 0.2f32..1.0),
        proptest::option::of((0.1f32..1.0, 1u32..64)),
        proptest::option::of(0.0f32..0.5),
        any::<bool>(),
        any::<bool>(),
        proptest::option::of((
            prop_oneof![Just(AddressMode::Repeat), Just(AddressMode::MirrorRepeat), Just(AddressMode::ClampToEdge)],
            prop_oneof![Just(FilterMode::Nearest), Just(FilterMode::Linear)],
            prop_oneof![Just(MipmapFilterMode::Nearest), Just(MipmapFilterMode::Linear)],
            0.5f32..6.0,
        )),
    )
        .prop_map(|(mesh, at, rot, scale, kind, c, spec, fresnel, emissive, blend, texture)| Ob {
            mesh,
            at,
            rot,
            scale,
            kind,
            color: [c.0, c.1, c.2, c.3],
            spec,
            fresnel,
            emissive,
            blend,
            texture,
        })
}

fn build(obs: &[Ob], format: TextureFormat, point_light: Option<(f32, f32, f32)>, shadows: bool) -> Scene {
    let camera = Camera {
        position: Vec3::new(0.0, 0.4, 3.0),
        target: Vec3::new(0.0, 0.0, 0.0),
        fov_y_degrees: 55.0,
        ..Camera::default()
    };
    let mut b = Scene::builder(48, 36).format(format).camera(camera).procedural_sky(ProceduralSky::Daylight, 16);
    b = b.light(Light::directional(Vec3::new(-0.3, -1.0, -0.4), 0.6));
    if let Some((x, y, z)) = point_light {
        let l = Light::point(Vec3::new(x, y, z), 4.0);
        b = b.light(if shadows { l.with_shadows(16) } else { l });
    }
    for o in obs {
        let mut ob = ObjectBuilder::new(o.mesh)
            .position(Vec3::new(o.at.0, o.at.1, o.at.2))
            .rotation_degrees(Vec3::new(o.rot.0, o.rot.1, o.rot.2))
            .scale(o.scale)
            .material(o.kind)
            .color(o.color);
        if let Some((s, n)) = o.spec {
            ob = ob.specular(s, n);
        }
        if let Some(f) = o.fresnel {
            ob = ob.fresnel(f);
        }
        if o.emissive {
            ob = ob.emissive([0.05, 0.1, 0.02]);
        }
        if o.blend {
            ob = ob.blend(BlendMode::Alpha);
        }
        if let Some((address, filter, mip, _)) = o.texture {
            let mut s = Sampler::new(filter, mip);
            (s.address_mode_u, s.address_mode_v) = (address, address);
            ob = ob.texture(checker(8), s);
        }
        b = b.object(ob);
    }
    b.build().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The oracle's own frame lies inside the intervals of both profiles for random objects:
    /// meshes, transforms, materials (unlit, lit with specular, reflective with Fresnel, emissive),
    /// alpha blending, 2D textures with every address mode and mip filter, a directional and a
    /// point light with or without a shadow cube, and every target format.
    #[test]
    fn the_oracle_lies_inside_its_intervals_with_objects(
        obs in proptest::collection::vec(object_strategy(), 1..4),
        format in prop_oneof![
            Just(TextureFormat::Rgba8Unorm),
            Just(TextureFormat::Rgba8UnormSrgb),
            Just(TextureFormat::Rgba16Float),
            Just(TextureFormat::Rgba32Float),
        ],
        light in proptest::option::of((-2.0f32..2.0, 1.0f32..3.0, -1.0f32..2.0)),
        shadows in any::<bool>(),
    ) {
        let scene = build(&obs, format, light, shadows);
        let img = frame(&scene);
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let iv = verdict::intervals(&scene, &p).unwrap();
            let j = verdict::judge_target(&iv, &img, Path::new("oracle.png")).unwrap();
            prop_assert!(j.passed(), "under {}: {} failing, worst {:?}", p.name, j.failing, j.worst.first());
        }
    }
}

/// Every golden camera frame (the oracle's own PNG) lies inside its intervals under both profiles.
/// (How long a verdict takes is the benchmarks' business: a wall-clock bound here failed a debug
/// run whose two cores were shared with a build.)
#[test]
fn every_golden_frame_lies_inside_its_intervals() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let mut judged = 0;
    for path in skyrast::golden::find_scenes(&root).unwrap() {
        let scene = Scene::load(&path).unwrap();
        if scene.bake.is_some() || scene.width * scene.height > 200 * 150 {
            continue;
        }
        let png = skyrast::io::open_image(&path.with_extension("png"), u64::MAX).unwrap();
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let iv = verdict::intervals(&scene, &p).unwrap();
            let j = verdict::judge_image(&iv, &png, &path).unwrap();
            assert!(
                j.passed(),
                "{} under {}: {} failing, worst {:?}",
                path.display(),
                p.name,
                j.failing,
                j.worst.first()
            );
        }
        judged += 1;
    }
    assert!(judged >= 50, "{judged} goldens judged");
}

/// `passes/transparent` with the source and destination factors of its alpha-blended panes
/// swapped (`dst * a + src * (1 - a)` in effect): the panes fail where they cover the sky.
#[test]
fn a_swapped_blend_factor_fails() {
    let scene = golden("passes/transparent.toml");
    let mut wrong = scene.clone();
    for ob in &mut wrong.objects {
        if let Some(b) = &mut ob.pipeline.blend {
            let c = b.color;
            b.color = BlendComponent { src_factor: c.dst_factor, dst_factor: c.src_factor, operation: c.operation };
        }
    }
    let s = share(&scene, &frame(&wrong), &Precision::VULKAN_CORE);
    // Measured: 0.215 of the frame (where the panes cover the sky and the sphere).
    assert!(s > 0.15, "swapped blend factors: {s}");
    assert_eq!(share(&scene, &frame(&scene), &Precision::VULKAN_CORE), 0.0);
}

/// The sky drawn with lighting: each sky pixel multiplied by the default ambient plus a Lambert
/// term of the box's inward normal under the default light, as a renderer that shades the sky
/// like an object would. Most of the sky fails.
#[test]
fn a_lit_sky_fails() {
    let scene = golden("sky/unorm.toml");
    let img = frame(&scene);
    let view = skyrast::render::View::from_camera(&scene.camera, scene.width, scene.height);
    let inv = view.sky_view_projection.as_dmat4().inverse();
    let l = skyrast::render::DEFAULT_LIGHT_DIR.as_dvec3().normalize();
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));
    let texels: Vec<[f32; 4]> = img
        .texels()
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (x, y) = ((i as u32 % scene.width) as f64 + 0.5, (i as u32 / scene.width) as f64 + 0.5);
            let p = inv * skyrast::glam::DVec4::new(2.0 * x / w - 1.0, 1.0 - 2.0 * y / h, 0.0, 1.0);
            let d: DVec3 = (p.truncate() / p.w).normalize();
            // The box's faces seen from inside face the eye: the normal is -d.
            let k = (0.25 + 0.75 * (-d).dot(l).max(0.0)) as f32;
            [t[0] * k, t[1] * k, t[2] * k, t[3]]
        })
        .collect();
    let s = share(&scene, &target(&scene, &texels), &Precision::VULKAN_CORE);
    // Measured: every pixel (1.000).
    assert!(s > 0.8, "lit sky: {s}");
}

/// Blinn-Phong with the wrong exponent (8 for 32): the highlights fail.
#[test]
fn a_wrong_specular_exponent_fails() {
    let scene = golden("envmap/lit_specular.toml");
    let mut wrong = scene.clone();
    let mut changed = 0;
    for ob in &mut wrong.objects {
        if ob.material.specular > 0.0 {
            ob.material.shininess = (ob.material.shininess / 4).max(1);
            changed += 1;
        }
    }
    assert!(changed > 0);
    let s = share(&scene, &frame(&wrong), &Precision::VULKAN_CORE);
    // Measured: 0.053 of the frame (around each highlight).
    assert!(s > 0.005, "wrong specular exponent: {s}");
}

/// Schlick's Fresnel with the wrong F0 (0.5 more): the mirrors' centres fail.
#[test]
fn a_wrong_fresnel_term_fails() {
    let scene = golden("envmap/fresnel_tint.toml");
    let mut wrong = scene.clone();
    for ob in &mut wrong.objects {
        if let Some(f) = &mut ob.material.fresnel {
            *f = (*f + 0.5).min(1.0);
        }
    }
    let s = share(&scene, &frame(&wrong), &Precision::VULKAN_CORE);
    // Measured: 0.057 of the frame.
    assert!(s > 0.03, "wrong Fresnel F0: {s}");
}

/// A point light's shadow left out: the floor where the sphere and the cube shade it fails, and
/// nothing else does (shadow edges are relaxed: either outcome is allowed there).
#[test]
fn a_missing_shadow_fails() {
    let scene = golden("shadows/sphere_on_floor.toml");
    let mut wrong = scene.clone();
    for l in &mut wrong.lights {
        l.shadow_map_size = 0;
    }
    let s = share(&scene, &frame(&wrong), &Precision::VULKAN_CORE);
    // Measured: 0.018 of the frame.
    assert!(s > 0.01, "missing shadow: {s}");
}

/// `scene` drawn `dx` pixels to the right and `dy` down (the projection pre-multiplied by a
/// clip-space shift).
fn shifted(scene: &Scene, dx: f32, dy: f32) -> Scene {
    let shift = skyrast::glam::Mat4::from_translation(Vec3::new(
        2.0 * dx / scene.width as f32,
        -2.0 * dy / scene.height as f32,
        0.0,
    ));
    let mut moved = scene.clone();
    let aspect = scene.width as f32 / scene.height as f32;
    moved.camera.matrices = Some(skyrast::render::CameraMatrices {
        view: scene.camera.view(),
        projection: shift * scene.camera.projection(aspect),
    });
    moved
}

/// An object drawn a quarter pixel to the right: pixels along its silhouette change coverage by
/// more than the snapping allows and fail.
#[test]
fn an_object_a_quarter_pixel_off_fails_at_its_edges() {
    let scene = golden("passes/cull_back.toml");
    let s = share(&scene, &frame(&shifted(&scene, 0.25, 0.0)), &Precision::VULKAN_CORE);
    // Measured: 0.0013 of the frame, all on the silhouettes.
    assert!(s > 0.001, "a quarter pixel: {s}");
}

/// Float targets are judged in their own values: an `rgba16float` sky one percent too bright fails
/// under `vulkan-2022` (the output rounded to either neighbouring binary16 value), its own frame
/// passes.
#[test]
fn a_float16_sky_one_percent_off_fails_under_vulkan_2022() {
    let scene = golden("sky/float16.toml");
    let img = frame(&scene);
    let p = Precision::VULKAN_2022;
    assert_eq!(share(&scene, &img, &p), 0.0);
    let off =
        target(&scene, &img.texels().iter().map(|t| [t[0] * 1.01, t[1] * 1.01, t[2] * 1.01, t[3]]).collect::<Vec<_>>());
    let s = share(&scene, &off, &p);
    // Measured: 0.93 (the darkest texels move by less than a binary16 step).
    assert!(s > 0.8, "float16 one percent off: {s}");
    let width = verdict::intervals(&scene, &Precision::VULKAN_CORE).unwrap().mean_width();
    eprintln!("sky/float16 mean width under vulkan-core: {width:.2} levels");
}

/// The same object moved by less than the snapping (0.9/16 pixel, either way along either axis):
/// the pixels whose centres lie that close to its silhouette may be covered or not, so the frame
/// passes under both profiles, with some pixels changed (the move is seen). Before this, the
/// moved-within tests had no silhouette in view, and the coverage test's uncertain band could be
/// inverted unnoticed.
#[test]
fn an_object_moved_within_the_snapping_passes() {
    let scene = golden("passes/cull_back.toml");
    let img = frame(&scene);
    let by = 0.9 / 16.0;
    let mut changed = 0;
    for (dx, dy) in [(by, 0.0), (-by, 0.0), (0.0, by), (0.0, -by)] {
        let moved = frame(&shifted(&scene, dx, dy));
        changed += img.texels().iter().zip(moved.texels().iter()).filter(|(a, b)| a != b).count();
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            assert_eq!(share(&scene, &moved, &p), 0.0, "moved by ({dx}, {dy}) under {}", p.name);
        }
    }
    eprintln!("{changed} pixels changed by the four moves");
    assert!(changed > 0, "the moves changed no pixel: the test shows nothing");
}
