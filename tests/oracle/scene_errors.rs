//! Every scene key added for environment mapping, lights, textures, meshes and baking rejects bad
//! values with an input error (exit code 2 in the CLI) whose message names the file and the key.

use skyrast::Scene;

fn err(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let e = Scene::from_toml(text, &path, dir.path()).expect_err("the scene must be rejected");
    assert!(e.is_input_error(), "{e} should be an input error");
    let msg = e.to_string();
    assert!(msg.contains("bad.toml") || msg.contains(&dir.path().display().to_string()), "{msg} names no file");
    msg
}

fn assert_mentions(text: &str, words: &[&str]) {
    let msg = err(text);
    for w in words {
        assert!(msg.contains(w), "`{msg}` does not mention `{w}`");
    }
}

const SKY: &str = "[sky]\nprocedural = \"debug\"\nsize = 4\n";

#[test]
fn lights() {
    assert_mentions("[[light]]\ntype = \"point\"\n", &["[[light]] #1", "position"]);
    assert_mentions("[[light]]\ntype = \"directional\"\nposition = [0.0, 1.0, 0.0]\n", &["direction"]);
    assert_mentions("[[light]]\ntype = \"directional\"\ndirection = [0.0, 0.0, 0.0]\n", &["direction", "zero"]);
    assert_mentions(
        "[[light]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n",
        &["point lights"],
    );
    assert_mentions(
        "[[light]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\nshadows = true\nshadow_map_size = 0\n",
        &["shadow_map_size"],
    );
    assert_mentions("[[light]]\ntype = \"spot\"\nposition = [0.0, 1.0, 0.0]\n", &["spot", "line 2"]);
    assert_mentions("[[light]]\ntype = \"point\"\nposition = [0.0, 1.0, 0.0]\ncone = 30.0\n", &["cone", "line 4"]);
    assert_mentions("[lighting]\nambient = [0.1, nan, 0.1]\n", &["[lighting] ambient"]);
}

#[test]
fn materials() {
    assert_mentions("[[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\n", &["[[object]] #1", "[sky]"]);
    assert_mentions(
        &format!("{SKY}[[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\nfresnel = 1.5\n"),
        &["fresnel"],
    );
    assert_mentions(&format!("{SKY}[[object]]\nmesh = \"sphere\"\nmaterial = \"shiny\"\n"), &["shiny", "line 6"]);
    assert_mentions(
        &format!("{SKY}[[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\nenv = \"dynamic\"\nenv_size = 0\n"),
        &["env_size"],
    );
    assert_mentions("[[object]]\nmesh = \"plane\"\ntexture = \"missing.png\"\n", &["missing.png"]);
    assert_mentions(
        "[[object]]\nmesh = \"plane\"\ntexture = \"t.png\"\ntexture_format = \"depth32float\"\n",
        &["texture_format"],
    );
    assert_mentions("[[object]]\nmesh = \"plane\"\naddress_mode = \"wrap\"\n", &["wrap", "line 3"]);
    assert_mentions("[[object]]\nmesh = \"plane\"\nuv_scale = [1.0, inf]\n", &["uv_scale"]);
    assert_mentions("[[object]]\nmesh = \"plane\"\nblend = \"additive\"\n", &["additive"]);
}

#[test]
fn meshes() {
    assert_mentions("[[object]]\ncolor = [1.0, 0.0, 0.0, 1.0]\n", &["[[object]] #1", "mesh", "obj"]);
    assert_mentions("[[object]]\nmesh = \"cube\"\nobj = \"x.obj\"\n", &["exactly one"]);
    assert_mentions("[[object]]\nobj = \"nowhere.obj\"\n", &["nowhere.obj"]);
    // An OBJ with a bad line: the error names the OBJ file and its line.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("broken.obj"), "v 0 0 0\nv 1 0 0\nv zero 1 0\nf 1 2 3\n").unwrap();
    let e = Scene::from_toml("[[object]]\nobj = \"broken.obj\"\n", &dir.path().join("s.toml"), dir.path()).unwrap_err();
    assert!(e.is_input_error());
    assert!(e.to_string().contains("broken.obj") && e.to_string().contains("line 3"), "{e}");
}

#[test]
fn sky_sources() {
    assert_mentions("[sky]\nprocedural = \"debug\"\nmip_levels = 2\nmipmap_filter = \"cubic\"\n", &["cubic"]);
    assert_mentions("[sky]\nimage = \"pano.png\"\nlayout = \"equirect\"\nsize = 0\n", &["size"]);
    assert_mentions("[sky]\nimage = \"pano.png\"\nlayout = \"equirect\"\n", &["pano.png"]);
    assert_mentions("[sky]\nimage = \"pano.png\"\nlayout = \"cylinder\"\n", &["cylinder"]);
    assert_mentions("[sky]\nfaces_dir = \"f\"\nsize = 16\n", &["size"]);
    // A panorama that is not 2:1 names the file and its size.
    let dir = tempfile::tempdir().unwrap();
    image::RgbaImage::new(30, 20).save(dir.path().join("pano.png")).unwrap();
    let e = Scene::from_toml(
        "[sky]\nimage = \"pano.png\"\nlayout = \"equirect\"\n",
        &dir.path().join("s.toml"),
        dir.path(),
    )
    .unwrap_err();
    assert!(e.is_input_error());
    assert!(e.to_string().contains("pano.png") && e.to_string().contains("30x20"), "{e}");
}

#[test]
fn bake_table() {
    assert_mentions("[bake]\nsize = 16\n", &["at"]);
    assert_mentions("[bake]\nat = [0.0, 0.0, 0.0]\nsize = 0\n", &["[bake] size"]);
    assert_mentions("[bake]\nat = [0.0, nan, 0.0]\n", &["[bake] at"]);
    assert_mentions("[bake]\nat = [0.0, 0.0, 0.0]\nlayout = \"diagonal\"\n", &["diagonal"]);
    // One limit for a baked face, in scenes and on the command line (`bake-cube --size`).
    let max = skyrast::cube::MAX_FACE_SIZE;
    assert_mentions(&format!("[bake]\nat = [0.0, 0.0, 0.0]\nsize = {}\n", max + 1), &[&format!("1..={max}")]);
    let ok = format!("[bake]\nat = [0.0, 0.0, 0.0]\nsize = {max}\n");
    assert_eq!(Scene::from_toml(&ok, Path::new("b.toml"), Path::new(".")).unwrap().bake.unwrap().size, max);
}

#[test]
fn check_tolerances() {
    assert_mentions("[check]\nmax_diff = 256\n", &["[check] max_diff = 256"]);
    assert_mentions("[check]\nmax_share = 1.5\n", &["[check] max_share = 1.5"]);
    assert_mentions("[check]\nmax_share = -0.1\n", &["[check] max_share"]);
    assert_mentions("[check]\nmax_share = nan\n", &["[check] max_share"]);
    assert_mentions("[check]\nposition_deviation = 17\n", &["[check] position_deviation"]);
    assert_mentions("[check]\nmax_diff = -1\n", &["max_diff", "line 2"]);
    assert_mentions("[check]\ntolerance = 1\n", &["tolerance", "line 2"]);
    // Declared values are kept; the rest default to one level, one pixel and 0.1%.
    let dir = tempfile::tempdir().unwrap();
    let s =
        Scene::from_toml("[check]\nmax_diff = 4\nwhy = \"because\"\n", &dir.path().join("a.toml"), dir.path()).unwrap();
    let t = s.check.tolerance;
    assert_eq!((t.max_diff, t.max_share, t.position_deviation), (4, 0.001, 1));
    assert_eq!(s.check.why.as_deref(), Some("because"));
    let s = Scene::from_toml("", &dir.path().join("b.toml"), dir.path()).unwrap();
    assert_eq!(s.check, skyrast::scene::CheckSpec::DEFAULT);
}

#[test]
fn custom_blending() {
    let ob = "[[object]]\nmesh = \"plane\"\n";
    assert_mentions(&format!("{ob}blend_constant = [1.0, 1.0, 1.0, 1.0]\n"), &["blend_constant", "custom"]);
    assert_mentions(&format!("{ob}blend = \"alpha\"\nblend_color = {{ src_factor = \"one\" }}\n"), &["blend_color"]);
    assert_mentions(
        &format!("{ob}blend = \"custom\"\nblend_alpha = {{ operation = \"max\" }}\n"),
        &["blend_alpha", "min and max", "one"],
    );
    assert_mentions(&format!("{ob}blend = \"custom\"\nblend_color = {{ src_factor = \"two\" }}\n"), &["two", "line 4"]);
    assert_mentions(&format!("{ob}blend = \"custom\"\nblend_color = {{ factor = \"one\" }}\n"), &["factor", "line 4"]);
    assert_mentions(&format!("{ob}blend = \"custom\"\nblend_constant = [1.0, nan, 0.0, 1.0]\n"), &["blend_constant"]);
    assert_mentions(&format!("{ob}blend = \"mix\"\n"), &["mix", "line 3"]);
    // A valid one keeps the names as wgpu's.
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{ob}blend = \"custom\"\nblend_color = {{ src_factor = \"one-minus-dst\", dst_factor = \"constant\", operation = \"reverse-subtract\" }}\nblend_constant = [0.1, 0.2, 0.3, 0.4]\n"
    );
    let s = Scene::from_toml(&text, &dir.path().join("a.toml"), dir.path()).unwrap();
    let p = s.objects[0].pipeline;
    let b = p.blend.unwrap();
    assert_eq!(
        format!("{:?}", b.color),
        "BlendComponent { src_factor: OneMinusDst, dst_factor: Constant, operation: ReverseSubtract }"
    );
    assert_eq!(b.alpha, skyrast::pipeline::BlendComponent::REPLACE);
    assert_eq!(p.blend_constant, [0.1, 0.2, 0.3, 0.4]);
    assert!(p.depth.is_some_and(|d| !d.depth_write_enabled), "custom blending is transparent: no depth writes");
}

/// One layout concept for scenes and the command line: `[bake] layout` takes every layout
/// `bake-cube --layout` does, while `[sky] layout` names how an `image` holds its faces, so
/// `faces` there is an error that says what to use instead.
#[test]
fn layouts_are_one_concept_in_scenes() {
    for name in ["faces", "hstrip", "vstrip", "hcross", "vcross", "equirect"] {
        let text = format!("[bake]\nat = [0.0, 0.0, 0.0]\nlayout = \"{name}\"\n");
        let scene =
            skyrast::Scene::from_toml(&text, std::path::Path::new("b.toml"), std::path::Path::new(".")).unwrap();
        assert_eq!(scene.bake.unwrap().layout.name(), name);
    }
    let text = "[sky]\nimage = \"x.png\"\nlayout = \"faces\"\n";
    let err = skyrast::Scene::from_toml(text, std::path::Path::new("s.toml"), std::path::Path::new(".")).unwrap_err();
    assert!(err.to_string().contains("use `faces` or `faces_dir`"), "{err}");
}

// ---------------------------------------------------------------------------------------------------
// Scenes built in code: the same schema, defaults and checks as scene files
// ---------------------------------------------------------------------------------------------------

use skyrast::glam::Vec3;
use std::path::Path;

use skyrast::{BlendMode, Camera, Light, MaterialKind, MeshKind, ObjectBuilder, ProceduralSky, RasterConfig};

/// A scene built in code is the scene of the TOML that says the same: same bytes, same draws.
#[test]
fn a_built_scene_is_the_scene_of_the_same_toml() {
    let built = Scene::builder(96, 64)
        .camera(Camera { position: Vec3::new(0.0, 1.0, 4.0), target: Vec3::ZERO, ..Camera::default() })
        .procedural_sky(ProceduralSky::Daylight, 16)
        .ambient([0.2, 0.2, 0.25])
        .light(Light::point(Vec3::new(1.0, 3.0, 1.0), 8.0).with_shadows(32))
        .object(ObjectBuilder::new(MeshKind::Sphere).material(MaterialKind::Reflective).dynamic_env(16))
        .object(ObjectBuilder::new(MeshKind::Cube).position(Vec3::new(1.5, 0.0, 0.0)).color([0.9, 0.2, 0.2, 1.0]))
        .object(ObjectBuilder::new(MeshKind::Plane).position(Vec3::new(0.0, -0.6, 0.0)).scale(8.0))
        .object(
            ObjectBuilder::new(MeshKind::Cube)
                .position(Vec3::new(-1.0, 0.0, 1.0))
                .color([0.2, 0.4, 0.9, 0.5])
                .blend(BlendMode::Alpha),
        )
        .build()
        .unwrap();
    let text = "[output]\nwidth = 96\nheight = 64\n\
                [camera]\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n\
                [sky]\nprocedural = \"daylight\"\nsize = 16\n\
                [lighting]\nambient = [0.2, 0.2, 0.25]\n\
                [[light]]\ntype = \"point\"\nposition = [1.0, 3.0, 1.0]\nintensity = 8.0\nshadows = true\nshadow_map_size = 32\n\
                [[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\nenv = \"dynamic\"\nenv_size = 16\n\
                [[object]]\nmesh = \"cube\"\nposition = [1.5, 0.0, 0.0]\ncolor = [0.9, 0.2, 0.2, 1.0]\n\
                [[object]]\nmesh = \"plane\"\nposition = [0.0, -0.6, 0.0]\nscale = 8.0\n\
                [[object]]\nmesh = \"cube\"\nposition = [-1.0, 0.0, 1.0]\ncolor = [0.2, 0.4, 0.9, 0.5]\nblend = \"alpha\"\n";
    let file = Scene::from_toml(text, Path::new("same.toml"), Path::new(".")).unwrap();
    assert_eq!(built.plan(), file.plan(), "the same passes, views, draws and pipeline states");
    let (a, b) = (built.render(RasterConfig::default()).unwrap(), file.render(RasterConfig::default()).unwrap());
    assert_eq!(a.color, b.color);
    assert_eq!(a.draws, b.draws);
    assert_eq!(built.objects[3].blend, Some(BlendMode::Alpha));
}

/// A sky from a cube map made in code draws what the same procedural sky draws.
#[test]
fn a_built_sky_from_a_cube_map_matches_the_procedural_one() {
    let format = skyrast::TextureFormat::Rgba8UnormSrgb;
    let cube = ProceduralSky::Debug.build(8, format).unwrap();
    let a = Scene::builder(32, 32).sky_cube(cube).build().unwrap();
    let b = Scene::builder(32, 32).procedural_sky(ProceduralSky::Debug, 8).build().unwrap();
    assert_eq!(a.render(RasterConfig::default()).unwrap().color, b.render(RasterConfig::default()).unwrap().color);
}

/// Built scenes get the checks scene files get, with the same messages.
#[test]
fn built_scenes_are_checked_like_scene_files() {
    let err = |b: skyrast::SceneBuilder| b.build().unwrap_err().to_string();
    let e = err(Scene::builder(0, 10));
    assert!(e.contains("[output] width = 0 must be within"), "{e}");
    let e = err(Scene::builder(8, 8).object(ObjectBuilder::new(MeshKind::Sphere).fresnel(2.0)));
    assert!(e.contains("[[object]] #1 fresnel = 2 must be within [0, 1]"), "{e}");
    let e = err(Scene::builder(8, 8).light(Light::directional(Vec3::NEG_Y, 1.0).with_shadows(64)));
    assert!(e.contains("only point lights cast shadows"), "{e}");
    let e = err(Scene::builder(8, 8).object(ObjectBuilder::new(MeshKind::Sphere).material(MaterialKind::Reflective)));
    assert!(e.contains("needs a [sky]"), "{e}");
    let e =
        err(Scene::builder(8, 8).object(ObjectBuilder::new(MeshKind::Cube).position(Vec3::new(f32::NAN, 0.0, 0.0))));
    assert!(e.contains("position must be finite"), "{e}");
    assert!(e.starts_with("<scene built in code>"), "errors name the scene as built in code: {e}");
}

/// Meshes and textures made in code take the place of `mesh`/`obj` and `texture` files.
#[test]
fn built_objects_take_meshes_and_textures_from_code() {
    let scene = |ob: ObjectBuilder| {
        let camera = Camera { position: Vec3::new(0.0, 2.0, 0.01), target: Vec3::ZERO, ..Camera::default() };
        let s = Scene::builder(16, 16).camera(camera).object(ob.material(MaterialKind::Unlit)).build().unwrap();
        s.render(RasterConfig::default()).unwrap()
    };
    let from_kind = scene(ObjectBuilder::new(MeshKind::Plane).scale(4.0));
    let from_code = scene(ObjectBuilder::mesh(skyrast::Mesh::builtin(MeshKind::Plane), "plane").scale(4.0));
    assert_eq!(from_kind.color, from_code.color);
    assert_eq!(from_kind.draws, from_code.draws);
    let red =
        skyrast::Texture2D::try_from_fn(1, 1, skyrast::TextureFormat::Rgba8Unorm, |_, _| [1.0, 0.0, 0.0, 1.0]).unwrap();
    let sampler = skyrast::Sampler::new(skyrast::FilterMode::Nearest, skyrast::MipmapFilterMode::Nearest);
    let textured = scene(ObjectBuilder::new(MeshKind::Plane).scale(4.0).color([1.0; 4]).texture(red, sampler));
    assert_eq!(textured.color.pixel(8, 8), [1.0, 0.0, 0.0, 1.0], "the plane shows its code texture");
}

/// A [[object]] or [sky] that sets no state runs with the lecture's presets exactly.
#[test]
fn unset_state_is_the_lectures_presets() {
    let s =
        Scene::builder(8, 8).procedural_sky(ProceduralSky::Debug, 4).object(ObjectBuilder::new(MeshKind::Cube)).build();
    let s = s.unwrap();
    assert_eq!(s.objects[0].pipeline, skyrast::pipeline::PipelineState::OPAQUE);
    assert_eq!(s.sky.as_ref().unwrap().pipeline, skyrast::pipeline::PipelineState::SKY);
}

/// Parse errors carry their line as a field, for tools, as well as in the message.
#[test]
fn parse_errors_carry_their_line() {
    let e = Scene::from_toml("[output]\nwidth = 8\nwidht = 9\n", Path::new("l.toml"), Path::new(".")).unwrap_err();
    assert!(matches!(e, skyrast::Error::Scene { line: Some(3), .. }), "{e:?}");
    assert!(e.to_string().contains("widht"), "{e}");
    // Semantic errors have no parser line; the message names the table and key.
    let e = Scene::from_toml("[output]\nwidth = 0\n", Path::new("l.toml"), Path::new(".")).unwrap_err();
    assert!(matches!(e, skyrast::Error::Scene { line: None, .. }), "{e:?}");
}

/// Scene errors carry the table and key as a field, for tools: from the parser (unknown keys, wrong
/// types, array tables counted) and from the checks, in files and in scenes built in code.
#[test]
fn errors_carry_their_table_and_key() {
    let key = |text: &str| match Scene::from_toml(text, Path::new("k.toml"), Path::new(".")).unwrap_err() {
        skyrast::Error::Scene { key, .. } => key,
        other => panic!("{other:?}"),
    };
    assert_eq!(key("[output]\nwidth = \"wide\"\n").as_deref(), Some("[output] width"));
    assert_eq!(key("[output]\nwidth = 0\n").as_deref(), Some("[output] width"));
    let two = "[[object]]\nmesh = \"cube\"\n[[object]]\nmesh = \"cube\"\n";
    assert_eq!(key(&format!("{two}colour = [1, 0, 0, 1]\n")).as_deref(), Some("[[object]] #2 colour"));
    assert_eq!(key(&format!("{two}uv_scale = [1e9, 1]\n")).as_deref(), Some("[[object]] #2 uv_scale"));
    assert_eq!(key(&format!("{two}[[light]]\ntype = \"point\"\n")).as_deref(), Some("[[light]] #1 type"));
    assert_eq!(key("[sky]\nprocedural = \"debug\"\nsize = 0\n").as_deref(), Some("[sky] size"));
    let e = Scene::builder(8, 8)
        .object(ObjectBuilder::new(MeshKind::Cube).position(skyrast::glam::Vec3::new(2e6, 0.0, 0.0)))
        .build()
        .unwrap_err();
    assert!(matches!(&e, skyrast::Error::Scene { key: Some(k), .. } if k == "[[object]] #1 position"), "{e:?}");
}

/// Syntax, unknown keys and tables, wrong types and values of the output and camera tables: each
/// message names the key and, from the parser, the line.
#[test]
fn output_camera_and_syntax() {
    assert_mentions("[output]\nwidth = 32\nheight = = 3\n", &["line 3"]);
    assert_mentions(
        "[output]\nwidth = 32\nheight = 24\n\n[[object]]\nmesh = \"cube\"\ncolour = [1.0, 0.0, 0.0, 1.0]\n",
        &["colour", "line 7"],
    );
    assert_mentions("[output]\nwidth = 32\nheight = 24\n\n[lights]\nsun = 1\n", &["lights", "line 5"]);
    assert_mentions("[camera]\nfov = 60.0\n", &["fov", "line 2"]);
    assert_mentions("[output]\nwidth = \"big\"\n", &["line 2", "big"]);
    assert_mentions("[sky]\nprocedural = \"sunset\"\n", &["sunset", "line 2"]);
    assert_mentions("[output]\nwidth = 0\nheight = 24\n", &["[output]", "width = 0"]);
    assert_mentions("[camera]\nfov_y_degrees = 200.0\n", &["[camera]", "fov_y_degrees", "200"]);
    assert_mentions("[camera]\nnear = 0.0\n", &["[camera]", "near"]);
    assert_mentions("[camera]\nnear = 10.0\nfar = 5.0\n", &["far", "near"]);
    assert_mentions("[camera]\nposition = [1.0, 2.0, 3.0]\ntarget = [1.0, 2.0, 3.0]\n", &["[camera]", "target"]);
    assert_mentions("[[object]]\nmesh = \"cube\"\nposition = [nan, 0.0, 0.0]\n", &["[[object]] #1 position", "finite"]);
}
