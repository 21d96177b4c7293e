//! Environment mapping: reflections, mip level selection, baked cube maps, dynamic environments,
//! shadows, textures.

use std::path::Path;

use glam::{Mat4, Vec3};
use proptest::prelude::*;
use skyrast::pipeline::{PipelineState, RenderPass};
use skyrast::render::{Material, MaterialShader, MeshVertex, View};
use skyrast::{
    math, ColorTarget, CubeFace, CubeMap, CubeTexture, DepthTarget, FilterMode, MaterialKind, Mesh, MipmapFilterMode,
    RasterConfig, Sampler, Scene, TextureFormat,
};

fn golden(area: &str, case: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(area).join(format!("{case}.toml"))
}

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, Path::new("test.toml"), Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// `reflect(i, n)` is WGSL's `i - 2 dot(n, i) n`: checked against an f64 reference, and a mirror
    /// keeps the angle: |r| = |i| and dot(r, n) = -dot(i, n) for unit n.
    #[test]
    fn reflect_matches_the_reference(i in prop::array::uniform3(-10.0f32..10.0), n in prop::array::uniform3(-1.0f32..1.0)) {
        let n = Vec3::from_array(n);
        prop_assume!(n.length() > 0.1);
        let n = math::normalize3(n);
        let i = Vec3::from_array(i);
        let r = math::reflect(i, n);
        let d = 2.0 * (n.x as f64 * i.x as f64 + n.y as f64 * i.y as f64 + n.z as f64 * i.z as f64);
        let reference = [i.x as f64 - d * n.x as f64, i.y as f64 - d * n.y as f64, i.z as f64 - d * n.z as f64];
        for k in 0..3 {
            prop_assert!((r[k] as f64 - reference[k]).abs() <= 1e-4 * (1.0 + i.length() as f64), "{:?} vs {:?}", r, reference);
        }
        prop_assert!((r.length() - i.length()).abs() <= 1e-4 * (1.0 + i.length()));
        prop_assert!((math::dot3(r, n) + math::dot3(i, n)).abs() <= 1e-4 * (1.0 + i.length()));
    }
}

/// A mirror sphere straight ahead shows, at its centre, the sky directly behind the camera.
#[test]
fn mirror_sphere_centre_shows_the_sky_behind_the_camera() {
    let s = scene(
        "[output]\nwidth = 64\nheight = 64\nformat = \"rgba32float\"\n[camera]\nposition = [0.0, 0.0, 3.0]\n\
         target = [0.0, 0.0, 0.0]\n[sky]\nprocedural = \"direction\"\nsize = 32\nformat = \"rgba32float\"\n\
         [[object]]\nmesh = \"sphere\"\nscale = 2.0\nmaterial = \"reflective\"\n",
    );
    let frame = s.render(RasterConfig::default()).unwrap();
    assert!(frame.depth.depth(32, 32) < 1.0, "the sphere covers the centre");
    // The camera looks down -Z from +Z; behind it is +Z: the direction sky's colour (0.5, 0.5, 1).
    let behind = s.sky.as_ref().unwrap().cube.base().sample(Vec3::Z, FilterMode::Linear);
    let centre = frame.color.pixel(32, 32);
    for c in 0..3 {
        assert!((centre[c] - behind[c]).abs() < 0.03, "centre {centre:?}, sky behind {behind:?}");
    }
    // And not what is in front of the camera (the sky the sphere hides), (0.5, 0.5, 0).
    assert!(centre[2] > 0.95);
}

/// A cube map whose levels are solid colours (level k = colour k), so a frame shows which level each
/// pixel read.
fn level_coded_env(size: u32) -> CubeTexture {
    const COLORS: [[f32; 4]; 8] = [
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 1.0],
        [1.0, 1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0, 1.0],
        [1.0, 0.0, 1.0, 1.0],
        [1.0, 1.0, 1.0, 1.0],
        [0.5, 0.5, 0.5, 1.0],
    ];
    let mut levels = Vec::new();
    let mut n = size;
    let mut k = 0;
    loop {
        levels.push(CubeMap::try_from_fn(n, TextureFormat::Rgba32Float, |_, _, _| COLORS[k]).unwrap());
        if n == 1 {
            break;
        }
        n /= 2;
        k += 1;
    }
    CubeTexture::from_levels(levels).unwrap()
}

/// Mean mip level read by a mirror sphere of radius 0.5 at `distance`, over the pixels it covers.
fn mean_level(distance: f32) -> f32 {
    let env = level_coded_env(128);
    let mesh = Mesh::sphere(16);
    let vertices: Vec<MeshVertex> = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(&position, &normal)| MeshVertex { position, normal, uv: [0.0; 2] })
        .collect();
    let camera = skyrast::Camera { position: Vec3::new(0.0, 0.0, distance), target: Vec3::ZERO, ..Default::default() };
    let view = View::from_camera(&camera, 128, 128);
    let material = Material { kind: MaterialKind::Reflective, ..Default::default() };
    let mut shader = MaterialShader::new(Mat4::IDENTITY, view.view_projection, view.eye, &material);
    shader.env = Some((&env, Sampler::new(FilterMode::Nearest, MipmapFilterMode::Nearest)));
    let mut color = ColorTarget::try_new(128, 128, TextureFormat::Rgba32Float).unwrap();
    let mut depth = DepthTarget::try_new(128, 128, 1.0).unwrap();
    {
        let mut pass = RenderPass::try_new(&mut color, Some(&mut depth), RasterConfig::default()).unwrap();
        pass.draw(&PipelineState::OPAQUE, &shader, &vertices, &mesh.indices).unwrap();
    }
    let codes = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.5, 0.5, 0.5],
    ];
    let (mut sum, mut count) = (0.0, 0.0);
    let colors = color.texels();
    for (i, d) in depth.texels().iter().enumerate() {
        if *d < 1.0 {
            let c = colors[i];
            let level =
                codes.iter().position(|k| k[0] == c[0] && k[1] == c[1] && k[2] == c[2]).expect("a level colour");
            sum += level as f32;
            count += 1.0;
        }
    }
    assert!(count > 0.0);
    sum / count
}

/// Seen small, a reflective sphere reads coarser levels (its reflection vectors change fast across a
/// pixel); seen large, finer ones.
#[test]
fn a_small_reflective_sphere_picks_coarser_levels() {
    let near = mean_level(1.6);
    let far = mean_level(12.0);
    assert!(far > near + 1.5, "mean level near {near}, far {far}");
    assert!(near >= 0.0 && far <= 7.0);
}

/// The cube map baked from the origin has each object at the centre of its own face.
#[test]
fn baked_cube_has_each_axis_object_at_its_face_centre() {
    let s = Scene::load(&golden("bake", "six_axes")).unwrap();
    let job = s.bake.unwrap();
    let mut faces_done = Vec::new();
    let (cube, stats) = s.bake_cube(job.at, job.size, RasterConfig::default(), |f| faces_done.push(f)).unwrap();
    assert_eq!(faces_done, CubeFace::ALL);
    assert!(!stats.is_empty());
    let expected = [
        [0.9, 0.1, 0.1, 1.0], // +X red cube
        [0.1, 0.9, 0.9, 1.0], // -X cyan sphere
        [0.1, 0.9, 0.1, 1.0], // +Y green cube
        [0.9, 0.1, 0.9, 1.0], // -Y magenta sphere
        [0.1, 0.1, 0.9, 1.0], // +Z blue cube
        [0.9, 0.9, 0.1, 1.0], // -Z yellow sphere
    ];
    let n = cube.size();
    for face in CubeFace::ALL {
        let want = s.format.quantize(expected[face.index()]);
        for (x, y) in [(n / 2 - 1, n / 2 - 1), (n / 2, n / 2 - 1), (n / 2 - 1, n / 2), (n / 2, n / 2)] {
            assert_eq!(cube.texel(face, x, y), want, "face {face:?} texel ({x}, {y})");
        }
        // ...and the face's corner shows the sky, not the object.
        assert_ne!(cube.texel(face, 0, 0), want, "face {face:?} corner");
    }
}

/// Baking from the camera's position with a 90-degree camera along -Z gives the -Z face: the bake
/// and an ordinary render agree on orientation.
#[test]
fn baked_face_matches_a_90_degree_camera() {
    let text = "[output]\nwidth = 32\nheight = 32\n[camera]\nfov_y_degrees = 90.0\n[sky]\nprocedural = \"debug\"\nsize = 8\nfilter = \"nearest\"\n";
    let s = scene(text);
    let frame = s.render(RasterConfig::default()).unwrap();
    let (cube, _) = s.bake_cube(Vec3::ZERO, 32, RasterConfig::default(), |_| {}).unwrap();
    // The camera looks down -Z with +Y up; the -Z face's s runs along -x: the camera image is the face
    // mirrored left to right (docs/DESIGN.md §1: no implicit handedness flip).
    let mut mismatches = 0;
    for y in 0..32 {
        for x in 0..32 {
            if frame.color.pixel(x, y) != cube.texel(CubeFace::NegativeZ, 31 - x, y) {
                mismatches += 1;
            }
        }
    }
    // Nearest filtering: the two rasterize the same directions up to rounding at texel boundaries.
    assert!(mismatches <= 32 * 4, "{mismatches} of 1024 pixels differ");
}

/// A dynamic environment reflects the other objects; with env = "sky" the same sphere does not.
#[test]
fn dynamic_environment_reflects_the_other_objects() {
    let dynamic = Scene::load(&golden("envmap", "dynamic")).unwrap();
    // The same scene with every reflective object reflecting the sky instead.
    let mut with_sky = dynamic.clone();
    for ob in &mut with_sky.objects {
        ob.dynamic_env = None;
    }
    let fd = dynamic.render(RasterConfig::default()).unwrap();
    let fs = with_sky.render(RasterConfig::default()).unwrap();
    assert!(fd.pass_stats(skyrast::Pass::Environment).fragments_shaded > 0);
    assert_eq!(fs.pass_stats(skyrast::Pass::Environment), Default::default());
    // Count strongly red pixels on the sphere: the red cube's reflection appears only dynamically.
    let red = |f: &skyrast::Frame| {
        f.color.texels().iter().filter(|t| t[0] > 0.1 && t[0] > 2.0 * t[1] && t[0] > 2.0 * t[2]).count()
    };
    assert!(red(&fd) > red(&fs) + 10, "dynamic {} vs sky {}", red(&fd), red(&fs));
}

/// Shadows: the floor under the sphere is darker with shadows on than off, and nowhere brighter.
#[test]
fn point_light_shadows_darken_only() {
    let shadowed = Scene::load(&golden("shadows", "sphere_on_floor")).unwrap();
    let mut unshadowed = shadowed.clone();
    for light in &mut unshadowed.lights {
        light.shadow_map_size = 0;
    }
    let with = shadowed.render(RasterConfig::default()).unwrap();
    let without = unshadowed.render(RasterConfig::default()).unwrap();
    assert!(with.pass_stats(skyrast::Pass::Shadow).fragments_rasterized > 0);
    let mut darker = 0;
    for (a, b) in with.color.texels().into_iter().zip(without.color.texels()) {
        assert!(a[0] <= b[0] && a[1] <= b[1] && a[2] <= b[2], "a shadow can only remove light");
        if a != b {
            darker += 1;
        }
    }
    assert!(darker > 200, "{darker} shadowed pixels");
}

/// Lights never touch the sky: a scene's sky pixels are the same with and without lights.
#[test]
fn lights_do_not_touch_the_sky() {
    let base = "[output]\nwidth = 48\nheight = 32\n[sky]\nprocedural = \"daylight\"\nsize = 16\n[[object]]\nmesh = \"sphere\"\nposition = [0.0, 0.0, -3.0]\n";
    let dark = scene(&format!(
        "{base}[lighting]\nambient = 0.0\n[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 0.0]\nintensity = 0.01\n"
    ));
    let bright = scene(&format!("{base}[lighting]\nambient = 1.0\n[[light]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nintensity = 5.0\n"));
    let (a, b) = (dark.render(RasterConfig::default()).unwrap(), bright.render(RasterConfig::default()).unwrap());
    let mut sky_pixels = 0;
    let (ca, cb) = (a.color.texels(), b.color.texels());
    for i in 0..a.depth.texels().len() {
        if a.depth.texels()[i] == 1.0 {
            assert_eq!(ca[i], cb[i]);
            sky_pixels += 1;
        } else {
            assert_ne!(ca[i], cb[i], "the sphere is lit differently");
        }
    }
    assert!(sky_pixels > 0);
}

/// Textures: nearest without mips aliases in the distance, trilinear with a full chain does not:
/// the far half of the floor varies far less from pixel to pixel with mipmaps.
#[test]
fn mipmapped_textures_do_not_alias_in_the_distance() {
    let roughness = |case: &str| {
        let s = Scene::load(&golden("envmap", case)).unwrap();
        let f = s.render(RasterConfig::default()).unwrap();
        let (w, h) = (s.width, s.height);
        let mut total = 0.0;
        // Rows just below the horizon (the floor far away).
        for y in h / 2 + 2..h / 2 + 12 {
            for x in 1..w {
                let (a, b) = (f.color.pixel(x, y), f.color.pixel(x - 1, y));
                total += (a[0] - b[0]).abs() + (a[1] - b[1]).abs() + (a[2] - b[2]).abs();
            }
        }
        total
    };
    let (mip, nearest) = (roughness("textured_mipmapped"), roughness("textured_nearest"));
    assert!(mip * 3.0 < nearest, "mipmapped {mip} vs nearest {nearest}");
}

/// The mip rule: a 2x2 box filter per face, on linear values.
#[test]
fn mip_levels_are_box_filtered_per_face() {
    let base =
        CubeMap::try_from_fn(4, TextureFormat::Rgba32Float, |f, x, y| [f.index() as f32, x as f32, y as f32, 1.0])
            .unwrap();
    let tex = CubeTexture::new(base, 0);
    assert_eq!(tex.level_count(), 3);
    for face in CubeFace::ALL {
        assert_eq!(tex.level(1).texel(face, 1, 0), [face.index() as f32, 2.5, 0.5, 1.0]);
        assert_eq!(tex.level(2).texel(face, 0, 0), [face.index() as f32, 1.5, 1.5, 1.0]);
    }
}

/// The built-in default scene shows the lecture at a glance: a sky drawn last with less-equal, a
/// mirror reflecting the sky, a mirror with a dynamic environment that sees the other objects, and
/// a lit object under a shadowed point light; every one of those passes draws something.
#[test]
fn the_default_scene_shows_the_lecture() {
    use skyrast::{MaterialKind, Pass};
    let scene = Scene::default_scene().unwrap();
    let sky = scene.sky.as_ref().expect("a sky");
    assert_eq!(sky.pipeline, skyrast::pipeline::PipelineState::SKY);
    let reflective: Vec<_> = scene.objects.iter().filter(|o| o.material.kind == MaterialKind::Reflective).collect();
    assert!(reflective.iter().any(|o| o.dynamic_env.is_none()), "a mirror of the sky");
    assert!(reflective.iter().any(|o| o.dynamic_env.is_some()), "a dynamic mirror");
    assert!(scene.objects.iter().any(|o| o.material.kind == MaterialKind::Lit));
    assert!(scene.lights.iter().any(|l| l.shadow_map_size > 0), "a shadowed point light");
    let frame = scene.render(RasterConfig::default()).unwrap();
    for pass in [Pass::Shadow, Pass::Environment, Pass::Opaque, Pass::Sky] {
        assert!(frame.pass_stats(pass).fragments_shaded > 1000, "{pass:?} draws almost nothing");
    }
}

/// `emissive` is linear light added after shading, exactly, on every material kind; zero changes
/// nothing.
#[test]
fn emissive_light_is_added_after_shading() {
    use skyrast::{MaterialKind, MeshKind, ObjectBuilder};
    for kind in [MaterialKind::Unlit, MaterialKind::Lit, MaterialKind::Reflective] {
        let scene = |e: [f32; 3]| {
            Scene::builder(48, 32)
                .format(skyrast::TextureFormat::Rgba32Float)
                .camera(skyrast::Camera {
                    position: Vec3::new(0.0, 0.0, 3.0),
                    target: Vec3::ZERO,
                    ..Default::default()
                })
                .procedural_sky(skyrast::ProceduralSky::Debug, 8)
                .object(ObjectBuilder::new(MeshKind::Sphere).scale(2.0).material(kind).emissive(e))
                .build()
                .unwrap()
                .render(RasterConfig::default())
                .unwrap()
        };
        let (plain, zero, lit) = (scene([0.0; 3]), scene([0.0; 3]), scene([0.25, 0.5, 0.0]));
        assert_eq!(plain.color, zero.color);
        let drawn = plain.stats_of(skyrast::DrawItem::Object(0)).fragments_shaded;
        assert!(drawn > 100, "{drawn}");
        let mut glowing = 0;
        for (a, b) in plain.color.texels().into_iter().zip(lit.color.texels()) {
            if a != b {
                assert_eq!([a[0] + 0.25, a[1] + 0.5, a[2], a[3]], b, "{kind:?}");
                glowing += 1;
            }
        }
        assert_eq!(glowing as u64, plain.stats_of(skyrast::DrawItem::Object(0)).depth_passed, "{kind:?}");
    }
}
