//! Probes: inputs that may need gigabytes (headers claiming huge dimensions, small files that
//! decode to huge images, scenes at the library's size limits). They run in a child process (this
//! test binary, test `probe_child`) under `ulimit -v`, so an allocation failure or a hang is
//! reported instead of taking the campaign down; each library call's peak RSS is measured alone.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use skyrast::image;

use crate::engine::{self, failure_dir, status_kb};
use crate::formats::Format;
use crate::targets::{self, Step};

/// The child's address-space cap in GiB: `SKYRAST_FUZZ_PROBE_CAP_GIB`, 8 unless set (a lower cap
/// shows which inputs abort instead of failing cleanly when memory runs out).
pub fn cap_gib() -> u64 {
    cap_gib_or(8)
}

/// `SKYRAST_FUZZ_PROBE_CAP_GIB`, `default` unless set.
pub fn cap_gib_or(default: u64) -> u64 {
    std::env::var("SKYRAST_FUZZ_PROBE_CAP_GIB").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}
/// The most one probe may take.
const PROBE_TIMEOUT: Duration = Duration::from_secs(90);

pub struct Probe {
    pub name: String,
    pub path: PathBuf,
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = failure_dir().join("probes");
    std::fs::create_dir_all(&dir).expect("create the probe folder");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write a probe");
    path
}

/// A valid, tiny-on-disk image of `w` x `h` (constant content).
fn bomb(format: Format, w: u32, h: u32) -> Vec<u8> {
    match format {
        Format::Png => crate::pngwrite::constant_gray(w, h, 0x40),
        Format::Jpeg => {
            let img = image::GrayImage::from_pixel(w, h, image::Luma([0x40]));
            let mut out = Vec::new();
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 50).encode_image(&img).expect("JPEG probe");
            out
        }
        _ => {
            let px = vec![image::Rgb([2.0f32, 1.0, 0.5]); w as usize * h as usize];
            let mut out = Vec::new();
            image::codecs::hdr::HdrEncoder::new(&mut out).encode(&px, w as usize, h as usize).expect("HDR probe");
            out
        }
    }
}

/// The probes of `format`, written under `target/fuzz-failures/probes`.
pub fn probes(format: Format) -> Vec<Probe> {
    let mut out = Vec::new();
    let mut add = |name: String, bytes: &[u8]| {
        let path = write(&name, bytes);
        out.push(Probe { name, path });
    };
    let ext = format.ext();
    if format == Format::Scene {
        let bomb_pano = write("bomb-pano-gray8-16384x8192.png", &crate::pngwrite::constant_gray(16384, 8192, 0x40));
        let bomb_tex = write("bomb-gray8-16384x16384.png", &crate::pngwrite::constant_gray(16384, 16384, 0x40));
        let head = "[output]\nwidth = 16\nheight = 16\n";
        let scenes = [
            ("sky-procedural-8192", format!("{head}[sky]\nprocedural = \"debug\"\nsize = 8192\n")),
            ("sky-procedural-4096-mips", format!("{head}[sky]\nprocedural = \"debug\"\nsize = 4096\nmip_levels = 0\n")),
            (
                "sky-equirect-16384x8192-png",
                format!("{head}[sky]\nimage = {:?}\nlayout = \"equirect\"\n", bomb_pano.display().to_string()),
            ),
            (
                "texture-16384x16384-png",
                format!("{head}[[object]]\nmesh = \"plane\"\ntexture = {:?}\n", bomb_tex.display().to_string()),
            ),
            ("obj-dev-zero", format!("{head}[[object]]\nobj = \"/dev/zero\"\n")),
            ("texture-dev-zero", format!("{head}[[object]]\nmesh = \"cube\"\ntexture = \"/dev/zero\"\n")),
            (
                "shadow-map-4096",
                format!(
                    "{head}[[light]]\ntype = \"point\"\nposition = [0.0, 2.0, 0.0]\nshadows = true\nshadow_map_size = 4096\n[[object]]\nmesh = \"cube\"\n"
                ),
            ),
            (
                "dynamic-env-2048",
                format!(
                    "{head}[[object]]\nmesh = \"sphere\"\nmaterial = \"reflective\"\nenv = \"dynamic\"\nenv_size = 2048\nenv_mip_levels = 0\n"
                ),
            ),
        ];
        for (name, text) in scenes {
            add(format!("scene-{name}.toml"), text.as_bytes());
        }
        return out;
    }
    if format == Format::Obj {
        return out;
    }
    let seeds: &[&str] = match format {
        Format::Ktx2 => &["rgba8_srgb_chain.ktx2", "bc7_4x4.ktx2"],
        Format::Dds => &["rgba16f_dx10.dds", "dxt1_legacy.dds"],
        Format::Png => &["square_rgba8.png", "hcross_gray8.png", "square_gray1.png"],
        Format::Jpeg => &["hstrip_rgb.jpg", "hcross_gray.jpg"],
        Format::Hdr => &["pano.hdr", "vstrip_flat.hdr"],
        _ => &["pano_rgba.exr", "hcross_rgb.exr"],
    };
    let mut dims = vec![(8192, 8192), (16384, 8192), (16384, 16384), (65535, 65535), (65535, 1), (1, 65535)];
    if format == Format::Png {
        dims.extend([(i32::MAX as u32, i32::MAX as u32), (i32::MAX as u32, 1)]);
    }
    for seed in seeds {
        let original = std::fs::read(format.corpus_dir().join(seed)).expect("a probe seed");
        let stem = seed.split('.').next().expect("a name");
        for &(w, h) in &dims {
            for tiny in [true, false] {
                let mut data = original.clone();
                if !format.claim_dims(&mut data, w, h) {
                    continue;
                }
                if tiny {
                    data.truncate(format.header_len(&data) + 16);
                }
                let body = if tiny { "tiny" } else { "seed-body" };
                add(format!("{}-claim-{w}x{h}-{body}-{stem}.{ext}", format.name()), &data);
            }
        }
    }
    if format != Format::Exr && !format.is_container() {
        let sizes: &[(u32, u32)] = match format {
            // 15000x15000: the texture's estimate is under the default 4 GiB budget.
            Format::Png => &[(16384, 16384), (16384, 8192), (15000, 15000), (11000, 11000), (8192, 8192)],
            Format::Jpeg => &[(8192, 8192), (16384, 8192)],
            _ => &[(8192, 4096), (4096, 2048)],
        };
        for &(w, h) in sizes {
            add(format!("{}-bomb-{w}x{h}.{ext}", format.name()), &bomb(format, w, h));
        }
    }
    out
}

/// A campaign input over the in-process guard, as a probe.
pub fn deferred(format: Format, k: usize, decoded: u64, bytes: &[u8]) -> Probe {
    let name = format!("{}-deferred-{k}-decodes-to-{}MB.{}", format.name(), decoded >> 20, format.ext());
    Probe { path: write(&name, bytes), name }
}

/// One probe's outcome: per step (name, result, seconds, peak MB), and whether the child died.
pub struct ProbeResult {
    pub name: String,
    pub file_bytes: u64,
    pub steps: Vec<(String, String, f64, u64)>,
    pub died: Option<String>,
}

impl ProbeResult {
    /// Peak RSS (MB) of its worst call.
    pub fn peak(&self) -> u64 {
        self.steps.iter().map(|s| s.3).max().unwrap_or(0)
    }

    /// Seconds of its slowest call.
    pub fn slowest(&self) -> f64 {
        self.steps.iter().map(|s| s.2).fold(0.0, f64::max)
    }

    /// The calls that panicked.
    pub fn panics(&self) -> Vec<&(String, String, f64, u64)> {
        self.steps.iter().filter(|s| s.1.starts_with("PANIC")).collect()
    }

    /// One line: calls Ok, the slowest, the worst call's peak and result, how the child died.
    pub fn describe(&self) -> String {
        let oks = self.steps.iter().filter(|s| s.1 == "Ok").count();
        let worst = self.steps.iter().max_by_key(|s| s.3);
        format!(
            "probe {} ({} bytes): {oks}/{} calls Ok, slowest {:.2} s, peak RSS {} MB{}{}",
            self.name,
            self.file_bytes,
            self.steps.len(),
            self.slowest(),
            self.peak(),
            worst.map_or(String::new(), |s| format!(" in `{}` ({})", s.0, s.1.chars().take(200).collect::<String>())),
            self.died.as_ref().map_or(String::new(), |d| format!("; {d} after {} calls", self.steps.len())),
        )
    }
}

/// Runs `probes` in memory-capped children, restarting after a crash or hang.
pub fn run(probes: &[Probe]) -> Vec<ProbeResult> {
    run_capped(probes, cap_gib())
}

/// [`run`] with each child's address space capped at `cap` GiB.
pub fn run_capped(probes: &[Probe], cap: u64) -> Vec<ProbeResult> {
    let list: String = probes.iter().map(|p| format!("{}\n", p.path.display())).collect();
    let list_path = write("list.txt", list.as_bytes());
    let mut results: Vec<ProbeResult> = probes
        .iter()
        .map(|p| ProbeResult {
            name: p.name.clone(),
            file_bytes: std::fs::metadata(&p.path).map_or(0, |m| m.len()),
            steps: Vec::new(),
            died: None,
        })
        .collect();
    let mut start = 0;
    while start < probes.len() {
        start = run_child(&list_path, start, cap, &mut results);
    }
    results
}

/// One child from probe `start`; returns where the next child starts.
fn run_child(list: &Path, start: usize, cap: u64, results: &mut [ProbeResult]) -> usize {
    let exe = std::env::current_exe().expect("the test binary");
    let mut child = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v \"$1\" && shift && exec \"$@\"")
        .arg("sh")
        .arg((cap << 20).to_string())
        .arg(exe)
        .args(["probe_child", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .env("SKYRAST_FUZZ_PROBE_LIST", list)
        .env("SKYRAST_FUZZ_PROBE_START", start.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start a probe child");
    let (tx, rx) = mpsc::channel::<String>();
    let stdout = child.stdout.take().expect("piped stdout");
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let stderr = child.stderr.take().expect("piped stderr");
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut BufReader::new(stderr), &mut s);
        s
    });
    let (mut current, mut since, mut done) = (None::<usize>, Instant::now(), false);
    loop {
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(line) => {
                // libtest prints `test probe_child ... ` without a newline before the test's own output.
                let Some(at) = line.find("PROBE\t") else { continue };
                let mut f = line[at..].split('\t');
                f.next();
                let i: usize = f.next().and_then(|s| s.parse().ok()).unwrap_or(usize::MAX);
                match f.next() {
                    Some("START") => (current, since) = (Some(i), Instant::now()),
                    Some("STEP") if i < results.len() => {
                        let v: Vec<&str> = f.collect();
                        if let [name, res, secs, mb] = v[..] {
                            let step = (name.into(), res.into(), secs.parse().unwrap_or(0.0), mb.parse().unwrap_or(0));
                            results[i].steps.push(step);
                        }
                    }
                    Some("DONE") => current = None,
                    Some("END") => done = true,
                    _ => {}
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Some(i) = current.filter(|_| since.elapsed() > PROBE_TIMEOUT) {
                    let _ = child.kill();
                    results[i].died = Some(format!("HANG: killed after {} s", PROBE_TIMEOUT.as_secs()));
                    let _ = child.wait();
                    return i + 1;
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let status = child.wait().expect("wait for the probe child");
    let err = err_reader.join().unwrap_or_default();
    match current {
        Some(i) => {
            let why: Vec<&str> = err
                .lines()
                .filter(|l| l.contains("memory allocation") || l.contains("fatal") || l.contains("overflow"))
                .collect();
            results[i].died = Some(format!("ABORT ({status}): {}", why.join("; ")));
            i + 1
        }
        None if done => results.len(),
        None => panic!("probe child failed before its first probe ({status}):\n{err}"),
    }
}

/// The child: runs the listed probes from `SKYRAST_FUZZ_PROBE_START`, each step alone.
pub fn child(list: &Path, start: usize) {
    targets::UNGUARDED.store(true, std::sync::atomic::Ordering::Relaxed);
    engine::install_hook();
    let text = std::fs::read_to_string(list).expect("the probe list");
    let mut out = std::io::stdout();
    writeln!(out).expect("stdout");
    for (i, line) in text.lines().enumerate().skip(start) {
        let path = PathBuf::from(line);
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let format = Format::ALL.into_iter().find(|f| f.ext() == ext).expect("a probe of a known format");
        writeln!(out, "PROBE\t{i}\tSTART").and_then(|()| out.flush()).expect("stdout");
        let steps: Vec<Step> = match format {
            Format::Scene => vec![(
                "Scene::from_toml + render (unguarded)".into(),
                Box::new(|p: &Path| {
                    let r = targets::scene(&std::fs::read(p).unwrap_or_default());
                    r.first_error.map_or(Ok(()), Err)
                }),
            )],
            Format::Obj => vec![(
                "Mesh::load_obj".into(),
                Box::new(|p: &Path| skyrast::Mesh::load_obj(p).map(|_| ()).map_err(|e| e.to_string())),
            )],
            Format::Ktx2 | Format::Dds => targets::container_steps(),
            _ => targets::image_steps(format),
        };
        for (name, step) in steps {
            engine::reset_peak();
            let t = Instant::now();
            let res = match engine::catch(|| step(&path)) {
                Ok(Ok(())) => "Ok".to_string(),
                Ok(Err(e)) => format!("Err: {}", e.replace(['\t', '\n'], " ")),
                Err(p) => format!("PANIC {:?} at {}", p.message, p.location),
            };
            let (secs, mb) = (t.elapsed().as_secs_f64(), status_kb("VmHWM") >> 10);
            writeln!(out, "PROBE\t{i}\tSTEP\t{name}\t{res}\t{secs:.3}\t{mb}")
                .and_then(|()| out.flush())
                .expect("stdout");
        }
        writeln!(out, "PROBE\t{i}\tDONE").and_then(|()| out.flush()).expect("stdout");
    }
    writeln!(out, "PROBE\t0\tEND").and_then(|()| out.flush()).expect("stdout");
}
