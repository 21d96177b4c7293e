//! Spec verdicts (docs/DESIGN.md §11): the oracle's frames and an exact f64 ray reference lie inside
//! the intervals; deliberately wrong renders fail, each with the share of pixels it fails.

use proptest::prelude::*;
use skyrast::glam::{DVec3, Vec3};
use skyrast::verdict::{self, Precision};
use skyrast::{Camera, CubeFace, CubeMap, FilterMode, MipmapFilterMode, RasterConfig, Scene, TextureFormat};

/// A smooth, per-face distinct cube map: colour gradients with each face its own hue.
fn smooth_cube(size: u32, format: TextureFormat) -> CubeMap {
    CubeMap::try_from_fn(size, format, |f, x, y| {
        let (s, t) = ((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32);
        let k = f.index() as f32 / 6.0;
        [0.15 + 0.7 * s, 0.2 + 0.6 * t, 0.1 + 0.8 * k, 1.0]
    })
    .unwrap()
}

/// A high-contrast cube: a checker of 2-texel squares, faces in different colours.
fn checker_cube(size: u32, format: TextureFormat) -> CubeMap {
    CubeMap::try_from_fn(size, format, |f, x, y| {
        let on = ((x / 2) + (y / 2)) % 2 == 0;
        let k = f.index() as f32 / 5.0;
        if on {
            [0.9, 0.85 * k, 0.2, 1.0]
        } else {
            [0.05, 0.3, 0.9 - 0.6 * k, 1.0]
        }
    })
    .unwrap()
}

fn sky_scene(cube: CubeMap, w: u32, h: u32, look: Vec3, fov: f32, filter: FilterMode, format: TextureFormat) -> Scene {
    let camera = Camera { position: Vec3::ZERO, target: look, fov_y_degrees: fov, ..Camera::default() };
    Scene::builder(w, h)
        .format(format)
        .camera(camera)
        .sky_cube(cube)
        .sky_sampling(filter, 1, MipmapFilterMode::Nearest)
        .build()
        .unwrap()
}

fn oracle(scene: &Scene) -> skyrast::image::RgbaImage {
    scene.render(RasterConfig::default()).unwrap().color.to_image().to_rgba8()
}

fn judged(scene: &Scene, img: &skyrast::image::RgbaImage, p: &Precision) -> verdict::Judgement {
    let iv = verdict::intervals(scene, p).unwrap();
    verdict::judge(&iv, img, std::path::Path::new("frame.png")).unwrap()
}

/// What a renderer may get wrong, for the reference to reproduce.
#[derive(Clone, Copy, Default)]
struct Flaws {
    /// Face whose s runs the wrong way.
    mirrored_face: Option<CubeFace>,
    /// `u = s * N` instead of `s * N - 1/2` (linear).
    half_texel: bool,
    /// sRGB texels filtered as if they were linear codes.
    no_srgb_decode: bool,
    /// Each face filtered clamped to its own edges (no seamless filtering).
    clamped_faces: bool,
}

/// The exact f64 reference of a level-0 sky: the ray through each pixel centre, the face by the
/// major axis (ties z, y, x), nearest `floor(s N)` or seamless bilinear with the corner rule, the
/// output rounded to nearest.
fn reference(scene: &Scene, flaws: Flaws) -> skyrast::image::RgbaImage {
    let sky = scene.sky.as_ref().unwrap();
    let cube = sky.cube.base();
    let n = i64::from(cube.size());
    let view = skyrast::render::View::from_camera(&scene.camera, scene.width, scene.height);
    let inv = view.sky_view_projection.as_dmat4().inverse();
    let texel = |f: CubeFace, i: i64, j: i64| -> Option<[f64; 4]> {
        let (f, x, y) = if flaws.clamped_faces {
            (f, i.clamp(0, n - 1), j.clamp(0, n - 1))
        } else {
            skyrast::cube::resolve_texel(f, i, j, n)?
        };
        let v = cube.texel(f, x as u32, y as u32);
        let v = if flaws.no_srgb_decode && cube.format() == TextureFormat::Rgba8UnormSrgb {
            let c = TextureFormat::Rgba8UnormSrgb.encode8(v);
            [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, v[3]]
        } else {
            v
        };
        Some(v.map(f64::from))
    };
    skyrast::image::RgbaImage::from_fn(scene.width, scene.height, |x, y| {
        let ndc = skyrast::glam::DVec4::new(
            2.0 * (f64::from(x) + 0.5) / f64::from(scene.width) - 1.0,
            1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(scene.height),
            0.0,
            1.0,
        );
        let p = inv * ndc;
        let r: DVec3 = p.truncate() / p.w;
        let (face, s, t) = {
            let (ax, ay, az) = (r.x.abs(), r.y.abs(), r.z.abs());
            let (f, ma, sc, tc) = if az >= ax && az >= ay {
                if r.z < 0.0 {
                    (CubeFace::NegativeZ, az, -r.x, -r.y)
                } else {
                    (CubeFace::PositiveZ, az, r.x, -r.y)
                }
            } else if ay >= ax {
                if r.y < 0.0 {
                    (CubeFace::NegativeY, ay, r.x, -r.z)
                } else {
                    (CubeFace::PositiveY, ay, r.x, r.z)
                }
            } else if r.x < 0.0 {
                (CubeFace::NegativeX, ax, r.z, -r.y)
            } else {
                (CubeFace::PositiveX, ax, -r.z, -r.y)
            };
            (f, (sc / ma + 1.0) / 2.0, (tc / ma + 1.0) / 2.0)
        };
        let s = if flaws.mirrored_face == Some(face) { 1.0 - s } else { s };
        let nf = n as f64;
        let v = match sky.sampler.mag_filter {
            FilterMode::Nearest => {
                texel(face, ((s * nf).floor() as i64).clamp(0, n - 1), ((t * nf).floor() as i64).clamp(0, n - 1))
                    .unwrap()
            }
            FilterMode::Linear => {
                let half = if flaws.half_texel { 0.0 } else { 0.5 };
                let (u, v) = (s * nf - half, t * nf - half);
                let (i0, j0) = (u.floor() as i64, v.floor() as i64);
                let (a, b) = (u - i0 as f64, v - j0 as f64);
                let mut taps = [
                    texel(face, i0, j0),
                    texel(face, i0 + 1, j0),
                    texel(face, i0, j0 + 1),
                    texel(face, i0 + 1, j0 + 1),
                ];
                if let Some(c) = taps.iter().position(Option::is_none) {
                    let others: Vec<[f64; 4]> = taps.iter().flatten().copied().collect();
                    taps[c] = Some(std::array::from_fn(|k| others.iter().map(|o| o[k]).sum::<f64>() / 3.0));
                }
                let t = taps.map(Option::unwrap);
                std::array::from_fn(|k| {
                    let top = t[0][k] + a * (t[1][k] - t[0][k]);
                    let bottom = t[2][k] + a * (t[3][k] - t[2][k]);
                    top + b * (bottom - top)
                })
            }
        };
        let code = |c: f64, srgb: bool| {
            let c = c.clamp(0.0, 1.0);
            let e = if !srgb {
                c
            } else if c <= 0.003_130_8 {
                12.92 * c
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            };
            (e * 255.0).round() as u8
        };
        let srgb = scene.format == TextureFormat::Rgba8UnormSrgb;
        skyrast::image::Rgba([code(v[0], srgb), code(v[1], srgb), code(v[2], srgb), code(v[3], false)])
    })
}

fn scene_strategy() -> impl Strategy<Value = Scene> {
    (
        4u32..=24,
        prop_oneof![Just(FilterMode::Nearest), Just(FilterMode::Linear)],
        prop_oneof![Just(TextureFormat::Rgba8Unorm), Just(TextureFormat::Rgba8UnormSrgb)],
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
        30.0f32..120.0,
        any::<bool>(),
    )
        .prop_filter("a view direction", |(_, _, _, (x, y, z), _, _)| x * x + y * y + z * z > 0.05)
        .prop_map(|(size, filter, format, (x, y, z), fov, checker)| {
            let cube = if checker { checker_cube(size, format) } else { smooth_cube(size, format) };
            sky_scene(cube, 40, 30, Vec3::new(x, y, z), fov, filter, format)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The oracle's own frame, and the exact f64 reference, lie inside the intervals of both
    /// profiles, for random skies, views, filters and formats.
    #[test]
    fn the_oracle_and_an_exact_reference_lie_inside(scene in scene_strategy()) {
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let j = judged(&scene, &oracle(&scene), &p);
            prop_assert!(j.passed(), "oracle under {}: {} failing, worst {:?}", p.name, j.failing, j.worst.first());
            let j = judged(&scene, &reference(&scene, Flaws::default()), &p);
            prop_assert!(j.passed(), "reference under {}: {} failing, worst {:?}", p.name, j.failing, j.worst.first());
        }
    }
}

/// Mipmapped skies: the oracle's frame at a distance, with nearest and linear mip filtering.
#[test]
fn mipmapped_skies_lie_inside() {
    for mip in [MipmapFilterMode::Nearest, MipmapFilterMode::Linear] {
        let camera = Camera {
            position: Vec3::ZERO,
            target: Vec3::new(0.3, 0.2, -1.0),
            fov_y_degrees: 100.0,
            ..Camera::default()
        };
        let scene = Scene::builder(48, 32)
            .camera(camera)
            .sky_cube(checker_cube(64, TextureFormat::Rgba8UnormSrgb))
            .sky_sampling(FilterMode::Linear, 0, mip)
            .build()
            .unwrap();
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            let j = judged(&scene, &oracle(&scene), &p);
            assert!(j.passed(), "{mip:?} under {}: {} failing, worst {:?}", p.name, j.failing, j.worst.first());
        }
    }
}

fn failing_share(scene: &Scene, flaws: Flaws, p: &Precision) -> f64 {
    judged(scene, &reference(scene, flaws), p).share_failing()
}

/// Each wrong render fails, with its bad pixels where the flaw shows.
#[test]
fn wrong_renders_fail() {
    let srgb = TextureFormat::Rgba8UnormSrgb;
    // Looking at the +X face head on, magnified, high contrast.
    let face_on = sky_scene(checker_cube(8, srgb), 64, 48, Vec3::X, 60.0, FilterMode::Linear, srgb);
    // The corner where +X, +Y and +Z meet, linear.
    let corner = sky_scene(smooth_cube(8, srgb), 64, 48, Vec3::ONE, 70.0, FilterMode::Linear, srgb);
    let core = Precision::VULKAN_CORE;
    let mirrored =
        failing_share(&face_on, Flaws { mirrored_face: Some(CubeFace::PositiveX), ..Flaws::default() }, &core);
    assert!(mirrored > 0.3, "one face mirrored: {mirrored}");
    let half = failing_share(&face_on, Flaws { half_texel: true, ..Flaws::default() }, &core);
    assert!(half > 0.2, "direction offset by half a texel: {half}");
    let no_decode = failing_share(&face_on, Flaws { no_srgb_decode: true, ..Flaws::default() }, &core);
    assert!(no_decode > 0.3, "sRGB decode skipped: {no_decode}");
    let clamped = failing_share(&corner, Flaws { clamped_faces: true, ..Flaws::default() }, &core);
    assert!(clamped > 0.02, "faces clamped at their edges: {clamped}");
    // Each share, as measured when this test was written, for the record: see the README.
    eprintln!("failing shares: mirrored {mirrored:.3}, half texel {half:.3}, no sRGB decode {no_decode:.3}, clamped faces {clamped:.3}");
}

/// An LOD bias of +1 on a mipmapped sky seen face on: the levels it reads are a level too coarse.
#[test]
fn an_lod_bias_of_one_fails() {
    let camera = Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, fov_y_degrees: 90.0, ..Camera::default() };
    // Per-level colours: level k is k/7 grey, so reading one level too coarse is visible everywhere.
    let levels: Vec<CubeMap> = (0..7u32)
        .map(|k| {
            let g = k as f32 / 7.0;
            CubeMap::try_from_fn(64 >> k, TextureFormat::Rgba8Unorm, |_, _, _| [g, g, g, 1.0]).unwrap()
        })
        .collect();
    let cube = skyrast::CubeTexture::from_levels(levels).unwrap();
    // 40 px over a 64-texel face: rho 1.6, lambda 0.68, level 1 (the envelope allows up to 1.24,
    // still level 1). Biased by +1, lambda 1.68 reads level 2. (At an integer lambda the envelope
    // and either rounding would allow the next level: the test avoids that on purpose.)
    let mut scene = Scene::builder(40, 40)
        .camera(camera)
        .sky_cube(smooth_cube(64, TextureFormat::Rgba8Unorm))
        .sky_sampling(FilterMode::Linear, 0, MipmapFilterMode::Nearest)
        .build()
        .unwrap();
    scene.sky.as_mut().unwrap().cube = std::sync::Arc::new(cube);
    let right = oracle(&scene);
    let mut biased = scene.clone();
    let sky = biased.sky.as_mut().unwrap();
    sky.sampler.lod_min_clamp = 1.68;
    let wrong = oracle(&biased);
    let p = Precision::VULKAN_CORE;
    assert!(judged(&scene, &right, &p).passed());
    let share = judged(&scene, &wrong, &p).share_failing();
    assert!(share > 0.5, "LOD bias +1: {share}");
}

/// The intervals are tight enough to matter: 2 levels added to a smooth sky fail under vulkan-2022
/// (and pass under vulkan-core's CTS slack of 4 codes).
#[test]
fn two_levels_on_a_smooth_sky_fail_under_vulkan_2022() {
    let srgb = TextureFormat::Rgba8UnormSrgb;
    let scene = sky_scene(smooth_cube(32, srgb), 48, 32, Vec3::new(0.2, 0.1, -1.0), 60.0, FilterMode::Linear, srgb);
    let mut img = oracle(&scene);
    for p in img.pixels_mut() {
        p.0[1] = p.0[1].saturating_add(2);
    }
    let strict = judged(&scene, &img, &Precision::VULKAN_2022);
    assert!(strict.share_failing() > 0.5, "vulkan-2022: {}", strict.share_failing());
    assert!(judged(&scene, &img, &Precision::VULKAN_CORE).passed());
    let width = verdict::intervals(&scene, &Precision::VULKAN_2022).unwrap().mean_width();
    assert!(width < 4.0, "mean width {width}");
}

/// The nearest-filter fidelity finding (issue 8, docs/DESIGN.md §2.6): the oracle interpolates the
/// direction with barycentrics of the snapped triangle, as Vulkan's rasterization defines them on
/// the vertices' fixed-point framebuffer coordinates; llvmpipe interpolates from the unsnapped
/// positions. Where a ray lies within the snapping's reach of a texel boundary the two, and the
/// exact ray, may pick neighbouring texels. Measured here on 24 random nearest skies (160x150,
/// 16-texel faces, a distinct colour per texel): the oracle and the exact f64 ray disagree on a few
/// pixels in ten thousand, and every one of those frames lies inside the spec's intervals.
#[test]
fn nearest_texel_choice_differs_from_exact_rays_only_within_the_snapping() {
    let unique = |size: u32| {
        CubeMap::try_from_fn(size, TextureFormat::Rgba8Unorm, move |f, x, y| {
            [x as f32 / size as f32, y as f32 / size as f32, f.index() as f32 / 6.0, 1.0]
        })
        .unwrap()
    };
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    let (mut differ, mut total) = (0usize, 0usize);
    for _ in 0..24 {
        let look = Vec3::new(next(), next(), next());
        let fov = 60.0 + 30.0 * next();
        let scene = sky_scene(unique(16), 160, 150, look, fov, FilterMode::Nearest, TextureFormat::Rgba8Unorm);
        let (o, r) = (oracle(&scene), reference(&scene, Flaws::default()));
        differ += o.pixels().zip(r.pixels()).filter(|(a, b)| a != b).count();
        total += o.pixels().count();
        for p in [Precision::VULKAN_CORE, Precision::VULKAN_2022] {
            assert!(judged(&scene, &o, &p).passed(), "the oracle's frame under {}", p.name);
            assert!(judged(&scene, &r, &p).passed(), "the exact reference under {}", p.name);
        }
    }
    let share = differ as f64 / total as f64;
    eprintln!("oracle vs exact rays, nearest: {differ} of {total} pixels ({:.4}%)", 100.0 * share);
    assert!(share < 1e-3, "{share}");
}
