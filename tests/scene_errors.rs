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
    assert_eq!(s.check, skyrast::CheckSpec::DEFAULT);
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
    assert_eq!(b.alpha, skyrast::BlendComponent::REPLACE);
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
