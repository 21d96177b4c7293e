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
