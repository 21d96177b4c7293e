//! The lecture's sky, as tests: depth exactly 1.0, the depth-compare story, culling from inside, the
//! sky first or last, and the box following the camera.

use std::path::Path;

use skyrast::pipeline::{CompareFunction, CullMode};
use skyrast::{Frame, RasterConfig, Scene};

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, Path::new("test.toml"), Path::new(".")).unwrap()
}

fn render(text: &str) -> Frame {
    scene(text).render(RasterConfig::default()).unwrap()
}

const W: u64 = 96;
const H: u64 = 64;

fn sky_only(compare: &str, cull: &str) -> String {
    format!(
        "[output]\nwidth = {W}\nheight = {H}\nclear_color = [0.0, 0.0, 0.0, 1.0]\n\
         [camera]\ntarget = [0.6, 0.3, -1.0]\nfov_y_degrees = 100.0\n\
         [sky]\nprocedural = \"debug\"\nsize = 16\ndepth_compare = \"{compare}\"\ncull = \"{cull}\"\ndepth_write = true\n"
    )
}

fn kebab(f: CompareFunction) -> &'static str {
    match f {
        CompareFunction::Never => "never",
        CompareFunction::Less => "less",
        CompareFunction::Equal => "equal",
        CompareFunction::LessEqual => "less-equal",
        CompareFunction::Greater => "greater",
        CompareFunction::NotEqual => "not-equal",
        CompareFunction::GreaterEqual => "greater-equal",
        CompareFunction::Always => "always",
    }
}

/// Against a depth buffer cleared to 1.0, the sky (depth exactly 1.0) passes exactly the functions
/// that accept equality. `Equal` passing everywhere proves the depth is 1.0 to the bit.
#[test]
fn sky_depth_is_exactly_one() {
    for f in CompareFunction::ALL {
        let frame = render(&sky_only(kebab(f), "front"));
        let s = frame.stats_of(skyrast::DrawItem::Sky);
        assert_eq!(s.fragments_rasterized, W * H, "{f:?}: the sky box covers every pixel once");
        let expected = if matches!(
            f,
            CompareFunction::Equal
                | CompareFunction::LessEqual
                | CompareFunction::GreaterEqual
                | CompareFunction::Always
        ) {
            W * H
        } else {
            0
        };
        assert_eq!(s.fragments_shaded, expected, "{f:?}");
        assert_eq!(s.depth_passed + s.depth_failed, W * H, "{f:?}");
        assert!(frame.depth.texels().iter().all(|&d| d == 1.0), "{f:?}: depth stays exactly 1.0");
    }
}

/// The lecture's warning: with `less` the sky draws nothing at all (its depth equals the clear value).
#[test]
fn with_less_the_sky_draws_nothing() {
    let frame = render(&sky_only("less", "front"));
    assert_eq!(frame.stats_of(skyrast::DrawItem::Sky).fragments_shaded, 0);
    assert!(frame.color.texels().iter().all(|t| *t == [0.0, 0.0, 0.0, 1.0]), "only the clear colour remains");
}

/// Seen from inside, every face of the box is a back face: culling front faces keeps all of them,
/// culling back faces removes the whole sky, and no culling gives the same bytes as culling front.
#[test]
fn the_box_is_seen_from_inside() {
    let front = render(&sky_only("less-equal", "front"));
    let back = render(&sky_only("less-equal", "back"));
    let none = render(&sky_only("less-equal", "none"));
    assert_eq!(front.stats_of(skyrast::DrawItem::Sky).fragments_shaded, W * H);
    assert_eq!(back.stats_of(skyrast::DrawItem::Sky).fragments_shaded, 0);
    assert_eq!(back.stats_of(skyrast::DrawItem::Sky).primitives_rasterized, 0);
    assert!(back.stats_of(skyrast::DrawItem::Sky).primitives_culled > 0);
    assert_eq!(none.color, front.color);
}

fn with_objects(order: &str, compare: &str) -> String {
    format!(
        "[output]\nwidth = {W}\nheight = {H}\n\
         [camera]\nposition = [0.0, 0.5, 2.0]\ntarget = [0.0, 0.0, -2.0]\nfov_y_degrees = 70.0\n\
         [sky]\nprocedural = \"daylight\"\nsize = 32\norder = \"{order}\"\ndepth_compare = \"{compare}\"\n\
         [[object]]\nmesh = \"sphere\"\nposition = [-0.6, 0.0, -1.5]\n\
         [[object]]\nmesh = \"cube\"\nposition = [0.7, 0.1, -2.0]\nrotation_degrees = [10.0, 30.0, 0.0]\n\
         [[object]]\nmesh = \"plane\"\nposition = [0.0, -0.5, -2.0]\nscale = 6.0\n"
    )
}

/// With less-equal the sky fills exactly the pixels no object covers: drawn last it shades only
/// those; drawn first it shades every pixel and the objects overwrite most. Both give the same bytes.
#[test]
fn less_equal_fills_exactly_the_uncovered_pixels() {
    let last = render(&with_objects("last", "less-equal"));
    let first = render(&with_objects("first", "less-equal"));
    assert_eq!(last.color.to_bytes(), first.color.to_bytes(), "sky first and sky last give identical bytes");
    let uncovered = last.depth.texels().iter().filter(|&&d| d == 1.0).count() as u64;
    assert!(uncovered > 0 && uncovered < W * H, "the objects must hide part of the sky ({uncovered})");
    assert_eq!(last.stats_of(skyrast::DrawItem::Sky).fragments_shaded, uncovered);
    assert_eq!(first.stats_of(skyrast::DrawItem::Sky).fragments_shaded, W * H);
    assert!(
        first.stats_of(skyrast::DrawItem::Sky).fragments_shaded
            > last.stats_of(skyrast::DrawItem::Sky).fragments_shaded
    );

    // Without a sky the uncovered pixels keep the clear colour; with it, they are exactly the pixels
    // that changed.
    let no_sky_text = with_objects("last", "less-equal");
    let no_sky_text = no_sky_text
        .replace("[sky]\nprocedural = \"daylight\"\nsize = 32\norder = \"last\"\ndepth_compare = \"less-equal\"\n", "");
    let no_sky = render(&no_sky_text);
    assert!(no_sky.draws.iter().all(|d| d.id.item != skyrast::DrawItem::Sky));
    let (with, without) = (last.color.texels(), no_sky.color.texels());
    for (i, d) in last.depth.texels().iter().enumerate() {
        let changed = with[i] != without[i];
        if *d == 1.0 {
            assert!(changed, "pixel {i}: an uncovered pixel must show the sky");
        } else {
            assert!(!changed, "pixel {i}: the sky must not touch a covered pixel");
        }
    }
}

/// Drawn last with `less`, the sky draws nothing, and what the objects drew is untouched.
#[test]
fn sky_last_with_less_leaves_the_clear_colour() {
    let frame = render(&with_objects("last", "less"));
    assert_eq!(frame.stats_of(skyrast::DrawItem::Sky).fragments_shaded, 0);
    let uncovered: Vec<usize> = (0..frame.depth.texels().len()).filter(|&i| frame.depth.texels()[i] == 1.0).collect();
    assert!(!uncovered.is_empty());
    let colors = frame.color.texels();
    assert!(uncovered.iter().all(|&i| colors[i] == [0.0, 0.0, 0.0, 1.0]));
}

/// The sky box is centred on the camera wherever it is: the view without translation.
#[test]
fn the_sky_follows_the_camera() {
    let at = |pos: &str, target: &str| {
        render(&format!(
            "[output]\nwidth = 64\nheight = 48\n[camera]\nposition = {pos}\ntarget = {target}\n\
             [sky]\nprocedural = \"direction\"\nsize = 16\n"
        ))
        .color
    };
    let origin = at("[0.0, 0.0, 0.0]", "[0.5, 0.25, -1.0]");
    let far = at("[1000.0, -250.0, 64.0]", "[1000.5, -249.75, 63.0]");
    assert_eq!(origin, far);
    // ...and it does change with the view direction.
    assert_ne!(origin, at("[0.0, 0.0, 0.0]", "[-0.5, 0.25, -1.0]"));
}

/// `SkyShader::new`, the library's entry for users who draw a sky in their own passes, removes the
/// view's translation itself: from a moved camera it draws the same bytes as the scene path and as a
/// camera at the origin looking the same way.
#[test]
fn sky_shader_new_ignores_the_camera_position() {
    let text = |pos: &str, target: &str| {
        format!(
            "[output]\nwidth = 64\nheight = 48\n[camera]\nposition = {pos}\ntarget = {target}\n\
             [sky]\nprocedural = \"direction\"\nsize = 16\n"
        )
    };
    let moved = scene(&text("[40.0, -7.0, 12.5]", "[41.0, -6.5, 11.75]"));
    let at_origin = scene(&text("[0.0, 0.0, 0.0]", "[1.0, 0.5, -0.75]"));
    let by_hand = |s: &Scene| {
        let sky = s.sky.as_ref().unwrap();
        let mut color = skyrast::ColorTarget::try_new(s.width, s.height, s.format).unwrap();
        color.clear(s.clear_color);
        let mut depth = skyrast::DepthTarget::try_new(s.width, s.height, s.depth_clear).unwrap();
        {
            let mut pass =
                skyrast::pipeline::RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
            let aspect = s.width as f32 / s.height as f32;
            let shader = skyrast::render::SkyShader::new(&s.camera, aspect, &sky.cube, sky.sampler);
            skyrast::render::draw_sky(&mut pass, &sky.pipeline, &shader).unwrap();
        }
        color
    };
    let frame = moved.render(RasterConfig::default()).unwrap();
    let hand = by_hand(&moved);
    assert_eq!(hand, frame.color, "SkyShader::new from a moved camera draws what the scene path draws");
    assert_eq!(hand, by_hand(&at_origin), "the camera's position does not move the sky");
}

/// Thread counts and tile sizes never change the bytes (the property suite checks more cases).
#[test]
fn sky_bytes_are_independent_of_threads_and_tiles() {
    let s = scene(&with_objects("last", "less-equal"));
    let reference = skyrast::with_threads(1, || s.render(RasterConfig::default())).unwrap().unwrap();
    for threads in [1, 2, 3] {
        for tile in [2, 6, 16, 128] {
            let f = skyrast::with_threads(threads, || s.render(RasterConfig::try_new(tile).unwrap())).unwrap().unwrap();
            assert_eq!(f.color, reference.color, "threads {threads}, tile {tile}");
            assert_eq!(f.depth, reference.depth, "threads {threads}, tile {tile}");
            assert_eq!(f.draws, reference.draws, "statistics, threads {threads}, tile {tile}");
            // The same through the configuration's own thread count.
            let g = s.render(RasterConfig::try_new(tile).unwrap().with_threads(threads)).unwrap();
            assert_eq!((&g.color, &g.depth, &g.draws), (&f.color, &f.depth, &f.draws));
        }
    }
}

#[test]
fn cull_mode_reaches_the_pipeline() {
    let s = scene(&sky_only("less-equal", "back"));
    assert_eq!(s.sky.as_ref().unwrap().pipeline.primitive.cull_mode, CullMode::Back);
    // A scene's [sky] with no state keys is the lecture's preset.
    let s = scene("[sky]\nprocedural = \"debug\"\nsize = 4\n");
    assert_eq!(s.sky.as_ref().unwrap().pipeline, skyrast::pipeline::PipelineState::SKY);
}

/// The lecture's animated sky: the frame at time 0 and after a whole turn are identical; turning
/// the sky by an angle shows what turning the camera the other way shows (judged by the spec's
/// intervals, vulkan-2022, every pixel); a mirror sees the turned sky too.
#[test]
fn an_animated_sky_turns_exactly() {
    use skyrast::glam::{Mat3, Vec3};
    use skyrast::verdict::{self, Precision};
    let camera = skyrast::Camera {
        position: Vec3::ZERO,
        target: Vec3::new(0.7, 0.2, -1.0),
        fov_y_degrees: 70.0,
        ..skyrast::Camera::default()
    };
    let axis = Vec3::new(0.2, 1.0, 0.1);
    let turning = Scene::builder(64, 48)
        .camera(camera)
        .procedural_sky(skyrast::ProceduralSky::Debug, 16)
        .sky_rotation(axis, 25.0, 36.0)
        .build()
        .unwrap();
    let config = skyrast::RasterConfig::default();
    let at = |t: f32| turning.at_time(t).render(config).unwrap().color;
    // 36 degrees a second: a whole turn every 10 s, and exactly the same bytes.
    assert_eq!(at(0.0), at(10.0));
    assert_eq!(at(2.5), at(-7.5));
    assert_ne!(at(0.0), at(2.5), "the sky turns");
    assert_eq!(turning.sky.as_ref().unwrap().rotation.degrees_at(10.0), 25.0);
    // At t = 1 the sky has turned 61 degrees: the same as the camera turned -61 degrees.
    let frame = at(1.0).to_image().to_rgba8();
    let back = Mat3::from_axis_angle(axis.normalize(), (-61f32).to_radians());
    let still = Scene::builder(64, 48)
        .camera(skyrast::Camera { target: back * camera.target, up: back * camera.up, ..camera })
        .procedural_sky(skyrast::ProceduralSky::Debug, 16)
        .build()
        .unwrap();
    let iv = verdict::intervals(&still, &Precision::VULKAN_2022).unwrap();
    let j = verdict::judge(&iv, &frame, std::path::Path::new("turned.png")).unwrap();
    assert!(j.passed(), "{} pixels outside, worst {:?}", j.failing, j.worst.first());
    // Rotation keys of zero change nothing.
    let plain =
        Scene::builder(64, 48).camera(camera).procedural_sky(skyrast::ProceduralSky::Debug, 16).build().unwrap();
    let zero = Scene::builder(64, 48)
        .camera(camera)
        .procedural_sky(skyrast::ProceduralSky::Debug, 16)
        .sky_rotation(axis, 0.0, 0.0)
        .build()
        .unwrap();
    assert_eq!(plain.render(config).unwrap().color, zero.at_time(5.0).render(config).unwrap().color);
    // A mirror sphere's centre reflects the direction straight back at the camera (+Z): it shows
    // what a camera looking along +Z sees at its centre, with the sky turned the same way.
    let mirror = Scene::builder(33, 33)
        .camera(skyrast::Camera {
            position: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            ..skyrast::Camera::default()
        })
        .procedural_sky(skyrast::ProceduralSky::Debug, 16)
        .sky_rotation(axis, 70.0, 0.0)
        .object(skyrast::ObjectBuilder::new(skyrast::MeshKind::Sphere).material(skyrast::MaterialKind::Reflective))
        .build()
        .unwrap();
    let behind = Scene::builder(33, 33)
        .camera(skyrast::Camera { position: Vec3::ZERO, target: Vec3::Z, ..skyrast::Camera::default() })
        .procedural_sky(skyrast::ProceduralSky::Debug, 16)
        .sky_rotation(axis, 70.0, 0.0)
        .build()
        .unwrap();
    let centre = |s: &Scene| s.render(config).unwrap().color.to_image().to_rgba8().get_pixel(16, 16).0;
    let (m, b) = (centre(&mirror), centre(&behind));
    assert!((0..3).all(|c| m[c].abs_diff(b[c]) <= 2), "mirror {m:?}, behind {b:?}");
}

/// A turned sky's axis and speeds are checked like every other key.
#[test]
fn sky_rotation_keys_are_checked() {
    let base = "[sky]\nprocedural = \"debug\"\nsize = 4\n";
    for (keys, needle) in [
        ("rotation_axis = [0, 0, 0]\n", "rotation_axis must not be zero"),
        ("rotation_degrees = nan\n", "rotation_degrees must be finite"),
        ("degrees_per_second = 1e30\n", "degrees_per_second must be within"),
    ] {
        let e = Scene::from_toml(&format!("{base}{keys}"), std::path::Path::new("r.toml"), std::path::Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
}

/// A camera given as an application's matrices draws what the same camera given by position,
/// target and field of view draws: the same bytes for the sky and unlit objects, and reflections
/// within a level (their eye comes from the view matrix's inverse); bad matrices are refused.
#[test]
fn a_camera_from_matrices_is_the_same_camera() {
    use skyrast::glam::Vec3;
    let camera = skyrast::Camera {
        position: Vec3::new(0.5, 1.0, 4.0),
        target: Vec3::new(0.0, 0.3, 0.0),
        fov_y_degrees: 55.0,
        ..skyrast::Camera::default()
    };
    let (w, h) = (64u32, 40u32);
    let matrices =
        skyrast::render::CameraMatrices { view: camera.view(), projection: camera.projection(w as f32 / h as f32) };
    let scene = |c: skyrast::Camera, kind: skyrast::MaterialKind| {
        Scene::builder(w, h)
            .camera(c)
            .procedural_sky(skyrast::ProceduralSky::Debug, 16)
            .object(skyrast::ObjectBuilder::new(skyrast::MeshKind::Sphere).scale(1.5).material(kind))
            .build()
            .unwrap()
            .render(RasterConfig::default())
            .unwrap()
            .color
            .to_image()
            .to_rgba8()
    };
    let by_matrices = skyrast::Camera { matrices: Some(matrices), ..skyrast::Camera::default() };
    assert_eq!(scene(camera, skyrast::MaterialKind::Unlit), scene(by_matrices, skyrast::MaterialKind::Unlit));
    let (a, b) =
        (scene(camera, skyrast::MaterialKind::Reflective), scene(by_matrices, skyrast::MaterialKind::Reflective));
    let worst = a.pixels().zip(b.pixels()).flat_map(|(p, q)| (0..4).map(move |c| p[c].abs_diff(q[c]))).max();
    assert!(worst <= Some(1), "{worst:?}");
    let m16 = |v: f32| format!("[{}]", vec![v.to_string(); 16].join(", "));
    for (keys, needle) in [
        (format!("view = {}\nprojection = {}\n", m16(0.0), m16(1.0)), "view matrix is not invertible"),
        (format!("view = {}\n", m16(1.0)), "`view` and `projection` go together"),
        ("view = [1, 0, 0]\nprojection = [1, 0, 0]\n".to_string(), "needs 16 (column-major)"),
    ] {
        let text = format!("[camera]\n{keys}");
        let e = Scene::from_toml(&text, Path::new("m.toml"), Path::new(".")).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
}
