//! Running the `skyrast` binary, shared by every command-line test.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `skyrast args...` in the test's working directory.
pub fn skyrast(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyrast")).args(args).output().expect("run skyrast")
}

/// Runs `skyrast args...` in `dir`, so relative paths in `args` are relative to it.
pub fn skyrast_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyrast")).args(args).current_dir(dir).output().expect("run skyrast")
}

/// Runs `skyrast args...` on the wgpu backend `backend` (`WGPU_BACKEND`), for `--backend gpu` runs.
pub fn skyrast_on(backend: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyrast")).args(args).env("WGPU_BACKEND", backend).output().expect("run skyrast")
}

/// A process's output as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Names of the `.skyrast-*.tmp` files an atomic write left in `dir` (none, when it is correct).
pub fn stray_temp_files(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with(".skyrast-") && n.ends_with(".tmp"))
        .collect()
}

pub fn assert_no_temp_files(dir: &Path) {
    let stray = stray_temp_files(dir);
    assert!(stray.is_empty(), "stray temp files {stray:?} in {}", dir.display());
}

/// A run of the binary with its peak resident memory, measured by the kernel.
pub struct Measured {
    pub output: Output,
    /// Peak resident set of the child, in bytes.
    pub peak_rss: u64,
}

/// How long a measured run may take before it is killed (every case takes well under a second).
pub const WATCHDOG_SECONDS: u64 = 60;

/// GNU time, which runs the binary as its own child and reports that child's peak RSS.
const GNU_TIME: &str = "/usr/bin/time";

/// Runs `skyrast args...` in `dir` and measures the child's peak memory.
///
/// The kernel's peak RSS of a process counts the memory of the process it was forked from until it
/// execs, so a child of this (large, multi-test) process would report this process's peak. GNU time
/// is small: the binary, forked from it, reports only its own.
#[cfg(unix)]
pub fn skyrast_measured(dir: &Path, args: &[&str]) -> Measured {
    skyrast_limited(dir, args, None)
}

/// [`skyrast_measured`] with the address space limited to `address_space` bytes (RLIMIT_AS), as on
/// a machine with less free memory than the run's budget.
#[cfg(unix)]
pub fn skyrast_limited(dir: &Path, args: &[&str], address_space: Option<u64>) -> Measured {
    use std::os::unix::process::CommandExt;
    assert!(Path::new(GNU_TIME).exists(), "the resource tests need GNU time at {GNU_TIME} (Debian package `time`)");
    let report = tempfile::NamedTempFile::new().unwrap();
    let mut command = Command::new(GNU_TIME);
    command
        .args(["-f", "%M", "-o"])
        .arg(report.path())
        .arg(env!("CARGO_BIN_EXE_skyrast"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        // Its own process group, so the watchdog can kill time and the binary together.
        .process_group(0);
    if let Some(limit) = address_space {
        let limit = limit as libc::rlim_t;
        // SAFETY: setrlimit is async-signal-safe; it runs in the child between fork and exec.
        unsafe {
            command.pre_exec(move || {
                let r = libc::rlimit { rlim_cur: limit, rlim_max: limit };
                if libc::setrlimit(libc::RLIMIT_AS, &r) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
    }
    let child = command.spawn().expect("run skyrast under GNU time");
    // A run that does not end is a failure, not a hung test.
    let group = child.id() as libc::pid_t;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let watchdog = {
        let done = done.clone();
        std::thread::spawn(move || {
            let start = std::time::Instant::now();
            while !done.load(std::sync::atomic::Ordering::SeqCst) {
                if start.elapsed().as_secs() >= WATCHDOG_SECONDS {
                    // SAFETY: signals our own child's process group.
                    unsafe { libc::kill(-group, libc::SIGKILL) };
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        })
    };
    let output = child.wait_with_output().unwrap();
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    watchdog.join().unwrap();
    let text = std::fs::read_to_string(report.path()).unwrap_or_default();
    // GNU time writes "Command exited with non-zero status N" before the figure; the figure (KiB) is last.
    let kib: u64 = text.lines().last().and_then(|l| l.trim().parse().ok()).unwrap_or(u64::MAX / 1024);
    Measured { output, peak_rss: kib * 1024 }
}

/// Every file under `dir` (links not followed) with its kind and contents, to show that a run
/// changed nothing but its intended output.
pub fn snapshot(dir: &Path) -> std::collections::BTreeMap<std::path::PathBuf, (String, Vec<u8>)> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            let meta = std::fs::symlink_metadata(&path).unwrap();
            let rel = path.strip_prefix(dir).unwrap().to_path_buf();
            let kind = meta.file_type();
            let value = if kind.is_symlink() {
                ("link".to_string(), std::fs::read_link(&path).unwrap().into_os_string().into_encoded_bytes())
            } else if kind.is_dir() {
                stack.push(path);
                ("dir".to_string(), Vec::new())
            } else if kind.is_file() {
                ("file".to_string(), std::fs::read(&path).unwrap())
            } else {
                ("special".to_string(), Vec::new())
            };
            out.insert(rel, value);
        }
    }
    out
}

/// Asserts that between `before` and `after` only the paths in `changed` differ.
pub fn assert_only_changed(
    before: &std::collections::BTreeMap<std::path::PathBuf, (String, Vec<u8>)>,
    after: &std::collections::BTreeMap<std::path::PathBuf, (String, Vec<u8>)>,
    changed: &[&str],
) {
    let keys: std::collections::BTreeSet<_> = before.keys().chain(after.keys()).collect();
    for k in keys {
        if changed.iter().any(|c| Path::new(c) == k.as_path()) {
            continue;
        }
        assert!(before.get(k) == after.get(k), "{} changed", k.display());
    }
}
