//! A stable-Rust fuzz harness: one target per input format (scene TOML, OBJ, PNG, JPEG, Radiance
//! HDR, OpenEXR, and the cube-map containers KTX2 and DDS), each a function of the file's bytes
//! that must never panic; and the spec verdict, judging random images against random scenes
//! (`verdict.rs`).
//!
//! Inputs are proptest strategies: arbitrary bytes, and seeds of `tests/fuzz/corpus/<format>/`
//! with structured mutations (bit flips, interesting bytes, inserted and deleted runs, truncation,
//! splices of two seeds, headers claiming other dimensions; for TOML and OBJ also token-level
//! mutations: extreme numbers, duplicated, deleted and inserted lines, swapped values).
//!
//! - `cargo test --test fuzz`: a fixed number of cases per target from a fixed seed.
//! - `SKYRAST_FUZZ_SECONDS=60 cargo test --test fuzz -- --ignored campaign --nocapture`: each
//!   target for that long from a fresh seed (`SKYRAST_FUZZ_SEED` repeats one;
//!   `SKYRAST_FUZZ_TARGETS=png,obj` picks targets; `SKYRAST_FUZZ_PROBES=0` skips the probes), then
//!   the memory-capped probes (huge
//!   dimensions, decompression bombs, scenes at the size limits; `SKYRAST_FUZZ_PROBE_CAP_GIB`, 8
//!   unless set). Panics, inputs over 1 GiB and over 5 s are saved in `target/fuzz-failures/`; any
//!   panic fails the campaign. `SKYRAST_FUZZ_SELFTEST_PANIC=<text>` makes inputs containing the text
//!   panic, to see the harness catch, shrink and report.
//! - `cargo test --test fuzz -- --ignored write_seed_corpus`: regenerates the binary seeds.
//! - `replay_findings` (in the default run): reruns `tests/fuzz/findings/`, the inputs that once
//!   panicked, aborted or took gigabytes, each in a child under a 1 GiB address-space cap
//!   (`SKYRAST_FUZZ_PROBE_CAP_GIB` to change it); any panic, abort or hang fails it (see its
//!   README.md, the regression list).

mod corpus;
mod dict;
mod engine;
mod formats;
mod mutate;
mod pngwrite;
mod probe;
mod targets;
mod text;
mod verdict;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use formats::Format;

// Cases per target in the default run (about 3 s for all on two cores in the test profile).
const CASES_SCENE: u32 = 4000;
const CASES_OBJ: u32 = 5000;
const CASES_IMAGE: u32 = 2000;
const CASES_CONTAINER: u32 = 2000;

#[test]
fn fuzz_scene() {
    engine::default_run(Format::Scene, CASES_SCENE);
}

#[test]
fn fuzz_obj() {
    engine::default_run(Format::Obj, CASES_OBJ);
}

#[test]
fn fuzz_png() {
    engine::default_run(Format::Png, CASES_IMAGE);
}

#[test]
fn fuzz_jpeg() {
    engine::default_run(Format::Jpeg, CASES_IMAGE);
}

#[test]
fn fuzz_hdr() {
    engine::default_run(Format::Hdr, CASES_IMAGE);
}

#[test]
fn fuzz_exr() {
    engine::default_run(Format::Exr, CASES_IMAGE);
}

#[test]
fn fuzz_ktx2() {
    engine::default_run(Format::Ktx2, CASES_CONTAINER);
}

#[test]
fn fuzz_dds() {
    engine::default_run(Format::Dds, CASES_CONTAINER);
}

/// The seeds are valid: each scene loads and renders, each mesh loads, each image loads as a
/// texture and as the layout its name says (`hstrip_...`, `pano_...`), so mutations start from
/// inputs that reach the decoders and the renderer.
#[test]
fn seeds_load() {
    use skyrast::cube::CubeLayout;
    use skyrast::{CubeMap, Texture2D, TextureFormat};
    for format in Format::ALL {
        for (path, bytes) in corpus::Corpus::load(format).files {
            if format.is_text() {
                let reach = targets::run(format, bytes.as_slice());
                assert!(!reach.skipped, "{} is over the harness's cost budget", path.display());
                if let Some(e) = &reach.first_error {
                    panic!("seed {} does not load: {e}", path.display());
                }
                continue;
            }
            if format.is_container() {
                let t = must(skyrast::CubeTexture::load_container(&path), &path);
                let reach = targets::run(format, bytes.as_slice());
                assert!(reach.first_error.is_none(), "seed {} fails: {:?}", path.display(), reach.first_error);
                assert!(t.level_count() >= 1);
                continue;
            }
            must(Texture2D::load(&path, TextureFormat::Rgba32Float), &path);
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let kind = stem.split('_').next().unwrap_or("");
            if let Ok(layout) = kind.parse::<CubeLayout>() {
                must(CubeMap::load_layout(&path, layout, TextureFormat::Rgba32Float), &path);
            } else if kind == "pano" {
                must(CubeMap::load_equirect(&path, None, TextureFormat::Rgba32Float), &path);
            }
        }
    }
}

fn must<T>(r: skyrast::Result<T>, path: &Path) -> T {
    r.unwrap_or_else(|e| panic!("seed {} does not load: {e}", path.display()))
}

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
#[ignore = "a timed campaign: SKYRAST_FUZZ_SECONDS=S cargo test --test fuzz -- --ignored campaign --nocapture"]
fn campaign() {
    let secs: f64 = env_or("SKYRAST_FUZZ_SECONDS", 10.0);
    let clock = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let seed: u64 = env_or("SKYRAST_FUZZ_SEED", clock ^ u64::from(std::process::id()));
    let only: Vec<String> =
        std::env::var("SKYRAST_FUZZ_TARGETS").map(|v| v.split(',').map(str::to_string).collect()).unwrap_or_default();
    let probes = env_or("SKYRAST_FUZZ_PROBES", 1u32) != 0;
    targets::CAMPAIGN.store(true, Ordering::Relaxed);
    println!(
        "campaign: {secs} s per target, SKYRAST_FUZZ_SEED={seed}, per-input peak RSS {}",
        if engine::reset_peak() { "exact (clear_refs)" } else { "monotonic (clear_refs refused)" }
    );
    let mut findings: Vec<String> = Vec::new();
    let mut panics = 0;
    for (k, format) in Format::ALL.into_iter().enumerate() {
        if !only.is_empty() && !only.iter().any(|o| o == format.name()) {
            continue;
        }
        let r = engine::campaign(format, secs, seed.wrapping_add(k as u64));
        let n_panics = r.findings.iter().filter(|f| f.kind == "panic").count();
        panics += n_panics;
        println!(
            concat!(
                "target {}: {} inputs in {:.1} s, {} panics, peak RSS {} MB; slowest input {:.1} ms ({}); ",
                "{:.1}% of {} library calls Ok; {} inputs over the harness's in-process cost guard ",
                "({} sent to the probe child)"
            ),
            format.name(),
            r.inputs,
            r.secs,
            n_panics,
            r.peak_kb >> 10,
            r.slowest.0 * 1e3,
            r.slowest.1.display(),
            100.0 * r.ok as f64 / r.calls.max(1) as f64,
            r.calls,
            r.skipped,
            r.deferred.len()
        );
        for f in &r.findings {
            findings.push(format!("{} {}: {} [{}]", f.kind, format.name(), f.what, f.saved.display()));
            if f.bytes.len() <= 256 {
                findings.push(format!("    hex {}", engine::hex(&f.bytes, 256)));
            }
        }
        let mut list = if probes { probe::probes(format) } else { Vec::new() };
        for (k, (decoded, bytes)) in r.deferred.iter().enumerate() {
            list.push(probe::deferred(format, k, *decoded, bytes));
        }
        let results = probe::run(&list);
        let mut quiet = 0;
        for p in &results {
            let panicked = p.panics();
            if p.died.is_none() && panicked.is_empty() && p.peak() <= 256 && p.slowest() <= 1.0 {
                quiet += 1;
                continue;
            }
            let line = p.describe();
            println!("{line}");
            panics += panicked.len();
            for s in panicked {
                findings.push(format!("panic probe {}: `{}` {}", p.name, s.0, s.1));
            }
            if p.died.is_some() || p.peak() > 1024 || p.slowest() > 5.0 {
                findings.push(line);
            }
        }
        if !results.is_empty() {
            println!(
                "probes {}: {} run in a child capped at {} GiB; {quiet} of them stayed under 256 MB and 1 s",
                format.name(),
                results.len(),
                probe::cap_gib()
            );
        }
    }
    println!("findings: {}", findings.len());
    for f in &findings {
        println!("  {f}");
    }
    let summary = engine::failure_dir().join("summary.txt");
    std::fs::write(&summary, findings.join("\n") + "\n").expect("write the summary");
    assert_eq!(panics, 0, "the campaign found {panics} distinct panics (see above and {})", summary.display());
}

/// A probe child (see `probe.rs`); does nothing unless started by a campaign.
#[test]
#[ignore = "started by the campaign with SKYRAST_FUZZ_PROBE_LIST"]
fn probe_child() {
    if let Ok(list) = std::env::var("SKYRAST_FUZZ_PROBE_LIST") {
        probe::child(Path::new(&list), env_or("SKYRAST_FUZZ_PROBE_START", 0));
    }
}

#[test]
#[ignore = "regenerates the binary seeds of tests/fuzz/corpus (committed)"]
fn write_seed_corpus() {
    corpus::write_all();
}

/// Reruns `tests/fuzz/findings/<format>-<kind>-....<ext>`, the regression list: panics in process,
/// memory and time findings as probes under a 1 GiB cap, where each must end in `Ok` or a clean
/// error (each once aborted or panicked when memory ran out). Fails on a panic, an abort or a hang,
/// and on a folder with no findings (a replay of nothing passes silently).
#[test]
fn replay_findings() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/findings");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    files.sort();
    engine::install_hook();
    let mut failed = Vec::new();
    let mut probes = Vec::new();
    let mut panics = 0;
    for path in files {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string();
        let Some(format) = name.split('-').next().and_then(Format::from_name) else {
            // Only the list itself may be there without a target's name: anything else would be
            // skipped without a word.
            if name != "README.md" {
                failed.push(format!("{name}: not <target>-<kind>-<what>.<ext>"));
            }
            continue;
        };
        if name.split('-').nth(1) == Some("panic") {
            panics += 1;
            let bytes = std::fs::read(&path).expect("read a finding");
            if let Err(p) = engine::catch(|| targets::run(format, &bytes)) {
                failed.push(format!("{name}: {} at {}", p.message, p.location));
            }
        } else {
            probes.push(probe::Probe { name, path });
        }
    }
    assert!(probes.len() + panics > 0, "no findings in {}", dir.display());
    for p in probe::run_capped(&probes, probe::cap_gib_or(1)) {
        println!("{}", p.describe());
        for (call, result, seconds, mb) in &p.steps {
            println!("    {call}: {seconds:.2} s, {mb} MB: {}", result.chars().take(160).collect::<String>());
        }
        failed.extend(p.panics().iter().map(|s| format!("{}: `{}` {}", p.name, s.0, s.1)));
        failed.extend(p.died.iter().map(|d| format!("{}: {d}", p.name)));
        if p.steps.is_empty() && p.died.is_none() {
            failed.push(format!("{}: no call ran", p.name));
        }
    }
    assert!(failed.is_empty(), "findings fail again:\n{}", failed.join("\n"));
}
