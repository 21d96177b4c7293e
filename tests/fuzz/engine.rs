//! Running inputs: each under `catch_unwind`, with the panic's message and location captured by a
//! hook, its time, and the process's peak RSS (VmHWM, reset before each input where the kernel
//! allows it). The default run drives proptest's runner with a fixed seed; a campaign draws inputs
//! for a fixed time, dedupes panics by message and location, shrinks each new one and saves it.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, Once};
use std::time::{Duration, Instant};

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

use crate::corpus::Corpus;
use crate::formats::Format;
use crate::mutate::{self, Input};
use crate::targets::{self, Reach};

pub fn hex(bytes: &[u8], max: usize) -> String {
    let mut s: String = bytes.iter().take(max).map(|b| format!("{b:02x}")).collect();
    if bytes.len() > max {
        s.push_str(&format!("... ({} more bytes)", bytes.len() - max));
    }
    s
}

/// A panic: its message and `file:line:column`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Panic {
    pub message: String,
    pub location: String,
}

impl Panic {
    /// What dedupes panics: the location, and the message with its numbers blanked.
    pub fn signature(&self) -> String {
        let mut m = String::new();
        for c in self.message.chars().map(|c| if c.is_ascii_digit() { '#' } else { c }) {
            if !(c == '#' && m.ends_with('#')) {
                m.push(c);
            }
        }
        format!("{} | {m}", self.location)
    }
}

static RECENT: Mutex<Vec<Panic>> = Mutex::new(Vec::new());
static FUZZING: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Records every panic (any thread: rayon workers rethrow on the caller) and keeps quiet on a
/// thread running an input, and on unnamed (rayon) threads while any input runs; other panics
/// print as usual (test threads are named).
pub fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let location = info.location().map_or("?".into(), |l| format!("{}:{}:{}", l.file(), l.line(), l.column()));
            let p = Panic { message: payload_message(info.payload()), location };
            if let Ok(mut r) = RECENT.lock() {
                if r.len() >= 64 {
                    r.remove(0);
                }
                r.push(p);
            }
            let worker = std::thread::current().name().is_none() && FUZZING.load(Ordering::SeqCst) > 0;
            if !QUIET.with(|q| q.get()) && !worker {
                previous(info);
            }
        }));
    });
}

fn payload_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_default()
}

/// A value of /proc/self/status in kB (0 where there is none).
pub fn status_kb(key: &str) -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// Resets VmHWM to the current RSS (Linux `clear_refs` 5); false where not allowed.
pub fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Runs `f`, quietly turning a panic into its message and location.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, Panic> {
    FUZZING.fetch_add(1, Ordering::SeqCst);
    QUIET.with(|q| q.set(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    QUIET.with(|q| q.set(false));
    FUZZING.fetch_sub(1, Ordering::SeqCst);
    r.map_err(|payload| {
        let message = payload_message(&*payload);
        let recent = RECENT.lock().map(|r| r.clone()).unwrap_or_default();
        let location = recent.iter().rev().find(|p| p.message == message).map_or("?".into(), |p| p.location.clone());
        Panic { message, location }
    })
}

pub struct Outcome {
    pub panic: Option<Panic>,
    pub secs: f64,
    /// Peak RSS while the input ran (kB): exact where `reset_peak` works, else the process's peak.
    pub peak_kb: u64,
    /// RSS before it (kB).
    pub base_kb: u64,
    pub reach: Reach,
}

pub fn run_one(format: Format, data: &[u8], measure: bool) -> Outcome {
    let base_kb = if measure { status_kb("VmRSS") } else { 0 };
    if measure {
        reset_peak();
    }
    let t = Instant::now();
    let r = catch(|| targets::run(format, data));
    let secs = t.elapsed().as_secs_f64();
    let peak_kb = if measure { status_kb("VmHWM") } else { 0 };
    let (panic, reach) = match r {
        Ok(reach) => (None, reach),
        Err(p) => (Some(p), Reach::default()),
    };
    Outcome { panic, secs, peak_kb, base_kb, reach }
}

fn seed_of(format: Format) -> u64 {
    0x5eed_0000 + Format::ALL.iter().position(|&f| f == format).expect("a format") as u64
}

/// Default mode: every seed as it is, then `cases` inputs from a fixed seed; the first panic fails
/// the test with proptest's minimal input.
pub fn default_run(format: Format, cases: u32) {
    install_hook();
    let corpus = Arc::new(Corpus::load(format));
    for (path, bytes) in &corpus.files {
        if let Some(p) = run_one(format, bytes, false).panic {
            panic!("seed {} panics: {} at {}", path.display(), p.message, p.location);
        }
    }
    let config = Config {
        cases,
        rng_seed: RngSeed::Fixed(seed_of(format)),
        failure_persistence: None,
        max_shrink_iters: 4096,
        max_shrink_time: 60_000,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    // A diagnostic: SKYRAST_FUZZ_SLOW_MS=N saves inputs slower than N ms to target/fuzz-failures.
    let slow_ms: Option<f64> = std::env::var("SKYRAST_FUZZ_SLOW_MS").ok().and_then(|v| v.parse().ok());
    let slow_count = AtomicUsize::new(0);
    let result = runner.run(&mutate::input(&corpus), |input| {
        let bytes = input.bytes(&corpus, false);
        let o = run_one(format, &bytes, false);
        if slow_ms.is_some_and(|ms| o.secs * 1e3 > ms) {
            let k = slow_count.fetch_add(1, Ordering::Relaxed);
            let path = save(&format!("{}-default-slow-{k}", format.name()), format.ext(), &bytes);
            println!("slow input: {:.1} ms, {} ({input:?})", o.secs * 1e3, path.display());
        }
        match o.panic {
            None => Ok(()),
            Some(p) => Err(TestCaseError::fail(format!(
                "target {} panicked: {} at {}; input ({} bytes): {}",
                format.name(),
                p.message,
                p.location,
                bytes.len(),
                hex(&bytes, 2048)
            ))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// Where campaigns save what they find: `target/fuzz-failures`.
pub fn failure_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"), PathBuf::from);
    let dir = target.join("fuzz-failures");
    std::fs::create_dir_all(&dir).expect("create target/fuzz-failures");
    dir
}

/// Something a campaign found: a panic, an input using over 1 GiB, or one taking over 5 s.
pub struct Finding {
    pub kind: &'static str,
    pub what: String,
    pub saved: PathBuf,
    pub bytes: Vec<u8>,
}

#[derive(Default)]
pub struct Report {
    pub inputs: u64,
    pub secs: f64,
    pub peak_kb: u64,
    pub slowest: (f64, PathBuf),
    pub calls: u64,
    pub ok: u64,
    pub skipped: u64,
    pub findings: Vec<Finding>,
    /// Images over the in-process decode guard, one per decoded size, for the probe child.
    pub deferred: Vec<(u64, Vec<u8>)>,
}

fn same_failure(format: Format, bytes: &[u8], signature: &str) -> bool {
    run_one(format, bytes, false).panic.is_some_and(|p| p.signature() == signature)
}

/// Shrinks a failing input: proptest's simplify/complicate on its mutations, then removal of byte
/// runs, keeping the same panic signature; bounded by `deadline`.
fn shrink(
    format: Format,
    corpus: &Corpus,
    tree: &mut dyn ValueTree<Value = Input>,
    signature: &str,
    deadline: Instant,
) -> Vec<u8> {
    let mut best = tree.current().bytes(corpus, true);
    'outer: while Instant::now() < deadline && tree.simplify() {
        loop {
            let bytes = tree.current().bytes(corpus, true);
            if same_failure(format, &bytes, signature) {
                if bytes.len() <= best.len() {
                    best = bytes;
                }
                continue 'outer;
            }
            if Instant::now() >= deadline || !tree.complicate() {
                break 'outer;
            }
        }
    }
    let mut chunk = best.len().div_ceil(2).max(1);
    while chunk >= 1 && Instant::now() < deadline {
        let mut at = 0;
        while at < best.len() && Instant::now() < deadline {
            let mut trial = best.clone();
            trial.drain(at..(at + chunk).min(best.len()));
            if same_failure(format, &trial, signature) {
                best = trial;
            } else {
                at += chunk;
            }
        }
        if chunk == 1 {
            break;
        }
        chunk /= 2;
    }
    best
}

fn save(name: &str, ext: &str, bytes: &[u8]) -> PathBuf {
    let path = failure_dir().join(format!("{name}.{ext}"));
    std::fs::write(&path, bytes).expect("save a fuzz input");
    path
}

/// Fuzzes `format` for `secs` seconds from `seed`.
pub fn campaign(format: Format, secs: f64, seed: u64) -> Report {
    install_hook();
    let corpus = Arc::new(Corpus::load(format));
    let strategy = mutate::input(&corpus);
    let config = Config { rng_seed: RngSeed::Fixed(seed), failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new(config);
    let (name, ext) = (format.name(), format.ext());
    let inflight = failure_dir().join(format!("{name}-inflight.{ext}"));
    let mut report = Report::default();
    let mut seen: Vec<String> = Vec::new();
    let start = Instant::now();
    let end = start + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        let mut tree = strategy.new_tree(&mut runner).expect("a strategy without filters");
        let bytes = tree.current().bytes(&corpus, true);
        // Left behind if the process aborts (allocation failure, stack overflow) on this input.
        std::fs::write(&inflight, &bytes).expect("write the in-flight input");
        let o = run_one(format, &bytes, true);
        report.inputs += 1;
        report.peak_kb = report.peak_kb.max(o.peak_kb);
        report.calls += u64::from(o.reach.calls);
        report.ok += u64::from(o.reach.ok);
        report.skipped += u64::from(o.reach.skipped);
        let big = o.reach.skipped && o.reach.decoded > targets::max_decoded();
        if big && report.deferred.len() < 24 && !report.deferred.iter().any(|d| d.0 == o.reach.decoded) {
            report.deferred.push((o.reach.decoded, bytes.clone()));
        }
        if o.secs > report.slowest.0 {
            report.slowest = (o.secs, save(&format!("{name}-slowest"), ext, &bytes));
        }
        if let Some(p) = o.panic {
            let sig = p.signature();
            if !seen.contains(&sig) {
                seen.push(sig.clone());
                let min = shrink(format, &corpus, &mut *tree, &sig, Instant::now() + Duration::from_secs(30));
                let saved = save(&format!("{name}-panic-{}", seen.len()), ext, &min);
                let what = format!(
                    "{} at {} (input shrunk from {} to {} bytes)",
                    p.message,
                    p.location,
                    bytes.len(),
                    min.len()
                );
                println!("  PANIC {name}: {what}\n    saved {}\n    hex {}", saved.display(), hex(&min, 512));
                report.findings.push(Finding { kind: "panic", what, saved, bytes: min });
            }
        }
        let grew = o.peak_kb.saturating_sub(o.base_kb);
        if grew > 1 << 20 && report.findings.iter().filter(|f| f.kind == "memory").count() < 5 {
            let k = report.findings.len() + 1;
            let saved = save(&format!("{name}-memory-{k}"), ext, &bytes);
            let what = format!("peak RSS +{} MB in {:.2} s", grew >> 10, o.secs);
            println!("  MEMORY {name}: {what}, saved {}", saved.display());
            report.findings.push(Finding { kind: "memory", what, saved, bytes });
        } else if o.secs > 5.0 && report.findings.iter().filter(|f| f.kind == "slow").count() < 5 {
            let k = report.findings.len() + 1;
            let saved = save(&format!("{name}-slow-{k}"), ext, &bytes);
            let what = format!("{:.2} s", o.secs);
            println!("  SLOW {name}: {what}, saved {}", saved.display());
            report.findings.push(Finding { kind: "slow", what, saved, bytes });
        }
    }
    let _ = std::fs::remove_file(&inflight);
    report.secs = start.elapsed().as_secs_f64();
    report
}
