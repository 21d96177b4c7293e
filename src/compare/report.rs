//! A self-contained HTML report of comparisons: `DIR/index.html` and the images it shows, with
//! relative links only, so the folder can be archived (a CI artefact) and opened from disk with no
//! server. Failures come first; each entry shows its images as thumbnails that open the full image,
//! its figures and its verdict. Every name that comes from a file is escaped.
//!
//! `skyrast check --html DIR` (the oracle's image, the GPU's, the heat map) and `skyrast golden verify
//! --html DIR` (expected, actual, difference) write one.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One comparison in a report.
#[derive(Clone, Debug)]
pub struct Entry {
    /// What was compared (a scene's name).
    pub name: String,
    /// Where (an adapter's name), or empty.
    pub adapter: String,
    /// The verdict as a word or two (`ok`, `FAIL`, `skipped: ...`).
    pub verdict: String,
    /// True for a failure: failures are listed first.
    pub failed: bool,
    /// Labelled figures, in order.
    pub figures: Vec<(String, String)>,
    /// The images written for it: (label, path relative to the report folder).
    images: Vec<(String, String)>,
}

impl Entry {
    /// An entry with no figures or images yet.
    #[must_use]
    pub fn new(name: impl Into<String>, adapter: impl Into<String>, verdict: impl Into<String>, failed: bool) -> Self {
        Self {
            name: name.into(),
            adapter: adapter.into(),
            verdict: verdict.into(),
            failed,
            figures: Vec::new(),
            images: Vec::new(),
        }
    }

    /// Adds a labelled figure.
    #[must_use]
    pub fn figure(mut self, label: impl Into<String>, value: impl Into<String>) -> Self {
        self.figures.push((label.into(), value.into()));
        self
    }
}

/// A report being written: images go to disk as entries are added (a report of many frames never
/// holds them all), the page when it is finished.
pub struct HtmlReport {
    dir: PathBuf,
    title: String,
    entries: Vec<Entry>,
}

impl HtmlReport {
    /// A report in `dir` (created if missing) titled `title`.
    pub fn create(dir: &Path, title: &str) -> Result<Self> {
        std::fs::create_dir_all(dir.join("images")).map_err(|e| Error::io(dir, e))?;
        Ok(Self { dir: dir.to_path_buf(), title: title.to_string(), entries: Vec::new() })
    }

    /// Adds `entry` with `images` (label, image), writing each image now under `images/`, named by
    /// the entry's number (never by a file's name, so no name needs escaping in a URL).
    pub fn add(&mut self, mut entry: Entry, images: &[(&str, &image::RgbaImage)]) -> Result<()> {
        let n = self.entries.len() + 1;
        for (k, (label, img)) in images.iter().enumerate() {
            let rel = format!("images/{n:04}-{k}.png");
            crate::io::save_png(&self.dir.join(&rel), &image::DynamicImage::ImageRgba8((*img).clone()))?;
            entry.images.push(((*label).to_string(), rel));
        }
        self.entries.push(entry);
        Ok(())
    }

    /// Writes `index.html`; returns its path.
    pub fn finish(self) -> Result<PathBuf> {
        let path = self.dir.join("index.html");
        let html = render(&self.title, &self.entries);
        crate::io::write_atomic(&path, |w| w.write_all(html.as_bytes()).map_err(|e| Error::io(&path, e)))?;
        Ok(path)
    }
}

/// `s` with the five characters HTML gives meaning replaced by entities, for text and attributes.
#[must_use]
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:1.5em;color:#222}\
h1{font-size:1.4em}table{border-collapse:collapse;margin:.5em 0 1.5em}\
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}\
.entry{border:1px solid #ccc;border-radius:6px;padding:.6em 1em;margin:1em 0}\
.entry.failed{border-color:#c33;background:#fff5f5}.verdict{font-weight:bold}\
.failed .verdict{color:#c33}figure{display:inline-block;margin:.3em .8em .3em 0;vertical-align:top}\
figure img{max-width:240px;max-height:240px;image-rendering:pixelated;border:1px solid #999}\
figcaption{font-size:.85em;color:#555}dl{display:grid;grid-template-columns:auto auto;gap:.1em 1em;\
width:max-content}dt{color:#555}dd{margin:0}";

fn render(title: &str, entries: &[Entry]) -> String {
    // Failures first, each group in the order added.
    let mut order: Vec<&Entry> = entries.iter().filter(|e| e.failed).collect();
    order.extend(entries.iter().filter(|e| !e.failed));
    let failed = entries.iter().filter(|e| e.failed).count();
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n", escape(title)));
    h.push_str(&format!(
        "<h1>{}</h1>\n<p id=\"summary\">{} compared: {} failed, {} not failed.</p>\n",
        escape(title),
        entries.len(),
        failed,
        entries.len() - failed
    ));
    h.push_str("<table>\n<tr><th>#</th><th>name</th><th>adapter</th><th>verdict</th></tr>\n");
    for (i, e) in order.iter().enumerate() {
        h.push_str(&format!(
            "<tr><td><a href=\"#e{}\">{}</a></td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            i + 1,
            i + 1,
            escape(&e.name),
            escape(&e.adapter),
            escape(&e.verdict)
        ));
    }
    h.push_str("</table>\n");
    for (i, e) in order.iter().enumerate() {
        let class = if e.failed { "entry failed" } else { "entry" };
        h.push_str(&format!(
            "<section class=\"{class}\" id=\"e{}\" data-failed=\"{}\">\n<h2>{} <small>{}</small></h2>\n",
            i + 1,
            e.failed,
            escape(&e.name),
            escape(&e.adapter)
        ));
        h.push_str(&format!("<p class=\"verdict\">{}</p>\n", escape(&e.verdict)));
        if !e.figures.is_empty() {
            h.push_str("<dl>\n");
            for (k, v) in &e.figures {
                h.push_str(&format!("<dt>{}</dt><dd>{}</dd>\n", escape(k), escape(v)));
            }
            h.push_str("</dl>\n");
        }
        for (label, rel) in &e.images {
            let (label, rel) = (escape(label), escape(rel));
            h.push_str(&format!(
                "<figure><a href=\"{rel}\"><img src=\"{rel}\" alt=\"{label}\"></a><figcaption>{label}</figcaption></figure>\n"
            ));
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_from_files_are_escaped() {
        assert_eq!(escape("<b>&\"x'.toml"), "&lt;b&gt;&amp;&quot;x&#39;.toml");
        let html = render("t", &[Entry::new("<b>&.toml", "a<script>", "FAIL", true).figure("max <", "9")]);
        assert!(
            !html.contains("<b>&") && !html.contains("a<script>") && html.contains("&lt;b&gt;&amp;.toml"),
            "{html}"
        );
    }

    #[test]
    fn failures_come_first_in_the_order_added() {
        let es = [
            Entry::new("a", "", "ok", false),
            Entry::new("b", "", "FAIL", true),
            Entry::new("c", "", "ok", false),
            Entry::new("d", "", "FAIL", true),
        ];
        let html = render("t", &es);
        let at = |n: &str| html.find(&format!("<h2>{n} ")).unwrap();
        assert!(at("b") < at("d") && at("d") < at("a") && at("a") < at("c"));
    }
}
