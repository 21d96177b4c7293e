//! Progress bars for long commands.

/// A progress bar on stderr that appears only once the work has taken more than a moment (and only
/// on a terminal, as indicatif decides).
pub(crate) struct Progress {
    pub(crate) bar: indicatif::ProgressBar,
    start: std::time::Instant,
}

impl Progress {
    pub(crate) fn new(len: u64, what: &'static str) -> Self {
        let bar = indicatif::ProgressBar::hidden();
        bar.set_length(len);
        bar.set_message(what);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {prefix} ({elapsed})")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        Self { bar, start: std::time::Instant::now() }
    }

    pub(crate) fn step(&self, done: &str) {
        if self.bar.is_hidden() && self.start.elapsed() > std::time::Duration::from_millis(300) {
            self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        self.bar.set_prefix(done.to_string());
        self.bar.inc(1);
    }

    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
