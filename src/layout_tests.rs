//! The source tree keeps the shape docs/DESIGN.md and the module docs describe: one concept a file
//! (no file over 600 lines) and no import cycle between the library's modules.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `pipeline::clip` for `src/pipeline/clip.rs`, `cube` for `src/cube/mod.rs`, `` for `lib.rs`.
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts.join("::")
}

/// The library's modules (the `cli` binary and this test aside) and what each uses through
/// `crate::` and `super::` paths outside its unit tests.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let files: Vec<(String, String)> = files
        .iter()
        .filter(|f| !f.starts_with(src.join("cli")) && !f.ends_with("layout_tests.rs"))
        .map(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            let text = text.split("#[cfg(test)]\nmod tests").next().unwrap().to_string();
            (module_of(&src, f), text)
        })
        .collect();
    let modules: BTreeSet<String> = files.iter().map(|(m, _)| m.clone()).collect();
    let longest_module = |path: &str| {
        let parts: Vec<&str> = path.split("::").collect();
        (1..=parts.len()).rev().map(|k| parts[..k].join("::")).find(|c| modules.contains(c))
    };
    let mut graph = BTreeMap::new();
    for (module, text) in &files {
        let parent = module.rsplit_once("::").map_or("", |(p, _)| p);
        let mut uses = BTreeSet::new();
        for (prefix, base) in [("crate::", String::new()), ("super::", parent.to_string())] {
            for (i, _) in text.match_indices(prefix) {
                for rest in paths_at(&text[i + prefix.len()..]) {
                    let path = if base.is_empty() { rest } else { format!("{base}::{rest}") };
                    if let Some(m) = longest_module(path.trim_end_matches(':')).filter(|m| m != module && !m.is_empty())
                    {
                        uses.insert(m);
                    }
                }
            }
        }
        graph.insert(module.clone(), uses);
    }
    graph
}

/// The paths a `use` names from here on: `a::b::C`, or each of a group's, nested groups too
/// (`{a::b, c::{d, e}}` is `a::b`, `c::d` and `c::e`).
fn paths_at(text: &str) -> Vec<String> {
    let head: String = text.chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
    let Some(group) = text[head.len()..].strip_prefix('{') else { return vec![head] };
    // The group's items, split at its own commas.
    let (mut depth, mut items, mut start) = (0usize, Vec::new(), 0);
    for (k, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                items.push(&group[start..k]);
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&group[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    items.iter().flat_map(|item| paths_at(item.trim())).map(|p| format!("{head}{p}")).collect()
}

/// A cycle through `start`, if there is one.
fn cycle_from(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((m, path)) = stack.pop() {
        for next in graph.get(&m).into_iter().flatten() {
            if next == start {
                return Some([path.clone(), vec![start.to_string()]].concat());
            }
            if seen.insert(next.clone()) {
                stack.push((next.clone(), [path.clone(), vec![next.clone()]].concat()));
            }
        }
    }
    None
}

#[test]
fn grouped_imports_are_read() {
    assert_eq!(paths_at("cube::CubeFace;"), ["cube::CubeFace"]);
    assert_eq!(
        paths_at("{cube::{self, CubeFace}, pipeline::target::TextureFormat};"),
        ["cube::self", "cube::CubeFace", "pipeline::target::TextureFormat"]
    );
}

#[test]
fn no_module_imports_itself_through_others() {
    let graph = module_graph();
    assert!(graph.contains_key("pipeline::clip") && graph["frame::cpu"].contains("frame::plan"), "{graph:?}");
    for module in graph.keys() {
        assert!(cycle_from(&graph, module).is_none(), "import cycle: {:?}", cycle_from(&graph, module));
    }
}

/// The graph between top-level modules (`frame::plan` counts as `frame`), self-uses left out.
fn top_level(graph: &BTreeMap<String, BTreeSet<String>>) -> BTreeMap<String, BTreeSet<String>> {
    let top = |m: &str| m.split("::").next().unwrap_or("").to_string();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, uses) in graph {
        let entry = out.entry(top(m)).or_default();
        entry.extend(uses.iter().map(|u| top(u)).filter(|u| *u != top(m)));
    }
    out
}

/// Nor between top-level modules: a module's files may use each other, but `scene` using `render`
/// while `render` uses `scene` is a cycle even when no two files close it.
#[test]
fn no_top_level_module_imports_itself_through_others() {
    let graph = top_level(&module_graph());
    assert!(graph["frame"].contains("scene") && !graph["pipeline"].contains("pipeline"), "{graph:?}");
    for module in graph.keys() {
        assert!(cycle_from(&graph, module).is_none(), "import cycle: {:?}", cycle_from(&graph, module));
    }
}

#[test]
fn no_source_file_is_over_600_lines() {
    let mut files = Vec::new();
    rust_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut files);
    for f in files {
        let lines = std::fs::read_to_string(&f).unwrap().lines().count();
        assert!(lines <= 600, "{} has {lines} lines: split it by concept", f.display());
    }
}

/// What a command writes by default into the working folder (a `PathBuf` argument's default in
/// the CLI, an example's default output) is ignored by git, so a run's output cannot land in a
/// commit unnoticed (`check-failures/` once did).
#[test]
fn default_outputs_are_ignored() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ignored: BTreeSet<String> =
        std::fs::read_to_string(root.join(".gitignore")).unwrap().lines().map(|l| l.trim().to_string()).collect();
    let mut defaults = Vec::new();
    let cli = std::fs::read_to_string(root.join("src/cli/main.rs")).unwrap();
    let lines: Vec<&str> = cli.lines().collect();
    for (k, line) in lines.iter().enumerate() {
        let Some(rest) = line.split("default_value = \"").nth(1) else { continue };
        let value = rest.split('"').next().unwrap();
        // The field the attribute belongs to: the next line that is not an attribute or a comment.
        let field = lines[k + 1..].iter().map(|l| l.trim()).find(|l| !l.starts_with("#[") && !l.starts_with("///"));
        if field.is_some_and(|f| f.ends_with("PathBuf,")) {
            defaults.push(value.to_string());
        }
    }
    for entry in std::fs::read_dir(root.join("examples")).unwrap() {
        let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
        for part in text.split("output: \"").skip(1) {
            defaults.push(part.split('"').next().unwrap().to_string());
        }
    }
    assert!(defaults.contains(&"check-failures".to_string()) && defaults.len() >= 3, "{defaults:?}");
    for d in defaults {
        assert!(ignored.contains(&format!("/{d}")), "{d} is written by default and not in .gitignore");
    }
}
