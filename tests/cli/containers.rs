//! KTX2 and DDS on the command line: `convert` and `bake-cube` write them by extension with the mip
//! chain (or `--mip-levels N`), `convert` reads them, and bad files and misused options exit 2
//! naming the file or option, leaving no output behind.

use std::path::{Path, PathBuf};

use skyrast::{CubeFace, CubeTexture, ProceduralSky, TextureFormat};

use super::harness::{assert_no_temp_files, skyrast_in, text};

fn faces(dir: &Path) -> PathBuf {
    let d = dir.join("faces");
    std::fs::create_dir_all(&d).unwrap();
    let cube = ProceduralSky::Debug.build(16, TextureFormat::Rgba8UnormSrgb).unwrap();
    for face in CubeFace::ALL {
        cube.face_image(face).save(d.join(format!("{}.png", face.short_name()))).unwrap();
    }
    d
}

fn ok(dir: &Path, args: &[&str]) {
    let o = skyrast_in(dir, args);
    assert!(o.status.success(), "skyrast {args:?}: {}", text(&o.stderr));
}

fn fails(dir: &Path, args: &[&str], needles: &[&str]) {
    let o = skyrast_in(dir, args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "skyrast {args:?}: expected exit 2; stderr:\n{err}");
    for n in needles {
        assert!(err.contains(n), "skyrast {args:?}: stderr lacks {n:?}:\n{err}");
    }
    assert_no_temp_files(dir);
}

/// Faces to KTX2 and DDS with the full chain (16x16: five levels) or `--mip-levels 2`, in the
/// format asked for; back to faces gives the same PNGs; KTX2 to DDS keeps the stored chain.
#[test]
fn convert_writes_and_reads_containers_with_their_chains() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path();
    let src = faces(dir);
    ok(dir, &["convert", src.to_str().unwrap(), "-o", "c.ktx2"]);
    ok(dir, &["convert", src.to_str().unwrap(), "-o", "c.dds", "--format", "rgba16float", "--mip-levels", "2"]);
    let k = CubeTexture::load_container(&dir.join("c.ktx2")).unwrap();
    assert_eq!((k.level_count(), k.base().format()), (5, TextureFormat::Rgba8UnormSrgb));
    let d = CubeTexture::load_container(&dir.join("c.dds")).unwrap();
    assert_eq!((d.level_count(), d.base().format()), (2, TextureFormat::Rgba16Float));
    // The chain is skyrast's box chain of the faces.
    let want = CubeTexture::try_new(
        skyrast::CubeMap::load_faces(&skyrast::cube::find_face_files(&src).unwrap(), TextureFormat::Rgba8UnormSrgb)
            .unwrap(),
        0,
    )
    .unwrap();
    assert_eq!(k, want);
    ok(dir, &["convert", "c.ktx2", "--to", "faces", "-o", "back"]);
    for f in ["px", "nx", "py", "ny", "pz", "nz"] {
        let a = image::open(src.join(format!("{f}.png"))).unwrap().to_rgba8();
        let b = image::open(dir.join("back").join(format!("{f}.png"))).unwrap().to_rgba8();
        assert_eq!(a, b, "{f}");
    }
    ok(dir, &["convert", "c.ktx2", "-o", "again.dds"]);
    assert_eq!(CubeTexture::load_container(&dir.join("again.dds")).unwrap(), k);
    ok(dir, &["convert", "c.ktx2", "-o", "three.ktx2", "--mip-levels", "3"]);
    assert_eq!(CubeTexture::load_container(&dir.join("three.ktx2")).unwrap().level_count(), 3);
}

/// `bake-cube -o cube.ktx2` writes the full chain in the scene's format; `--mip-levels 1` one level.
#[test]
fn bake_cube_writes_containers() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path();
    std::fs::write(dir.join("b.toml"), "[output]\nformat = \"rgba16float\"\n[sky]\nprocedural = \"debug\"\nsize = 8\n")
        .unwrap();
    ok(dir, &["bake-cube", "b.toml", "--at", "0,0,0", "--size", "8", "-o", "cube.ktx2"]);
    let c = CubeTexture::load_container(&dir.join("cube.ktx2")).unwrap();
    assert_eq!((c.level_count(), c.base().size(), c.base().format()), (4, 8, TextureFormat::Rgba16Float));
    ok(dir, &["bake-cube", "b.toml", "--at", "0,0,0", "--size", "8", "-o", "one.dds", "--mip-levels", "1"]);
    let one = CubeTexture::load_container(&dir.join("one.dds")).unwrap();
    assert_eq!(one.level_count(), 1);
    assert_eq!(one.base(), c.base());
    fails(
        dir,
        &["bake-cube", "b.toml", "--at", "0,0,0", "--size", "8", "-o", "x.ktx2", "--layout", "hcross"],
        &["--layout hcross", "x.ktx2"],
    );
    fails(
        dir,
        &["bake-cube", "b.toml", "--at", "0,0,0", "--size", "8", "-o", "x.ktx2", "--mip-levels", "5"],
        &["--mip-levels 5", "at most 4"],
    );
    fails(
        dir,
        &["bake-cube", "b.toml", "--at", "0,0,0", "--size", "8", "-o", "x.png", "--mip-levels", "2"],
        &["--mip-levels 2", "x.png"],
    );
    assert!(!dir.join("x.ktx2").exists() && !dir.join("x.png").exists());
}

/// Bad containers and misused options exit 2 naming the file or option.
#[test]
fn bad_containers_and_options_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path();
    let src = faces(dir);
    ok(dir, &["convert", src.to_str().unwrap(), "-o", "c.ktx2"]);
    let mut flat = std::fs::read(dir.join("c.ktx2")).unwrap();
    flat[36..40].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(dir.join("flat.ktx2"), &flat).unwrap();
    fails(dir, &["convert", "flat.ktx2", "-o", "o.ktx2"], &["flat.ktx2", "not a cube map"]);
    std::fs::write(dir.join("junk.dds"), b"DDS junk").unwrap();
    fails(dir, &["convert", "junk.dds", "--to", "hcross", "-o", "o.png"], &["junk.dds", "not a DDS file"]);
    fails(dir, &["convert", "c.ktx2", "-o", "o.png"], &["o.png", "--to"]);
    fails(dir, &["convert", "c.ktx2", "--to", "hcross", "-o", "o.ktx2"], &["--to/--layout hcross", "o.ktx2"]);
    fails(dir, &["convert", "c.ktx2", "--from", "hcross", "-o", "o.dds"], &["--from hcross", "c.ktx2"]);
    fails(dir, &["convert", "c.ktx2", "-o", "o.ktx2", "--mip-levels", "9"], &["c.ktx2", "holds 5 mip levels"]);
    fails(dir, &["convert", "c.ktx2", "-o", "c.ktx2"], &["c.ktx2", "is an input"]);
    for f in ["o.ktx2", "o.dds", "o.png"] {
        assert!(!dir.join(f).exists(), "{f} was written");
    }
}
