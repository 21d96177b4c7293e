//! Hostile input, run as a hostile user would: each case asserts the exit code, the message, the
//! child's peak memory (measured by the kernel) and that no file but the intended output changed
//! (docs/DESIGN.md §10, the README's "Limits").
#![cfg(unix)]

use std::path::Path;

use super::harness::{
    assert_no_temp_files, assert_only_changed, skyrast_limited, skyrast_measured, snapshot, text, Measured,
};

/// What a refused run may take: the binary itself and the file headers it read, not the input's
/// claimed size (the cases below claim gigabytes).
const REFUSAL_CEILING: u64 = 64 << 20;

fn run(dir: &Path, args: &[&str]) -> Measured {
    skyrast_measured(dir, args)
}

/// Runs `args` in `dir`, expects exit `code` with every needle in stderr, a peak under `ceiling`,
/// and no file changed.
fn refused(dir: &Path, args: &[&str], code: i32, needles: &[&str], ceiling: u64) -> String {
    let before = snapshot(dir);
    let m = run(dir, args);
    let err = text(&m.output.stderr);
    assert_eq!(m.output.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
    }
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(m.peak_rss < ceiling, "{args:?}: peak {} MiB", m.peak_rss >> 20);
    assert_only_changed(&before, &snapshot(dir), &[]);
    err
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A PNG whose header claims `w` x `h` RGBA8 pixels, with no pixel data to speak of: what a budget must refuse
/// from the header alone, before a decoder allocates for it.
fn claimed_png(path: &Path, w: u32, h: u32) {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let body: Vec<u8> = kind.iter().chain(data).copied().collect();
        png.extend_from_slice(&body);
        png.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    // The start of a zlib stream: the header is read up to the first IDAT, the pixels never.
    chunk(b"IDAT", &[0x78, 0x9c]);
    chunk(b"IEND", &[]);
    std::fs::write(path, png).unwrap();
}

fn small_png(path: &Path, w: u32, h: u32) {
    image::RgbaImage::from_pixel(w, h, image::Rgba([200, 100, 50, 255])).save(path).unwrap();
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

const SMALL: &str = "[output]\nwidth = 32\nheight = 24\n";

#[test]
fn crc_matches_the_png_specification_example() {
    // The CRC of "IEND" with no data, as every PNG ends.
    assert_eq!(crc32(b"IEND"), 0xAE42_6082);
}

#[test]
fn memory_over_the_budget_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Twenty shadowed point lights of 4096: 7.5 GiB of shadow cubes.
    let mut lights = String::from(SMALL);
    for i in 0..20 {
        lights +=
            &format!("[[light]]\ntype = \"point\"\nposition = [{i}, 2, 0]\nshadows = true\nshadow_map_size = 4096\n");
    }
    write(d, "lights.toml", &lights);
    // A procedural sky of 8192: 6 GiB of faces from a three-line scene.
    write(d, "sky.toml", "[sky]\nprocedural = \"daylight\"\nsize = 8192\n");
    // A 16384x16384 target.
    write(d, "target.toml", "[output]\nwidth = 16384\nheight = 16384\n");
    // Six tiny files claiming 8192x8192 faces.
    for f in ["px", "nx", "py", "ny", "pz", "nz"] {
        claimed_png(&d.join(format!("{f}.png")), 8192, 8192);
    }
    write(d, "faces.toml", &format!("{SMALL}[sky]\nfaces_dir = \".\"\n"));
    // One tiny file claiming 16384x16384, used as a texture by two objects.
    claimed_png(&d.join("huge.png"), 16384, 16384);
    let textured = "[[object]]\nmesh = \"cube\"\ntexture = \"huge.png\"\n";
    write(d, "texture.toml", &format!("{SMALL}{textured}{textured}"));
    // Sixteen dynamic environments of 2048 with their mips (ten, 3.9 GiB, fit the default budget).
    let mut envs = format!("{SMALL}[sky]\nprocedural = \"daylight\"\nsize = 16\n");
    for i in 0..16 {
        envs += &format!(
            "[[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\nenv = \"dynamic\"\nenv_size = 2048\nenv_mip_levels = 0\nposition = [{}, 0, -5]\n",
            i * 3
        );
    }
    write(d, "envs.toml", &envs);
    small_png(&d.join("pano.png"), 256, 128);
    write(d, "small.toml", SMALL);

    let over = "over the memory budget";
    for (args, needle) in [
        (&["render", "lights.toml", "-o", "o.png"][..], "20 x shadow cube 4096x4096: 7.5 GiB"),
        (&["render", "sky.toml", "-o", "o.png"], "procedural sky faces 8192x8192"),
        (&["render", "target.toml", "-o", "o.png"], "needs about"),
        (&["render", "faces.toml", "-o", "o.png"], "cube faces 8192x8192"),
        (&["render", "texture.toml", "-o", "o.png"], "texture 16384x16384"),
        (&["render", "envs.toml", "-o", "o.png"], "16 x dynamic environment 2048x2048, 12 levels"),
        (&["bake-cube", "small.toml", "--at", "0,0,0", "--size", "8192", "-o", "o.png"], "needs about 14.3 GiB"),
        (&["convert", "pano.png", "--to", "hcross", "--size", "8192", "-o", "o.png"], "the hcross output"),
        (&["convert", ".", "--to", "hstrip", "-o", "o.png"], "cube faces 8192x8192"),
    ] {
        refused(d, args, 2, &[over, needle, "--max-memory"], REFUSAL_CEILING);
    }
    // The budget is the option's: a small one refuses what the default takes, and the figure says so.
    write(d, "bake.toml", "[output]\nwidth = 8\nheight = 8\n[bake]\nat = [0, 0, 0]\nsize = 512\n");
    let err = refused(d, &["render", "bake.toml", "-o", "o.png", "--max-memory", "1K"], 2, &[over], REFUSAL_CEILING);
    assert!(err.contains("1.0 KiB"), "{err}");
    let m = run(d, &["bake-cube", "bake.toml", "-o", "cube.png", "--max-memory", "64M"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    let m = run(d, &["bake-cube", "bake.toml", "-o", "cube2.png", "--max-memory", "16M"]);
    assert_eq!(m.output.status.code(), Some(2), "{}", text(&m.output.stderr));
    assert!(!d.join("cube2.png").exists());
}

#[test]
fn less_free_memory_than_the_budget_is_an_error_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut lights = format!("{SMALL}[[object]]\nmesh = \"cube\"\n");
    for i in 0..20 {
        lights +=
            &format!("[[light]]\ntype = \"point\"\nposition = [{i}, 2, 0]\nshadows = true\nshadow_map_size = 4096\n");
    }
    write(d, "lights.toml", &lights);
    write(d, "target.toml", "[output]\nwidth = 16384\nheight = 16384\n");
    // A budget far above what the address space allows: the allocator refuses a bulk buffer.
    for scene in ["lights.toml", "target.toml"] {
        let before = snapshot(d);
        let m = skyrast_limited(d, &["render", scene, "-o", "o.png", "--max-memory", "64G"], Some(1536 << 20));
        let err = text(&m.output.stderr);
        assert_eq!(m.output.status.code(), Some(1), "{scene}: {err}");
        assert!(err.contains("out of memory: cannot allocate"), "{scene}: {err}");
        assert_only_changed(&before, &snapshot(d), &[]);
    }
}

#[test]
fn a_run_within_its_budget_stays_within_it() {
    // A 1024x1024 sky render: the estimate and the measured peak, both under a 128 MiB budget.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "s.toml", "[output]\nwidth = 1024\nheight = 1024\n[sky]\nprocedural = \"daylight\"\nsize = 256\n");
    let m = run(d, &["render", "s.toml", "-o", "o.png", "--max-memory", "128M"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    // Its colour target and the image written from it alone are 8 MiB (the depth buffer, which a
    // sky alone never writes, is never resident): the measurement sees the process's memory.
    assert!(m.peak_rss > 8 << 20 && m.peak_rss < 128 << 20, "peak {} MiB", m.peak_rss >> 20);
}

#[test]
fn counts_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut many = format!("{SMALL}[sky]\nprocedural = \"daylight\"\nsize = 8\n");
    for i in 0..400 {
        many += &format!("[[object]]\nmesh = \"cube\"\nmaterial = \"reflective\"\nenv = \"dynamic\"\nenv_size = 4\nposition = [{i}, 0, -9]\n");
    }
    write(d, "many.toml", &many);
    refused(
        d,
        &["render", "many.toml", "-o", "o.png"],
        2,
        &["many.toml", "more than 16 objects with env = \"dynamic\""],
        REFUSAL_CEILING,
    );
    let mut lights = String::from(SMALL);
    for _ in 0..65 {
        lights += "[[light]]\ntype = \"directional\"\ndirection = [0, -1, 0]\n";
    }
    write(d, "lights.toml", &lights);
    refused(d, &["render", "lights.toml", "-o", "o.png"], 2, &["65 lights", "at most 64"], REFUSAL_CEILING);
}

#[test]
fn thread_counts_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["18446744073709551615", "100000", "257", "0"] {
        refused(dir.path(), &["render", "-o", "o.png", "--threads", n], 2, &["--threads", "1..=256"], REFUSAL_CEILING);
    }
}

#[test]
fn outputs_on_devices_are_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let m = run(dir.path(), &["render", "-o", "/dev/null"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    if Path::new("/dev/full").exists() {
        let err =
            refused(dir.path(), &["render", "-o", "/dev/full"], 1, &["/dev/full", "No space left on device"], 1 << 30);
        assert!(!err.contains("decode"), "a write failure reported as a decode failure: {err}");
        assert!(std::fs::metadata("/dev/full").unwrap().file_type().is_char_device());
    }
}

#[test]
fn a_fifo_output_is_written_through() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a path string we own; mkfifo only reads it.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let m = run(dir.path(), &["render", "-o", "pipe"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    let bytes = reader.join().unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "{} bytes", bytes.len());
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn a_symlinked_output_replaces_the_file_it_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("real")).unwrap();
    std::fs::write(d.join("real/frame.png"), b"old").unwrap();
    std::os::unix::fs::symlink("real/frame.png", d.join("link.png")).unwrap();
    let m = run(d, &["render", "-o", "link.png"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    assert!(std::fs::symlink_metadata(d.join("link.png")).unwrap().file_type().is_symlink());
    assert!(std::fs::read(d.join("real/frame.png")).unwrap().starts_with(b"\x89PNG"));
    assert_no_temp_files(d);
    assert_no_temp_files(&d.join("real"));
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "scene.png", SMALL);
    small_png(&d.join("tex.png"), 4, 4);
    write(d, "t.toml", &format!("{SMALL}[[object]]\nmesh = \"cube\"\ntexture = \"tex.png\"\n"));
    small_png(&d.join("strip.png"), 24, 4);
    std::os::unix::fs::symlink("strip.png", d.join("alias.png")).unwrap();
    for args in [
        &["render", "scene.png", "-o", "scene.png"][..],
        &["render", "t.toml", "-o", "tex.png"],
        &["convert", "strip.png", "--to", "vstrip", "--from", "hstrip", "-o", "alias.png"],
        &["diff", "strip.png", "strip.png", "--heatmap", "strip.png"],
    ] {
        refused(d, args, 2, &["is an input of this run"], REFUSAL_CEILING);
    }
}

#[test]
fn an_output_extension_must_name_the_format_written() {
    let dir = tempfile::tempdir().unwrap();
    refused(dir.path(), &["render", "-o", "x.txt"], 2, &["x.txt", ".png"], REFUSAL_CEILING);
    small_png(&dir.path().join("a.png"), 4, 4);
    refused(dir.path(), &["diff", "a.png", "a.png", "--heatmap", "h.jpg"], 2, &["h.jpg", ".png"], REFUSAL_CEILING);
}

#[test]
fn an_interrupted_write_leaves_the_old_file_and_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Large enough that encoding takes a while; the signal comes while the temporary exists.
    write(
        d,
        "s.toml",
        "[output]\nwidth = 4096\nheight = 4096\nformat = \"rgba16float\"\n[sky]\nprocedural = \"debug\"\nsize = 64\n",
    );
    std::fs::write(d.join("o.png"), b"old").unwrap();
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_skyrast"))
            .args(["render", "s.toml", "-o", "o.png"])
            .current_dir(d)
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let seen = loop {
            if !super::harness::stray_temp_files(d).is_empty() {
                break true;
            }
            if child.try_wait().unwrap().is_some() || start.elapsed().as_secs() > 120 {
                break false;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        };
        assert!(seen, "the render ended before its temporary was seen");
        // SAFETY: signalling our own child.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(signal), "{status:?}");
        assert_no_temp_files(d);
        assert_eq!(std::fs::read(d.join("o.png")).unwrap(), b"old");
    }
}

#[test]
fn a_faces_folder_is_replaced_whole_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_png(&d.join("strip.png"), 24, 4);
    let m = run(d, &["convert", "strip.png", "--to", "faces", "-o", "faces"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    // One face cannot be replaced (a folder stands in its place): none of the others may change.
    std::fs::remove_file(d.join("faces/nz.png")).unwrap();
    std::fs::create_dir(d.join("faces/nz.png")).unwrap();
    image::RgbaImage::from_pixel(24, 4, image::Rgba([1, 2, 3, 255])).save(d.join("other.png")).unwrap();
    refused(d, &["convert", "other.png", "--to", "faces", "-o", "faces"], 2, &["nz.png", "is a folder"], 1 << 30);
    assert_no_temp_files(&d.join("faces"));
}

#[test]
fn folder_walks_end_on_link_loops() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("scenes")).unwrap();
    write(&d.join("scenes"), "a.toml", "[output]\nwidth = 8\nheight = 8\n");
    std::os::unix::fs::symlink("..", d.join("scenes/up")).unwrap();
    std::os::unix::fs::symlink(".", d.join("scenes/self")).unwrap();
    let m = run(d, &["golden", "bless", "scenes"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    assert!(text(&m.output.stdout).contains("1 scenes blessed"), "{}", text(&m.output.stdout));
    let m = run(d, &["golden", "verify", "scenes"]);
    assert_eq!(m.output.status.code(), Some(0), "{}", text(&m.output.stderr));
    assert!(text(&m.output.stdout).contains("1 passed, 0 failed"), "{}", text(&m.output.stdout));
}

#[test]
fn unreadable_inputs_exit_2_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink("b.toml", d.join("a.toml")).unwrap();
    std::os::unix::fs::symlink("a.toml", d.join("b.toml")).unwrap();
    let long = format!("{}.toml", "n".repeat(300));
    write(d, "file", "");
    for (scene, needle) in
        [("a.toml", "a.toml: cannot read"), (long.as_str(), "cannot read"), ("file/x.toml", "file/x.toml: cannot read")]
    {
        refused(d, &["render", scene, "-o", "o.png"], 2, &[needle], REFUSAL_CEILING);
    }
    refused(d, &["render", "/dev/zero", "-o", "o.png"], 2, &["/dev/zero", "larger than 1.0 MiB"], REFUSAL_CEILING);
    refused(d, &["diff", "a.toml", "file"], 2, &["a.toml: cannot read"], REFUSAL_CEILING);
}

#[test]
fn a_folder_with_no_scene_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    refused(dir.path(), &["golden", "verify", "empty"], 2, &["no .toml scenes"], REFUSAL_CEILING);
    refused(dir.path(), &["golden", "bless", "empty"], 2, &["no .toml scenes"], REFUSAL_CEILING);
}

#[test]
fn scene_values_are_bounded_with_messages_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "far.toml", &format!("{SMALL}[camera]\nposition = [1e20, 0, 0]\n"));
    refused(
        d,
        &["render", "far.toml", "-o", "o.png"],
        2,
        &["[camera]", "position and target must be within"],
        REFUSAL_CEILING,
    );
    write(d, "uv.toml", &format!("{SMALL}[[object]]\nmesh = \"cube\"\nuv_scale = [3e38, 3e38]\n"));
    refused(d, &["render", "uv.toml", "-o", "o.png"], 2, &["uv_scale must be within"], REFUSAL_CEILING);
    refused(
        d,
        &["diff", "x.png", "y.png", "--position-deviation", "100000"],
        2,
        &["--position-deviation", "0..=16"],
        REFUSAL_CEILING,
    );
}

#[test]
fn a_huge_one_line_scene_with_an_error_gives_a_short_message() {
    let dir = tempfile::tempdir().unwrap();
    // 0.9 MiB on one line (under the 1 MiB cap), broken at the end.
    let line = format!("x = [{}0, oops]\n", "0, ".repeat(300_000));
    write(dir.path(), "long.toml", &line);
    // The TOML parser holds every array element (about 100 bytes each) before it meets the error.
    let err = refused(dir.path(), &["render", "long.toml", "-o", "o.png"], 2, &["long.toml", "line 1"], 128 << 20);
    assert!(err.len() < 1000, "{} bytes of message", err.len());
}
