//! Integration tests of the `skyrast` command line: exit codes, error messages that name the file and
//! the problem, and output files that are written whole or not at all.
//!
//! Every failing run is checked the same way ([`Run::assert_fails`]): the exit code, no panic, stderr
//! naming what is wrong, no output file and no stray `.skyrast-*.tmp` left in the output folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use image::{DynamicImage, GenericImageView, RgbImage, RgbaImage};

use super::harness::{skyrast, skyrast_in, stray_temp_files};

/// A scratch folder holding scenes, face images and the output.
struct Fixture {
    dir: tempfile::TempDir,
}

/// The result of one `skyrast` run and the folder it wrote into.
struct Run {
    output: Output,
    out_dir: PathBuf,
    out_file: PathBuf,
}

impl Fixture {
    fn new() -> Self {
        Self { dir: tempfile::tempdir().expect("tempdir") }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The default output file, `out.png` in the fixture folder.
    fn out(&self) -> PathBuf {
        self.path("out.png")
    }

    /// Writes `text` to `name` (creating parent folders) and returns its path.
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Writes a scene file; `sky` is the body of a `[sky]` table (empty for none). The frame is tiny.
    fn scene(&self, name: &str, sky: &str) -> PathBuf {
        let sky = if sky.is_empty() { String::new() } else { format!("[sky]\n{sky}\n") };
        self.write(name, &format!("[output]\nwidth = 32\nheight = 24\n\n[camera]\ntarget = [1.0, 0.3, -1.0]\n\n{sky}"))
    }

    /// Writes a `w`x`h` RGBA8 PNG with a gradient, and returns its path.
    fn rgba_png(&self, name: &str, w: u32, h: u32) -> PathBuf {
        let p = self.path(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        RgbaImage::from_fn(w, h, |x, y| image::Rgba([(x * 30) as u8, (y * 30) as u8, 128, 255])).save(&p).unwrap();
        p
    }

    /// Writes a `w`x`h` RGB8 PNG (no alpha channel).
    fn rgb_png(&self, name: &str, w: u32, h: u32) -> PathBuf {
        let p = self.path(name);
        RgbImage::from_fn(w, h, |x, y| image::Rgb([(x * 30) as u8, (y * 30) as u8, 64])).save(&p).unwrap();
        p
    }

    /// Writes six `n`x`n` RGBA8 faces `px.png` .. `nz.png` into `dir` ("" for the fixture folder).
    fn faces(&self, dir: &str, n: u32) -> Vec<PathBuf> {
        FACES.iter().map(|f| self.rgba_png(&join(dir, &format!("{f}.png")), n, n)).collect()
    }

    /// Runs `skyrast` with `args` in the fixture folder; `out` is the output file the run may write.
    fn run_to(&self, out: &Path, args: &[&str]) -> Run {
        let output = skyrast_in(self.dir.path(), args);
        Run { output, out_dir: out.parent().unwrap().to_path_buf(), out_file: out.to_path_buf() }
    }

    /// Runs `skyrast render [scene] -o out.png [extra...]`.
    fn render(&self, scene: Option<&Path>, extra: &[&str]) -> Run {
        let out = self.out();
        let mut args: Vec<&str> = vec!["render"];
        if let Some(s) = scene {
            args.push(s.to_str().unwrap());
        }
        args.extend(["-o", out.to_str().unwrap()]);
        args.extend(extra);
        self.run_to(&out, &args)
    }
}

const FACES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];

fn join(dir: &str, name: &str) -> String {
    if dir.is_empty() {
        name.to_string()
    } else {
        format!("{dir}/{name}")
    }
}

/// The TOML list `["a", "b", ...]` of `paths`.
fn toml_list(paths: &[&str]) -> String {
    let items: Vec<String> = paths.iter().map(|p| format!("{p:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn faces_list() -> Vec<String> {
    FACES.iter().map(|f| format!("{f}.png")).collect()
}

fn faces_toml(names: &[String]) -> String {
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    format!("faces = {}", toml_list(&refs))
}

fn shown(p: &Path) -> String {
    p.display().to_string()
}

impl Run {
    fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    fn code(&self) -> Option<i32> {
        self.output.status.code()
    }

    fn assert_no_panic(&self) {
        let err = self.stderr();
        assert!(!err.contains("panicked"), "skyrast panicked:\n{err}");
    }

    fn assert_no_temp_files(&self) {
        let stray = stray_temp_files(&self.out_dir);
        assert!(stray.is_empty(), "stray temp files {stray:?} in {}", self.out_dir.display());
    }

    /// Asserts success and returns the decoded output.
    fn assert_ok(&self) -> DynamicImage {
        self.assert_no_panic();
        assert_eq!(self.code(), Some(0), "expected success; stderr:\n{}", self.stderr());
        self.assert_no_temp_files();
        image::open(&self.out_file)
            .unwrap_or_else(|e| panic!("output {} does not decode: {e}", self.out_file.display()))
    }

    /// Asserts exit `code`, that stderr contains every one of `needles`, that no output file exists and
    /// that no temp file is left behind.
    fn assert_fails(&self, code: i32, needles: &[&str]) {
        self.assert_no_panic();
        let err = self.stderr();
        assert_eq!(self.code(), Some(code), "expected exit {code}; stderr:\n{err}");
        for n in needles {
            assert!(err.contains(n), "stderr does not mention {n:?}:\n{err}");
        }
        assert!(!self.out_file.exists(), "{} was created by a failing run", self.out_file.display());
        self.assert_no_temp_files();
    }

    /// Like [`Run::assert_fails`] for an error about an input: exit 2 and a `skyrast: error:` line.
    fn assert_input_error(&self, needles: &[&str]) {
        self.assert_fails(2, needles);
        assert!(self.stderr().contains("error"), "no error message:\n{}", self.stderr());
    }
}

// ---------------------------------------------------------------------------------------------------
// Success paths

#[test]
fn default_scene_renders_960x540_png() {
    let fx = Fixture::new();
    let img = fx.render(None, &[]).assert_ok();
    assert_eq!(img.dimensions(), (960, 540));
    let rgba = img.to_rgba8();
    // The sky is opaque, so every pixel is.
    assert!(rgba.pixels().all(|p| p.0[3] == 255), "default scene has a non-opaque pixel");
    // A real picture, not one flat colour.
    let first = rgba.get_pixel(0, 0);
    assert!(rgba.pixels().any(|p| p != first), "default scene is a single colour");
}

#[test]
fn stats_prints_one_line_per_draw_and_per_pass() {
    let fx = Fixture::new();
    let run = fx.render(None, &["--stats"]);
    run.assert_ok();
    let err = run.stderr();
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    // Each line: pass, draw name, statistics; then one total per pass.
    let draws = |pass: &str| lines.iter().filter(|l| l.starts_with(pass) && !l.contains("(pass total)")).count();
    assert_eq!(draws("sky "), 1, "expected one sky draw:\n{err}");
    // The default scene has four opaque objects.
    assert_eq!(draws("opaque "), 4, "object lines:\n{err}");
    assert!(lines
        .iter()
        .filter(|l| l.starts_with("opaque ") && !l.contains("(pass total)"))
        .all(|l| l.contains("object ")));
    for pass in ["opaque ", "sky "] {
        let total: Vec<&&str> = lines.iter().filter(|l| l.starts_with(pass) && l.contains("(pass total)")).collect();
        assert_eq!(total.len(), 1, "{pass} total:\n{err}");
        assert!(total[0].contains("fragments"), "no statistics: {}", total[0]);
    }
    assert!(!err.contains("error"), "stats run reported an error:\n{err}");
}

#[test]
fn no_stats_without_flag() {
    let fx = Fixture::new();
    let run = fx.render(None, &[]);
    run.assert_ok();
    assert!(run.stderr().trim().is_empty(), "unexpected stderr:\n{}", run.stderr());
}

#[test]
fn bytes_identical_for_threads_and_tile_sizes() {
    let fx = Fixture::new();
    let mut reference: Option<(String, Vec<u8>)> = None;
    for (threads, tile) in [("1", "8"), ("2", "64"), ("1", "64"), ("2", "8")] {
        let out = fx.path(&format!("t{threads}-s{tile}.png"));
        let run = fx.run_to(&out, &["render", "-o", out.to_str().unwrap(), "--threads", threads, "--tile-size", tile]);
        let img = run.assert_ok();
        assert_eq!(img.dimensions(), (960, 540));
        let bytes = img.into_bytes();
        let name = format!("--threads {threads} --tile-size {tile}");
        match &reference {
            None => reference = Some((name, bytes)),
            Some((ref_name, ref_bytes)) => {
                assert!(bytes == *ref_bytes, "pixels of `{name}` differ from `{ref_name}`");
            }
        }
    }
}

#[test]
fn faces_list_relative_to_scene_file() {
    let fx = Fixture::new();
    fx.faces("scenes/sky", 4);
    let names: Vec<String> = FACES.iter().map(|f| format!("sky/{f}.png")).collect();
    let scene = fx.scene("scenes/s.toml", &faces_toml(&names));
    let img = fx.render(Some(&scene), &[]).assert_ok();
    assert_eq!(img.dimensions(), (32, 24));
}

#[test]
fn faces_dir_and_layout_render() {
    let fx = Fixture::new();
    fx.faces("cube", 4);
    let scene = fx.scene("dir.toml", "faces_dir = \"cube\"");
    assert_eq!(fx.render(Some(&scene), &[]).assert_ok().dimensions(), (32, 24));

    let fx = Fixture::new();
    fx.rgba_png("cross.png", 16, 12);
    let scene = fx.scene("cross.toml", "image = \"cross.png\"\nlayout = \"hcross\"");
    assert_eq!(fx.render(Some(&scene), &[]).assert_ok().dimensions(), (32, 24));
}

#[test]
fn render_replaces_existing_output() {
    let fx = Fixture::new();
    std::fs::write(fx.out(), b"an old file that is not a PNG, longer than nothing").unwrap();
    let img = fx.render(None, &[]).assert_ok();
    assert_eq!(img.dimensions(), (960, 540));
    let bytes = std::fs::read(fx.out()).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "output is not a PNG");
    // Only the output and nothing else is left in the folder.
    let names: Vec<_> = std::fs::read_dir(fx.dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["out.png"]);
}

/// The output is readable like any newly created file (the umask's mode), not owner-only as a temp
/// file is. Group and other write bits are ignored: skyrast writes 0644 through the umask.
#[cfg(unix)]
#[test]
fn output_has_ordinary_file_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let fx = Fixture::new();
    let reference = fx.write("ref.txt", "x");
    let expected = std::fs::metadata(&reference).unwrap().permissions().mode() & 0o755;
    std::fs::remove_file(&reference).unwrap();
    fx.render(None, &[]).assert_ok();
    let got = std::fs::metadata(fx.out()).unwrap().permissions().mode() & 0o755;
    assert_eq!(got, expected, "output mode {got:o}, a new file gets {expected:o}");
}

// ---------------------------------------------------------------------------------------------------
// Usage errors

#[test]
fn usage_missing_output() {
    let fx = Fixture::new();
    fx.run_to(&fx.out(), &["render"]).assert_fails(2, &["--output"]);
}

#[test]
fn usage_unknown_flag() {
    let fx = Fixture::new();
    fx.render(None, &["--bogus"]).assert_fails(2, &["--bogus"]);
}

#[test]
fn usage_unknown_subcommand() {
    let fx = Fixture::new();
    fx.run_to(&fx.out(), &["paint", "-o", "out.png"]).assert_fails(2, &["paint"]);
}

#[test]
fn usage_odd_tile_size() {
    let fx = Fixture::new();
    fx.render(None, &["--tile-size", "7"]).assert_fails(2, &["tile size 7"]);
}

#[test]
fn usage_zero_tile_size() {
    let fx = Fixture::new();
    fx.render(None, &["--tile-size", "0"]).assert_fails(2, &["tile size 0"]);
}

#[test]
fn usage_non_numeric_tile_size() {
    let fx = Fixture::new();
    fx.render(None, &["--tile-size", "big"]).assert_fails(2, &["--tile-size", "big"]);
}

#[test]
fn usage_zero_threads() {
    let fx = Fixture::new();
    fx.render(None, &["--threads", "0"]).assert_fails(2, &["thread"]);
}

// ---------------------------------------------------------------------------------------------------
// Scene file errors

#[test]
fn scene_file_missing() {
    let fx = Fixture::new();
    let scene = fx.path("absent.toml");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene)]);
}

/// The scene loader's messages are tested in process (`tests/oracle/scene_errors.rs`); here, that
/// each kind of scene error reaches the user as exit 2 with the file named and nothing written.
#[test]
fn scene_errors_exit_2_naming_the_file() {
    for (text, needle) in [
        ("[output]\nwidth = 32\nheight = = 3\n", "line 3"),
        ("[output]\nwidth = 0\nheight = 24\n", "width = 0"),
        ("[camera]\nnear = 10.0\nfar = 5.0\n", "near"),
        ("[[object]]\nmesh = \"cube\"\nposition = [nan, 0.0, 0.0]\n", "finite"),
    ] {
        let fx = Fixture::new();
        let scene = fx.write("s.toml", text);
        fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene), needle]);
    }
}

#[test]
fn scene_not_utf8() {
    let fx = Fixture::new();
    let scene = fx.path("s.toml");
    std::fs::write(&scene, b"[output]\nwidth = 32 # \xff\xfe\n").unwrap();
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene)]);
}

#[test]
fn scene_is_a_folder() {
    let fx = Fixture::new();
    let scene = fx.path("scenes");
    std::fs::create_dir(&scene).unwrap();
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene)]);
}

// ---------------------------------------------------------------------------------------------------
// Sky input errors

#[test]
fn sky_face_file_missing() {
    let fx = Fixture::new();
    let faces = fx.faces("", 4);
    std::fs::remove_file(&faces[5]).unwrap();
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&faces[5])]);
}

#[test]
fn sky_face_undecodable() {
    let fx = Fixture::new();
    fx.faces("", 4);
    let px = fx.write("px.png", "this is text, not a PNG\n");
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&px), "decode"]);
}

#[test]
fn sky_face_not_square() {
    let fx = Fixture::new();
    fx.faces("", 4);
    let py = fx.rgba_png("py.png", 4, 3);
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&py), "4x3", "square"]);
}

#[test]
fn sky_faces_of_different_sizes() {
    let fx = Fixture::new();
    let faces = fx.faces("", 8);
    fx.rgba_png("pz.png", 4, 4);
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&faces[4]), &shown(&faces[0]), "4x4", "8x8"]);
}

#[test]
fn sky_faces_of_different_formats() {
    let fx = Fixture::new();
    let faces = fx.faces("", 4);
    fx.rgb_png("ny.png", 4, 4);
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&faces[3]), &shown(&faces[0]), "format"]);
}

#[test]
fn sky_five_faces() {
    let fx = Fixture::new();
    fx.faces("", 4);
    let scene = fx.scene("s.toml", &faces_toml(&faces_list()[..5]));
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene), "faces", "5"]);
}

#[test]
fn sky_hcross_size_does_not_divide() {
    let fx = Fixture::new();
    let img = fx.rgba_png("cross.png", 100, 70);
    let scene = fx.scene("s.toml", "image = \"cross.png\"\nlayout = \"hcross\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&img), "hcross", "100x70"]);
}

#[test]
fn sky_hstrip_size_does_not_divide() {
    let fx = Fixture::new();
    let img = fx.rgba_png("strip.png", 60, 11);
    let scene = fx.scene("s.toml", "image = \"strip.png\"\nlayout = \"hstrip\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&img), "hstrip", "60x11"]);
}

#[test]
fn sky_layout_image_missing() {
    let fx = Fixture::new();
    let scene = fx.scene("s.toml", "image = \"cross.png\"\nlayout = \"vcross\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&fx.path("cross.png"))]);
}

#[test]
fn sky_image_without_layout() {
    let fx = Fixture::new();
    fx.rgba_png("cross.png", 16, 12);
    let scene = fx.scene("s.toml", "image = \"cross.png\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene), "layout"]);
}

#[test]
fn sky_faces_dir_missing_a_face() {
    let fx = Fixture::new();
    let faces = fx.faces("cube", 4);
    std::fs::remove_file(&faces[1]).unwrap();
    let scene = fx.scene("s.toml", "faces_dir = \"cube\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&fx.path("cube")), "nx"]);
}

#[test]
fn sky_faces_dir_absent() {
    let fx = Fixture::new();
    let scene = fx.scene("s.toml", "faces_dir = \"nowhere\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&fx.path("nowhere"))]);
}

#[test]
fn sky_faces_dir_is_a_file() {
    let fx = Fixture::new();
    let file = fx.write("cube", "not a folder");
    let scene = fx.scene("s.toml", "faces_dir = \"cube\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&file)]);
}

#[test]
fn sky_two_sources() {
    let fx = Fixture::new();
    fx.faces("cube", 4);
    let scene = fx.scene("s.toml", "procedural = \"daylight\"\nfaces_dir = \"cube\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene), "[sky]", "exactly one"]);
}

#[test]
fn sky_no_source() {
    let fx = Fixture::new();
    let scene = fx.scene("s.toml", "filter = \"nearest\"");
    fx.render(Some(&scene), &[]).assert_input_error(&[&shown(&scene), "[sky]"]);
}

// ---------------------------------------------------------------------------------------------------
// Output errors

#[test]
fn output_folder_missing() {
    let fx = Fixture::new();
    let out = fx.path("no/such/folder/out.png");
    let run = fx.run_to(&out, &["render", "-o", out.to_str().unwrap()]);
    run.assert_no_panic();
    assert_ne!(run.code(), Some(0), "render into a missing folder succeeded");
    assert!(run.stderr().contains(&shown(&out)), "stderr does not name the output:\n{}", run.stderr());
    assert!(!out.exists());
    assert!(stray_temp_files(fx.dir.path()).is_empty());
}

#[test]
fn output_path_is_a_folder() {
    let fx = Fixture::new();
    let out = fx.path("out.png");
    std::fs::create_dir(&out).unwrap();
    let run = fx.run_to(&out, &["render", "-o", out.to_str().unwrap()]);
    run.assert_no_panic();
    assert_ne!(run.code(), Some(0), "render over a folder succeeded");
    assert!(run.stderr().contains(&shown(&out)), "stderr does not name the output:\n{}", run.stderr());
    assert!(out.is_dir(), "the folder was replaced");
    assert!(std::fs::read_dir(&out).unwrap().next().is_none(), "something was written into the folder");
    run.assert_no_temp_files();
}

#[test]
fn failed_render_leaves_existing_output_untouched() {
    let fx = Fixture::new();
    let old = b"previous render, must survive".to_vec();
    let cases = [
        ("bad scene", Some("[output]\nwidth = 0\n")),
        ("missing face", Some("[sky]\nfaces_dir = \"nowhere\"\n")),
        ("usage", None),
    ];
    for (what, scene_text) in cases {
        std::fs::write(fx.out(), &old).unwrap();
        let run = match scene_text {
            Some(text) => {
                let scene = fx.write("s.toml", text);
                fx.render(Some(&scene), &[])
            }
            None => fx.render(None, &["--tile-size", "3"]),
        };
        run.assert_no_panic();
        assert_eq!(run.code(), Some(2), "{what}: stderr:\n{}", run.stderr());
        assert_eq!(std::fs::read(fx.out()).unwrap(), old, "{what}: the existing output was changed");
        run.assert_no_temp_files();
    }
}

// ---------------------------------------------------------------------------------------------------
// bake-cube
// ---------------------------------------------------------------------------------------------------

fn bake_scene(fx: &Fixture, bake_table: &str) -> PathBuf {
    fx.write(
        "b.toml",
        &format!(
            "[sky]\nprocedural = \"debug\"\nsize = 8\n[[object]]\nmesh = \"cube\"\nposition = [2.0, 0.0, 0.0]\n\
             color = [1.0, 0.0, 0.0, 1.0]\nmaterial = \"unlit\"\n{bake_table}"
        ),
    )
}

fn bake(args: &[&str]) -> Output {
    skyrast(&[&["bake-cube"], args].concat())
}

#[test]
fn bake_cube_writes_every_layout() {
    let fx = Fixture::new();
    let scene = bake_scene(&fx, "");
    let s = scene.to_str().unwrap();
    for (layout, w, h) in
        [("hcross", 64, 48), ("vcross", 48, 64), ("hstrip", 96, 16), ("vstrip", 16, 96), ("equirect", 64, 32)]
    {
        let out = fx.dir.path().join(format!("{layout}.png"));
        let o = bake(&[s, "--at", "0,0,0", "--size", "16", "--layout", layout, "-o", out.to_str().unwrap()]);
        assert!(o.status.success(), "{layout}: {}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(&out).unwrap();
        assert_eq!((img.width(), img.height()), (w, h), "{layout}");
    }
    let faces = fx.dir.path().join("faces");
    let o = bake(&[s, "--at", "-0.5,0,0", "--size", "8", "--layout", "faces", "-o", faces.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["px", "nx", "py", "ny", "pz", "nz"] {
        assert_eq!(image::open(faces.join(format!("{f}.png"))).unwrap().width(), 8);
    }
    // The red cube on +X is at the centre of the px face.
    let px = image::open(faces.join("px.png")).unwrap().to_rgba8();
    assert_eq!(px.get_pixel(4, 4).0, [255, 0, 0, 255]);
}

#[test]
fn bake_cube_takes_defaults_from_the_bake_table() {
    let fx = Fixture::new();
    let scene = bake_scene(&fx, "[bake]\nat = [0.0, 0.0, 0.0]\nsize = 12\nlayout = \"vstrip\"\n");
    let out = fx.dir.path().join("out.png");
    let o = bake(&[scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--stats"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (12, 72));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.lines().any(|l| l.starts_with("sky") && l.contains("(pass total)")), "{stderr}");
}

#[test]
fn bake_cube_rejects_bad_input() {
    let fx = Fixture::new();
    let scene = bake_scene(&fx, "");
    let s = scene.to_str().unwrap();
    let out = fx.dir.path().join("out.png");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec![s, "-o", o], "--at"),
        (vec![s, "--at", "1,2", "-o", o], "X,Y,Z"),
        (vec![s, "--at", "1,nan,2", "-o", o], "X,Y,Z"),
        (vec![s, "--at", "0,0,0", "--size", "0", "-o", o], "--size 0"),
        (vec![s, "--at", "0,0,0", "--layout", "sphere", "-o", o], "sphere"),
        (vec![s, "--at", "0,0,0", "-o", fx.dir.path().join("out.jpg").to_str().unwrap()], "out.jpg"),
        (vec!["missing.toml", "--at", "0,0,0", "-o", o], "missing.toml"),
    ] {
        let r = bake(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(stderr.contains(needle), "{args:?}: `{stderr}` lacks `{needle}`");
        assert!(!stderr.contains("panicked"));
        assert!(!out.exists());
    }
}

// ---------------------------------------------------------------------------------------------------
// diff and golden
// ---------------------------------------------------------------------------------------------------

#[test]
fn diff_exit_codes_follow_the_tolerance() {
    let fx = Fixture::new();
    let a = fx.path("a.png");
    let b = fx.path("b.png");
    RgbaImage::from_fn(
        20,
        10,
        |x, _| if x < 10 { image::Rgba([255, 0, 0, 255]) } else { image::Rgba([0, 0, 255, 255]) },
    )
    .save(&a)
    .unwrap();
    // The edge one pixel to the right, and one pixel of 3-level noise.
    RgbaImage::from_fn(20, 10, |x, y| match (x, y) {
        (15, 5) => image::Rgba([3, 0, 252, 255]),
        (x, _) if x < 11 => image::Rgba([255, 0, 0, 255]),
        _ => image::Rgba([0, 0, 255, 255]),
    })
    .save(&b)
    .unwrap();
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let heat = fx.path("heat.png");
    let o = skyrast(&["diff", a, b, "--heatmap", heat.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "exact: outside");
    assert!(String::from_utf8_lossy(&o.stdout).contains("OUTSIDE"));
    let h = image::open(&heat).unwrap().to_rgba8();
    assert_eq!(h.get_pixel(0, 0).0, [0, 0, 0, 255], "no difference is black");
    assert_ne!(h.get_pixel(10, 0).0, [0, 0, 0, 255], "the moved edge shows");
    let o = skyrast(&["diff", a, b, "--max-diff", "3", "--position-deviation", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(String::from_utf8_lossy(&o.stdout).contains("coverage      10 pixels"));
    let o = skyrast(&["diff", a, b, "--max-diff", "3"]);
    assert_eq!(o.status.code(), Some(1), "the edge is a failure without position deviation");
    let o = skyrast(&["diff", a, b, "--max-diff", "3", "--max-share", "0.05"]);
    assert_eq!(o.status.code(), Some(0), "10 of 200 pixels are allowed");
    for args in [vec!["diff", a, "missing.png"], vec!["diff", a, b, "--max-share", "2"], vec!["diff", a]] {
        let o = skyrast(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    let small = fx.path("small.png");
    RgbaImage::new(4, 4).save(&small).unwrap();
    let o = skyrast(&["diff", a, small.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("small.png"));
}

#[test]
fn golden_bless_then_verify_a_users_folder() {
    let fx = Fixture::new();
    let dir = fx.path("mine");
    fx.write("mine/a/sky.toml", "[output]\nwidth = 16\nheight = 12\n[sky]\nprocedural = \"debug\"\nsize = 4\n");
    fx.write(
        "mine/b/bake.toml",
        "[sky]\nprocedural = \"direction\"\nsize = 4\n[bake]\nat = [0.0, 0.0, 0.0]\nsize = 4\n",
    );
    let d = dir.to_str().unwrap();
    let failures = fx.path("fails");
    let f = failures.to_str().unwrap();
    let o = skyrast(&["golden", "verify", d, "--failures", f]);
    assert_eq!(o.status.code(), Some(1), "no goldens yet");
    assert!(String::from_utf8_lossy(&o.stdout).contains("MISSING"));
    let o = skyrast(&["golden", "bless", d]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("a/sky.png").exists() && dir.join("b/bake.png").exists());
    let o = skyrast(&["golden", "verify", d, "--failures", f, "--threads", "1", "--tile-size", "8"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(String::from_utf8_lossy(&o.stdout).contains("2 passed, 0 failed"));
    // Change a golden: verify fails and leaves the actual image and a heat map.
    RgbaImage::new(16, 12).save(dir.join("a/sky.png")).unwrap();
    let o = skyrast(&["golden", "verify", d, "--failures", f]);
    assert_eq!(o.status.code(), Some(1));
    assert!(failures.join("a/sky-actual.png").exists() && failures.join("a/sky-diff.png").exists());
    let o = skyrast(&["golden", "verify", fx.path("absent").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}

/// A crate that depends on skyrast with `default-features = false` gets the CPU oracle alone: no
/// wgpu (feature `gpu`) and no clap or indicatif (feature `cli`, which the binary requires).
#[test]
fn the_library_without_default_features_needs_no_gpu_or_cli_crates() {
    let tree = |features: &[&str]| {
        let out = Command::new(env!("CARGO"))
            .args(["tree", "--offline", "--locked", "-e", "normal", "--prefix", "none", "--format", "{p}"])
            .args(features)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("cargo tree runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let crates = |text: &str, name: &str| text.lines().any(|l| l.split(' ').next() == Some(name));
    let bare = tree(&["--no-default-features"]);
    for name in ["wgpu", "clap", "indicatif", "pollster", "glow"] {
        assert!(!crates(&bare, name), "{name} is in the tree without default features:\n{bare}");
    }
    assert!(crates(&bare, "glam") && crates(&bare, "image"), "{bare}");
    // ...and the defaults still bring both in.
    let full = tree(&[]);
    assert!(crates(&full, "wgpu") && crates(&full, "clap"), "{full}");
}

/// `render --time T` and `render --frames N --fps F -o frame_%04d.png`: frame k of a sequence is the
/// frame at time T + k / F.
#[test]
fn render_sequences_of_an_animated_sky() {
    let fx = Fixture::new();
    let scene = fx.write(
        "s.toml",
        "[output]\nwidth = 24\nheight = 16\n[sky]\nprocedural = \"debug\"\nsize = 8\ndegrees_per_second = 45.0\n",
    );
    let s = scene.to_str().unwrap();
    let run = |args: &[&str]| {
        let o = super::harness::skyrast_in(fx.dir.path(), args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    run(&["render", s, "--frames", "3", "--fps", "2", "--time", "1", "-o", "frame_%03d.png"]);
    run(&["render", s, "--time", "2", "-o", "at2.png"]);
    let bytes = |name: &str| image::open(fx.dir.path().join(name)).unwrap().to_rgba8().into_raw();
    assert!(fx.dir.path().join("frame_000.png").exists() && fx.dir.path().join("frame_002.png").exists());
    assert!(!fx.dir.path().join("frame_003.png").exists());
    assert_eq!(bytes("frame_002.png"), bytes("at2.png"), "frame 2 is t = 1 + 2 / 2");
    assert_ne!(bytes("frame_000.png"), bytes("frame_001.png"));
    for (args, needle) in [
        (vec!["render", s, "--frames", "2", "-o", "no_number.png"], "frame number"),
        (vec!["render", s, "--frames", "0", "-o", "f_%d.png"], "--frames 0"),
        (vec!["render", s, "--time", "nan", "-o", "x.png"], "not a time"),
        (vec!["render", s, "--frames", "2", "--fps", "0", "-o", "f_%d.png"], "not a frame rate"),
    ] {
        let o = super::harness::skyrast_in(fx.dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// `diff --metric flip`: FLIP's figures beside the level metric, its mean as the verdict against
/// `--max-flip`, and FLIP's error map as the heat map.
#[test]
fn diff_judges_by_flip_mean() {
    let fx = Fixture::new();
    let images = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/images");
    let (oracle, seams) = (images.join("seam-oracle.png"), images.join("seam-gl-without-fix.png"));
    let (o, s) = (oracle.to_str().unwrap(), seams.to_str().unwrap());
    let run = |args: &[&str]| super::harness::skyrast_in(fx.dir.path(), args);
    let same = run(&["diff", o, o, "--metric", "flip"]);
    assert_eq!(same.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&same.stdout).contains("flip mean     0.000000"));
    // The GL seams: clear in levels (89), small in FLIP's mean, which a loose threshold lets through.
    let strict = run(&["diff", o, s, "--metric", "flip", "--max-flip", "0.001", "--heatmap", "flip.png"]);
    let out = String::from_utf8_lossy(&strict.stdout).into_owned();
    assert_eq!(strict.status.code(), Some(1), "{out}");
    assert!(out.contains("max diff      89") && out.contains("flip p99") && out.contains("OUTSIDE"), "{out}");
    let map = image::open(fx.dir.path().join("flip.png")).unwrap();
    assert_eq!((map.width(), map.height()), (160, 120));
    let loose = run(&["diff", o, s, "--metric", "flip", "--max-flip", "0.05"]);
    assert_eq!(loose.status.code(), Some(0), "{}", String::from_utf8_lossy(&loose.stdout));
    assert_eq!(run(&["diff", o, s, "--metric", "flip", "--max-flip", "2"]).status.code(), Some(2));
}
