//! The HTML reports of `golden verify --html` and `check --html`, opened in a real browser: Debian's
//! Chromium, headless, driven through ChromeDriver's WebDriver protocol. Every image must load
//! (natural width > 0), failures must come first, names from files must stay text, and the page must
//! log no console error. Without Chromium the tests say they skipped, unless
//! `SKYRAST_REQUIRE_BROWSER=1` (CI, which installs it) makes that a failure.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use serde_json::{json, Value};

use super::harness::{skyrast_in, text};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

fn have_browser() -> bool {
    if Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists() {
        return true;
    }
    let why = format!("no {CHROMIUM} and {CHROMEDRIVER} (Debian packages chromium, chromium-driver)");
    assert!(
        std::env::var_os("SKYRAST_REQUIRE_BROWSER").is_none_or(|v| v != "1"),
        "SKYRAST_REQUIRE_BROWSER=1 but {why}"
    );
    eprintln!("skipped: {why}");
    false
}

/// One HTTP/1.1 request to the driver, its JSON answer's `value`.
fn call(port: u16, method: &str, path: &str, body: Option<Value>) -> Value {
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connect to chromedriver");
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // Read the head, then exactly Content-Length bytes: the driver may keep the connection open.
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let head_end = loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        let n = s.read(&mut chunk).unwrap();
        assert!(n > 0, "chromedriver closed the connection mid-answer");
        buf.extend_from_slice(&chunk[..n]);
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_ascii_lowercase();
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no Content-Length in {head}"));
    while buf.len() < head_end + length {
        let n = s.read(&mut chunk).unwrap();
        assert!(n > 0, "chromedriver closed the connection mid-answer");
        buf.extend_from_slice(&chunk[..n]);
    }
    let payload = String::from_utf8_lossy(&buf[head_end..head_end + length]).into_owned();
    let v: Value = serde_json::from_str(&payload).unwrap_or_else(|e| panic!("{e}: {payload}"));
    v["value"].clone()
}

/// A headless Chromium session, ended (and the driver stopped) on drop.
struct Browser {
    driver: Child,
    port: u16,
    session: String,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn start() -> Self {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let start = std::time::Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(start.elapsed().as_secs() < 30, "chromedriver did not start");
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let profile = tempfile::tempdir().unwrap();
        // The flags this machine's Chromium needs headless, as root, with no network.
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            &format!("--user-data-dir={}", profile.path().display()),
        ];
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
            "goog:loggingPrefs": {"browser": "ALL"}
        }}});
        let v = call(port, "POST", "/session", Some(caps));
        let session = v["sessionId"].as_str().unwrap_or_else(|| panic!("no session: {v}")).to_string();
        Self { driver, port, session, _profile: profile }
    }

    fn open(&self, file: &Path) {
        let url = format!("file://{}", std::fs::canonicalize(file).unwrap().display());
        call(self.port, "POST", &format!("/session/{}/url", self.session), Some(json!({"url": url})));
    }

    fn eval(&self, script: &str) -> Value {
        let body = json!({"script": script, "args": []});
        call(self.port, "POST", &format!("/session/{}/execute/sync", self.session), Some(body))
    }

    /// Console messages at level SEVERE (errors), ChromeDriver's log of the page.
    fn console_errors(&self) -> Vec<String> {
        let v = call(self.port, "POST", &format!("/session/{}/se/log", self.session), Some(json!({"type": "browser"})));
        v.as_array()
            .map(|a| a.iter().filter(|e| e["level"] == "SEVERE").map(|e| e["message"].to_string()).collect())
            .unwrap_or_default()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = std::panic::catch_unwind(|| call(self.port, "DELETE", &format!("/session/{}", self.session), None));
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// What the page shows, as the browser sees it once every image has settled.
fn inspect(browser: &Browser, index: &Path) -> Value {
    browser.open(index);
    // Wait for every image to finish loading (or failing) before reading it.
    let start = std::time::Instant::now();
    while browser.eval("return [...document.images].every(i => i.complete);") != json!(true) {
        assert!(start.elapsed().as_secs() < 30, "images still loading");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    browser.eval(
        "return {
            images: [...document.images].map(i => [i.getAttribute('src'), i.naturalWidth]),
            links: [...document.querySelectorAll('figure a')].map(a => a.getAttribute('href')),
            failed: [...document.querySelectorAll('section')].map(s => s.dataset.failed === 'true'),
            names: [...document.querySelectorAll('section h2')].map(h => h.firstChild.textContent.trim()),
            markup_in_names: document.querySelectorAll('section h2 b, section h2 script').length,
        };",
    )
}

fn assert_page_is_sound(browser: &Browser, index: &Path, images: usize) -> Value {
    let page = inspect(browser, index);
    let imgs = page["images"].as_array().unwrap();
    assert_eq!(imgs.len(), images, "{page}");
    for img in imgs {
        assert!(img[1].as_u64().unwrap() > 0, "image {} did not load", img[0]);
        // Relative links only, inside the report folder: the folder can be archived and moved.
        let src = img[0].as_str().unwrap();
        assert!(!src.contains(':') && !src.starts_with('/') && !src.contains(".."), "{src}");
    }
    assert_eq!(
        page["links"],
        json!(imgs.iter().map(|i| i[0].clone()).collect::<Vec<_>>()),
        "thumbnails open the image"
    );
    let failed: Vec<bool> = page["failed"].as_array().unwrap().iter().map(|v| v.as_bool().unwrap()).collect();
    assert!(failed.windows(2).all(|w| w[0] >= w[1]), "failures first: {failed:?}");
    assert_eq!(page["markup_in_names"], json!(0), "a name from a file became markup");
    let errors = browser.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
    page
}

#[test]
fn golden_verify_html_report_loads_in_a_browser() {
    if !have_browser() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let scene = "[output]\nwidth = 24\nheight = 16\n[sky]\nprocedural = \"debug\"\nsize = 8\n";
    for name in ["a_pass", "<b>&", "z_fail"] {
        std::fs::write(scenes.join(format!("{name}.toml")), scene).unwrap();
    }
    let o = skyrast_in(dir.path(), &["golden", "bless", "scenes"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // One golden that no longer matches its scene.
    std::fs::write(scenes.join("z_fail.toml"), scene.replace("debug", "daylight")).unwrap();
    let o = skyrast_in(dir.path(), &["golden", "verify", "scenes", "--html", "report", "--failures", "fails"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("report/index.html"), "{}", text(&o.stdout));
    let browser = Browser::start();
    // Expected, actual and difference for each of the three scenes.
    let page = assert_page_is_sound(&browser, &dir.path().join("report/index.html"), 9);
    assert_eq!(page["names"], json!(["z_fail.toml", "<b>&.toml", "a_pass.toml"]));
    assert_eq!(page["failed"], json!([true, false, false]));
    // Moved elsewhere, the folder still shows every image.
    std::fs::rename(dir.path().join("report"), dir.path().join("moved")).unwrap();
    assert_page_is_sound(&browser, &dir.path().join("moved/index.html"), 9);
}

#[test]
fn check_html_report_loads_in_a_browser() {
    if !have_browser() || !super::check::have_vulkan() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let scenes = [golden.join("sky/corner.toml"), golden.join("passes/transparent.toml")];
    let mut args = vec!["check".to_string()];
    args.extend(scenes.iter().map(|p| p.display().to_string()));
    args.extend(["--backend", "vulkan", "--verdict", "spec", "--html", "report"].map(String::from));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = skyrast_in(dir.path(), &args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let browser = Browser::start();
    // The oracle's image, the GPU's, the heat map and the spec verdict's mask for each scene.
    let page = assert_page_is_sound(&browser, &dir.path().join("report/index.html"), 8);
    assert_eq!(page["failed"], json!([false, false]));
}
