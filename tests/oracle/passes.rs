//! The frame's passes: depth compare functions and cull modes on overlapping objects, transparent
//! objects back to front, and the sky's place among them.

use std::path::Path;

use skyrast::{Frame, MaterialKind, MeshKind, ObjectBuilder, Pass, RasterConfig, Scene};

fn golden(case: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/passes").join(format!("{case}.toml"))
}

fn render_file(case: &str) -> (Scene, Frame) {
    let s = Scene::load(&golden(case)).unwrap();
    let f = s.render(RasterConfig::default()).unwrap();
    (s, f)
}

/// Pixels where the blue sphere (not the red wall) shows.
fn sphere_pixels(f: &Frame) -> Vec<usize> {
    let t = f.color.texels();
    (0..t.len()).filter(|&i| t[i][2] > t[i][0]).collect()
}

/// What each compare function shows of a sphere poking through a wall drawn before it: never and
/// equal nothing; less the cap in front; greater the rim behind; not-equal and always both, exactly
/// the union of less and greater, which are disjoint.
#[test]
fn compare_functions_on_overlapping_objects() {
    let count = |f: &str| sphere_pixels(&render_file(&format!("compare_{f}")).1);
    let (never, equal) = (count("never"), count("equal"));
    let (less, less_equal) = (count("less"), count("less_equal"));
    let (greater, greater_equal) = (count("greater"), count("greater_equal"));
    let (not_equal, always) = (count("not_equal"), count("always"));
    assert!(never.is_empty() && equal.is_empty());
    assert!(!less.is_empty() && !greater.is_empty());
    assert_eq!(less, less_equal);
    assert_eq!(greater, greater_equal);
    assert_eq!(not_equal, always);
    assert!(less.iter().all(|p| !greater.contains(p)), "in front and behind are disjoint");
    let mut union = [less.clone(), greater.clone()].concat();
    union.sort_unstable();
    assert_eq!(union, always, "the whole sphere is the cap plus the rim");
}

/// Cull modes: back shows the outside, front the inside, none the outside (depth test resolves it).
#[test]
fn cull_modes_on_a_closed_mesh() {
    let (_, back) = render_file("cull_back");
    let (_, front) = render_file("cull_front");
    let (_, none) = render_file("cull_none");
    let cube = |f: &Frame| f.stats_of(skyrast::DrawItem::Object(1));
    assert_eq!(cube(&back).primitives_culled, 6);
    assert_eq!(cube(&front).primitives_culled, 6);
    assert_eq!(cube(&none).primitives_culled, 0);
    assert_ne!(back.color, front.color);
    // Every pixel the cube covers is covered in all three; none and back differ at most on the
    // silhouette, where a back face's depth can round below the front face's.
    let covered = |f: &Frame| f.depth.texels().iter().filter(|&&d| d < 1.0).count();
    assert_eq!(covered(&back), covered(&none));
    let differ = back.color.texels().into_iter().zip(none.color.texels()).filter(|(a, b)| a != b).count();
    assert!(differ * 50 < covered(&back), "{differ} pixels differ between cull none and back");
}

/// Transparent objects draw after the sky, back to front whatever their order in the file: every
/// permutation of the three panes gives the same bytes, and the draws come farthest first.
#[test]
fn transparent_objects_draw_back_to_front() {
    let scene = Scene::load(&golden("transparent")).unwrap();
    assert_eq!(scene.objects.len(), 4);
    let render = |order: &[usize]| {
        let mut s = scene.clone();
        s.objects = order.iter().map(|&i| scene.objects[i].clone()).collect();
        s.render(RasterConfig::default()).unwrap()
    };
    let reference = render(&[0, 1, 2, 3]);
    for order in [[2, 1, 0, 3], [1, 3, 0, 2], [3, 2, 1, 0]] {
        assert_eq!(render(&order).color, reference.color, "order {order:?}");
    }
    let passes: Vec<Pass> = reference.draws.iter().map(|d| d.id.pass).collect();
    assert_eq!(passes, [Pass::Opaque, Pass::Sky, Pass::Transparent, Pass::Transparent, Pass::Transparent]);
    // Farthest first: the panes are at z = -1 (object 3), 0 (object 2), 1 (object 1).
    let items: Vec<skyrast::DrawItem> = reference.draws[2..].iter().map(|d| d.id.item).collect();
    assert_eq!(items, [2, 1, 0].map(skyrast::DrawItem::Object));
    // Drawn front to back instead (by forcing it with depth order reversed), the result differs:
    // the order matters, so the sort is doing something.
    let mut reversed = scene.clone();
    for ob in &mut reversed.objects {
        ob.center.z = -ob.center.z;
    }
    assert_ne!(reversed.render(RasterConfig::default()).unwrap().color, reference.color);
}

/// Transparent objects test depth against opaque ones but never write it.
#[test]
fn transparent_objects_do_not_write_depth() {
    let (s, with) = render_file("transparent");
    let mut opaque_only = s.clone();
    opaque_only.objects.retain(|o| o.blend.is_none());
    let without = opaque_only.render(RasterConfig::default()).unwrap();
    assert_eq!(with.depth, without.depth);
    assert!(with.pass_stats(Pass::Transparent).depth_failed > 0, "the sphere hides part of a pane");
}

/// The lecture's claim with every pass present: sky first and sky last give identical bytes; drawn
/// last, the sky shades exactly the pixels no opaque object covers.
#[test]
fn sky_first_and_last_agree_with_transparent_objects_present() {
    let last = Scene::load(&golden("transparent")).unwrap();
    let mut first = last.clone();
    first.sky.as_mut().unwrap().order = skyrast::render::SkyOrder::First;
    let (fl, ff) = (last.render(RasterConfig::default()).unwrap(), first.render(RasterConfig::default()).unwrap());
    assert_eq!(fl.color, ff.color);
    let mut opaque_only = last.clone();
    opaque_only.objects.retain(|o| o.blend.is_none());
    opaque_only.sky = None;
    let uncovered =
        opaque_only.render(RasterConfig::default()).unwrap().depth.texels().iter().filter(|&&d| d == 1.0).count()
            as u64;
    assert_eq!(fl.pass_stats(Pass::Sky).fragments_shaded, uncovered);
    assert_eq!(ff.pass_stats(Pass::Sky).fragments_shaded, u64::from(last.width * last.height));
    assert!(uncovered < u64::from(last.width * last.height));
}

// ---------------------------------------------------------------------------------------------------
// The frame plan: one list of passes, views and typed draw ids for both renderers
// ---------------------------------------------------------------------------------------------------

fn scene_file(rel: &str) -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("golden").join(rel)).unwrap()
}

/// The plan of a shadowed scene with a dynamic environment: shadows first (six depth-only faces of
/// the opaque objects), then the environment's six faces without its own object, then the camera's
/// view in the lecture's order; the frame reports its statistics under exactly the plan's ids.
#[test]
fn the_plan_orders_shadows_environments_and_the_camera() {
    use skyrast::{DrawItem, ViewTarget};
    let mut scene = scene_file("envmap/dynamic.toml");
    let lit = scene_file("shadows/sphere_on_floor.toml");
    scene.lights = lit.lights.clone();
    let plan = scene.plan();
    assert_eq!(plan.shadows.len(), 1);
    assert_eq!(plan.environments.len(), 1);
    assert_eq!(plan.views.len(), 1);
    for (k, face) in plan.shadows[0].faces.iter().enumerate() {
        assert_eq!(face.target, ViewTarget::ShadowFace { light: 0, face: skyrast::CubeFace::ALL[k] });
        let items: Vec<DrawItem> = face.draws.iter().map(|d| d.id.item).collect();
        assert_eq!(items, (0..5).map(DrawItem::Object).collect::<Vec<_>>(), "every opaque object, no sky");
        for d in &face.draws {
            assert_eq!(d.id.pass, Pass::Shadow);
            assert!(d.pipeline.blend.is_none() && d.pipeline.depth.unwrap().depth_write_enabled);
            // Cube faces are mirrored views: the front face is flipped so culling keeps the same
            // surfaces.
            assert_ne!(d.pipeline.primitive.front_face, scene.objects[0].pipeline.primitive.front_face);
        }
    }
    for face in &plan.environments[0].faces {
        assert!(face.draws.iter().all(|d| d.id.pass == Pass::Environment));
        assert!(face.draws.iter().all(|d| d.id.item != DrawItem::Object(0)), "the sphere does not see itself");
        assert_eq!(face.draws.len(), 5, "four objects and the sky");
    }
    let camera: Vec<DrawItem> = plan.views[0].draws.iter().map(|d| d.id.item).collect();
    assert_eq!(camera, [0, 1, 2, 3, 4].map(DrawItem::Object).into_iter().chain([DrawItem::Sky]).collect::<Vec<_>>());
    let frame = scene.render(RasterConfig::default()).unwrap();
    let ids: Vec<skyrast::DrawId> = frame.draws.iter().map(|d| d.id).collect();
    assert_eq!(ids, plan.draw_ids().collect::<Vec<_>>());
    assert_eq!(ids.len(), 6 * 5 + 6 * 5 + 6);
}

/// Statistics are found by id: the sky's are the camera view's sky draw only (not the environment
/// faces' sky draws), and object 1's are object 1's only (not objects 10 to 19, as a name prefix
/// "object 1" would also match).
#[test]
fn statistics_are_found_by_id_not_by_name() {
    use skyrast::glam::Vec3;
    use skyrast::{DrawId, DrawItem, ViewTarget};
    let camera = skyrast::Camera { position: Vec3::new(0.0, 0.0, 6.0), ..skyrast::Camera::default() };
    let mut builder = Scene::builder(64, 48)
        .camera(camera)
        .procedural_sky(skyrast::ProceduralSky::Debug, 8)
        .object(ObjectBuilder::new(MeshKind::Sphere).material(MaterialKind::Reflective).dynamic_env(8));
    for k in 1..12 {
        builder =
            builder.object(ObjectBuilder::new(MeshKind::Cube).scale(0.3).position(Vec3::new(k as f32 - 6.0, 1.5, 0.0)));
    }
    let scene = builder.build().unwrap();
    let frame = scene.render(RasterConfig::default()).unwrap();
    let camera_sky = frame.stats(DrawId { pass: Pass::Sky, target: ViewTarget::Camera, item: DrawItem::Sky }).unwrap();
    assert_eq!(frame.stats_of(DrawItem::Sky), camera_sky);
    assert_eq!(frame.pass_stats(Pass::Sky), camera_sky, "environment faces' sky draws are in their own pass");
    let env_sky: u64 = frame
        .draws
        .iter()
        .filter(|d| d.id.item == DrawItem::Sky && d.id.target != ViewTarget::Camera)
        .map(|d| d.stats.fragments_shaded)
        .sum();
    assert!(env_sky > 0, "the environment faces draw the sky too, so a lookup by the name \"sky\" would add them");
    let first = DrawId { pass: Pass::Opaque, target: ViewTarget::Camera, item: DrawItem::Object(0) };
    assert_eq!(frame.stats_of(DrawItem::Object(0)), frame.stats(first).unwrap());
    assert_eq!(scene.objects[0].name, "object 1 (sphere)");
    assert_eq!(scene.objects[10].name, "object 11 (cube)");
    assert_eq!(first.label(&scene), "object 1 (sphere)");
    let in_env = DrawId {
        pass: Pass::Environment,
        target: ViewTarget::EnvironmentFace { object: 0, face: skyrast::CubeFace::NegativeZ },
        item: DrawItem::Sky,
    };
    assert_eq!(in_env.label(&scene), "sky (face nz) for object 1 (sphere)");
    assert!(frame.stats(in_env).is_some());
}

/// `render_into` reuses a frame's targets and gives the bytes and statistics of `render`, frame
/// after frame; a frame of another scene's size is refused.
#[test]
fn rendering_into_a_frame_again_gives_the_same_frame() {
    let scene = Scene::default_scene().unwrap();
    let config = RasterConfig::default();
    let first = scene.render(config).unwrap();
    let mut frame = first.clone();
    for _ in 0..2 {
        scene.render_into(&mut frame, config).unwrap();
        assert_eq!(frame.color, first.color);
        assert_eq!(frame.depth, first.depth);
        assert_eq!(frame.draws, first.draws);
    }
    // Another scene of the same size into the same frame: its own bytes, nothing left of the first
    // (the clears of colour and depth are what this needs).
    let mut other = scene.clone();
    other.sky = None;
    other.clear_color = [1.0, 0.0, 0.0, 1.0];
    other.render_into(&mut frame, config).unwrap();
    let own = other.render(config).unwrap();
    assert_eq!(frame.color, own.color);
    assert_eq!(frame.depth, own.depth);
    // A sky alone only tests depth, so its frame defers the clear; the frame returned holds it,
    // not the depth the objects left.
    scene.render_into(&mut frame, config).unwrap();
    let mut sky_only = scene.clone();
    sky_only.objects.clear();
    sky_only.render_into(&mut frame, config).unwrap();
    let own = sky_only.render(config).unwrap();
    assert_eq!(frame.depth, own.depth, "a deferred clear equals the values it stands for");
    assert!(frame.depth.texels().iter().all(|&d| d == 1.0), "reading writes the clear out");
    assert_eq!(frame.color, own.color);
    let small = Scene::builder(8, 8).build().unwrap();
    assert!(small.render_into(&mut frame, config).is_err());
    // The same budget as render's.
    let e = scene.render_into(&mut frame, config.with_max_memory(1024)).unwrap_err();
    assert!(matches!(e, skyrast::Error::OverBudget { .. }), "{e}");
}

/// Depth formats store and test the fragment's depth as their own code: two planes 0.002 apart at
/// a distance of 50 resolve in depth32float (the nearer one, drawn second with `less`, wins) and
/// tie in depth16unorm (the first one stays), and every stored value is a code of the format.
#[test]
fn depth_formats_quantize_what_they_test_and_store() {
    use skyrast::glam::Vec3;
    use skyrast::{DepthFormat, MaterialKind, MeshKind, ObjectBuilder};
    let frame = |format: DepthFormat| {
        let mut scene = Scene::builder(32, 24)
            .camera(skyrast::Camera { position: Vec3::new(0.0, 0.0, 50.0), target: Vec3::ZERO, ..Default::default() })
            .object(
                ObjectBuilder::new(MeshKind::Plane)
                    .rotation_degrees(Vec3::new(90.0, 0.0, 0.0))
                    .scale(100.0)
                    .color([1.0, 0.0, 0.0, 1.0])
                    .material(MaterialKind::Unlit),
            )
            .object(
                ObjectBuilder::new(MeshKind::Plane)
                    .position(Vec3::new(0.0, 0.0, 0.002))
                    .rotation_degrees(Vec3::new(90.0, 0.0, 0.0))
                    .scale(100.0)
                    .color([0.0, 0.0, 1.0, 1.0])
                    .material(MaterialKind::Unlit),
            )
            .build()
            .unwrap();
        scene.depth_format = format;
        scene.render(RasterConfig::default()).unwrap()
    };
    let blue = |f: &Frame| f.color.texels().iter().filter(|t| t[2] > 0.5).count();
    let (d32, d16) = (frame(DepthFormat::Depth32Float), frame(DepthFormat::Depth16Unorm));
    let n = d32.color.texels().len();
    assert_eq!(blue(&d32), n, "depth32float resolves the nearer plane everywhere");
    assert_eq!(blue(&d16), 0, "depth16unorm ties them: the first plane stays");
    for z in d16.depth.texels() {
        let k = (f64::from(*z) * 65535.0).round();
        assert_eq!(*z, (k / 65535.0) as f32, "{z} is not a 16-bit code");
    }
    let d24 = frame(DepthFormat::Depth24Plus);
    for z in d24.depth.texels() {
        let k = (f64::from(*z) * 16_777_215.0).round();
        assert_eq!(*z, (k / 16_777_215.0) as f32, "{z} is not a 24-bit code");
    }
}

/// Two reflective spheres with environments of their own under a turning, layered sky, and a cube.
fn two_mirrors(sky: bool) -> Scene {
    use skyrast::glam::Vec3;
    let camera = skyrast::Camera { position: Vec3::new(0.0, 0.5, 5.0), ..skyrast::Camera::default() };
    let mut b = Scene::builder(48, 32).camera(camera).clear_color([0.1, 0.2, 0.3, 1.0]);
    if sky {
        b = b
            .procedural_sky(skyrast::ProceduralSky::Debug, 8)
            .sky_rotation(Vec3::Y, 30.0, 0.0)
            .procedural_sky_layer(skyrast::ProceduralSky::Clouds, 8, skyrast::LayerBlend::Over)
            .layer_rotation(Vec3::X, 10.0, 0.0);
    }
    b.object(
        ObjectBuilder::new(MeshKind::Sphere)
            .material(MaterialKind::Reflective)
            .dynamic_env(8)
            .position(Vec3::new(-1.2, 0.0, 0.0)),
    )
    .object(
        ObjectBuilder::new(MeshKind::Sphere)
            .material(MaterialKind::Reflective)
            .dynamic_env(8)
            .position(Vec3::new(1.2, 0.0, 0.0)),
    )
    .object(ObjectBuilder::new(MeshKind::Cube).scale(0.4).position(Vec3::new(0.0, 1.4, -1.0)))
    .build()
    .unwrap()
}

/// The plan says once what every executor used to work out from the scene: each view's attachments
/// (the camera's in the scene's formats and clears, environments in rgba16float with their depth
/// discarded, shadow faces depth only) and each draw's inputs (a reflective object's own environment
/// in the camera's view and the sky's in the environments, no recursion; the sky's rotations as the
/// world-to-sky matrices the shaders apply).
#[test]
fn the_plan_resolves_attachments_and_draw_inputs() {
    use skyrast::plan::{DrawInputs, Environment, LoadOp, Operations, StoreOp};
    use skyrast::{DepthFormat, DrawItem, TextureFormat};
    let mut scene = two_mirrors(true);
    scene.lights = scene_file("shadows/sphere_on_floor.toml").lights;
    let plan = scene.plan();
    let sky = scene.sky.as_ref().unwrap();
    let camera = plan.views[0].attachments;
    let color = camera.color.unwrap();
    assert_eq!(
        (color.format, color.ops),
        (scene.format, Operations { load: LoadOp::Clear(scene.clear_color), store: StoreOp::Store })
    );
    assert_eq!(camera.depth.format, scene.depth_format);
    assert_eq!(camera.depth.ops, Operations { load: LoadOp::Clear(scene.depth_clear), store: StoreOp::Store });
    assert_eq!(plan.environments.len(), 2);
    for env in &plan.environments {
        for face in &env.faces {
            let a = face.attachments;
            assert_eq!(a.color.unwrap().format, TextureFormat::Rgba16Float);
            assert_eq!(a.color.unwrap().ops.load, LoadOp::Clear(scene.clear_color));
            assert_eq!(a.depth.ops.store, StoreOp::Discard);
            for d in &face.draws {
                if let DrawItem::Object(i) = d.id.item {
                    // The other mirror too: environments see the sky, not each other's.
                    let want = Environment::Sky { rotation: scene.sky_inverse_rotation(), sampler: sky.sampler };
                    assert_eq!(d.inputs, DrawInputs::Object { env: want }, "object {i}");
                }
            }
        }
    }
    assert!(scene.sky_inverse_rotation().is_some());
    let rotations = vec![sky.rotation.inverse_at(scene.time), sky.layers[0].rotation.inverse_at(scene.time)];
    assert!(rotations.iter().all(Option::is_some) && rotations[0] != rotations[1]);
    for d in &plan.views[0].draws {
        let want = match d.id.item {
            DrawItem::Sky => DrawInputs::Sky { rotations: rotations.clone() },
            DrawItem::Object(i) if i < 2 => {
                let sampler = scene.objects[i].dynamic_env.unwrap().sampler;
                DrawInputs::Object { env: Environment::Dynamic { object: i, sampler } }
            }
            DrawItem::Object(_) => {
                DrawInputs::Object { env: Environment::Sky { rotation: rotations[0], sampler: sky.sampler } }
            }
        };
        assert_eq!(d.inputs, want);
    }
    assert_eq!(plan.shadows.len(), 1);
    for face in &plan.shadows[0].faces {
        assert_eq!(face.attachments.color, None, "shadow faces are depth only");
        assert_eq!(face.attachments.depth.format, DepthFormat::Depth32Float);
        assert_eq!(face.attachments.depth.ops, Operations { load: LoadOp::Clear(1.0), store: StoreOp::Store });
        assert!(face.draws.iter().all(|d| d.inputs == DrawInputs::Object { env: Environment::None }));
    }
    // Without a sky nothing is reflected but the objects' own environments.
    let bare = two_mirrors(false).plan();
    for d in bare.environments.iter().flat_map(|e| &e.faces).flat_map(|f| &f.draws) {
        assert_eq!(d.inputs, DrawInputs::Object { env: Environment::None });
    }
}

/// The CPU executor and the verdict read the plan, not the scene: a plan whose camera view clears to
/// another colour, loads instead of clearing, or reflects nothing where the scene has an
/// environment, gives that frame, and the verdict of that plan accepts it and rejects the scene's.
#[test]
fn executors_follow_the_plan_they_are_given() {
    use skyrast::plan::{DrawInputs, Environment, LoadOp};
    use skyrast::verdict::{judge_target, plan_intervals, Precision};
    let scene = two_mirrors(false);
    let config = RasterConfig::default();
    let original = scene.render(config).unwrap();
    let background = original.color.texels()[0];
    assert_ne!(background, [1.0, 0.0, 0.0, 1.0], "the scene clears to another colour");
    assert_ne!(background, [0.0; 4]);

    let mut red = scene.plan();
    let c = red.views[0].attachments.color.as_mut().unwrap();
    c.ops.load = LoadOp::Clear([1.0, 0.0, 0.0, 1.0]);
    assert_eq!(scene.render_plan(&red, config).unwrap().color.texels()[0], [1.0, 0.0, 0.0, 1.0]);

    let mut load = scene.plan();
    load.views[0].attachments.color.as_mut().unwrap().ops.load = LoadOp::Load;
    assert_eq!(scene.render_plan(&load, config).unwrap().color.texels()[0], [0.0; 4], "a new texture holds zeros");

    let mut blind = scene.plan();
    for d in &mut blind.views[0].draws {
        if let DrawInputs::Object { env } = &mut d.inputs {
            *env = Environment::None;
        }
    }
    let dark = scene.render_plan(&blind, config).unwrap();
    let changed =
        (0..dark.color.texels().len()).filter(|&i| dark.color.texels()[i] != original.color.texels()[i]).count();
    assert!(changed > 20, "the spheres reflect nothing: {changed} pixels changed");

    let p = Precision::VULKAN_CORE;
    let path = Path::new("<plan>");
    for (plan, frame) in [(&red, scene.render_plan(&red, config).unwrap()), (&blind, dark)] {
        let iv = plan_intervals(&scene, plan, &p).unwrap();
        assert!(judge_target(&iv, &frame.color, path).unwrap().passed(), "the plan's frame is inside its intervals");
        assert!(!judge_target(&iv, &original.color, path).unwrap().passed(), "the scene's frame is not");
    }
}
