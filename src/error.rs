//! The crate's one error type.
//!
//! Every variant that comes from an input names the file it came from, so a user who sees the message
//! knows what to fix without a backtrace. Input errors map to exit code 2 in the CLI
//! ([`Error::is_input_error`]); the rest (writing output, internal failures) to 1.

use std::path::{Path, PathBuf};

/// Everything that can go wrong in skyrast. New kinds of failure may be added, so match it with a
/// wildcard arm (or use [`Error::is_input_error`] and the message).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// An input file could not be read: absent, not permitted, a symlink loop, a name too long...
    /// Always the user's input (exit 2), whatever the operating system's reason.
    #[error("{}: cannot read: {source}", path.display())]
    Unreadable {
        /// The file or folder the run was given.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// An image file exists but could not be decoded.
    #[error("{}: cannot decode image: {message}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong with it, naming the key or value where there is one.
        message: String,
    },
    /// An output image could not be encoded (exit 1: the input was fine).
    #[error("{}: cannot encode image: {message}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
    /// A run would need more memory than its budget (see the `limits` module): refused before allocating.
    #[error(
        "{}: needs about {} (largest: {largest}), over the memory budget of {}; raise it with --max-memory \
         (RasterConfig::max_memory)",
        path.display(), format_bytes(*needed), format_bytes(*budget)
    )]
    OverBudget {
        /// The scene or input the run is for.
        path: PathBuf,
        /// The estimate, in bytes.
        needed: u64,
        /// The budget, in bytes.
        budget: u64,
        /// The largest item of the estimate and its size.
        largest: String,
    },
    /// The allocator refused a buffer within the budget (the machine has less free memory).
    #[error("out of memory: cannot allocate {} for {what}", format_bytes(*bytes))]
    OutOfMemory {
        /// What the buffer was for.
        what: String,
        /// Its size in bytes.
        bytes: u64,
    },
    /// A cube map's faces or layout image are inconsistent.
    #[error("{}: {message}", path.display())]
    Cube {
        /// The face, layout image or output that is wrong.
        path: PathBuf,
        /// What is wrong with it, naming the key or value where there is one.
        message: String,
    },
    /// A scene file is malformed; the message carries the line where the parser knows it.
    #[error("{}: {message}", path.display())]
    Scene {
        /// The scene file (or `<scene built in code>`).
        path: PathBuf,
        /// The 1-based line the problem is on, where the parser knows it (syntax, unknown keys,
        /// values of the wrong type).
        line: Option<usize>,
        /// The table and key the problem is in, as the message names them (`[output] width`,
        /// `[[object]] #2 uv_scale`, `[sky]`), where there is one.
        key: Option<String>,
        /// What is wrong with it, naming the key or value where there is one.
        message: String,
    },
    /// Any other problem with an input file (images that cannot be compared, ...).
    #[error("{}: {message}", path.display())]
    Input {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it, naming the key or value where there is one.
        message: String,
    },
    /// An argument or parameter is out of its range (tile size, thread count, target size...).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// No GPU adapter or device, or a driver error.
    #[error("gpu: {0}")]
    Gpu(String),
    /// A scene needs something this adapter (or the GPU path) does not have: `skyrast check` skips it.
    #[error("gpu: {0}")]
    GpuUnsupported(String),
    /// Anything else that is not the user's input (thread pool creation...).
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// True when the error is the user's input (exit code 2), false for failures of the environment.
    #[must_use]
    pub fn is_input_error(&self) -> bool {
        match self {
            // The file given is absent, not a file (or not a folder) as needed, or not text.
            Error::Io { source, .. } => matches!(
                source.kind(),
                std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::InvalidData
                    | std::io::ErrorKind::IsADirectory
                    | std::io::ErrorKind::NotADirectory
            ),
            Error::Unreadable { .. }
            | Error::OverBudget { .. }
            | Error::Image { .. }
            | Error::Cube { .. }
            | Error::Scene { .. }
            | Error::Input { .. }
            | Error::InvalidArgument(_) => true,
            Error::Encode { .. }
            | Error::OutOfMemory { .. }
            | Error::Internal(_)
            | Error::Gpu(_)
            | Error::GpuUnsupported(_) => false,
        }
    }

    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), source }
    }

    /// An input that cannot be read (exit 2).
    pub(crate) fn unreadable(path: &Path, source: std::io::Error) -> Self {
        Error::Unreadable { path: path.to_path_buf(), source }
    }

    pub(crate) fn cube(path: &Path, message: impl Into<String>) -> Self {
        Error::Cube { path: path.to_path_buf(), message: message.into() }
    }

    pub(crate) fn scene(path: &Path, message: impl Into<String>) -> Self {
        Error::Scene { path: path.to_path_buf(), line: None, key: None, message: message.into() }
    }

    /// The same error with its table and key recorded (scene errors only; the message is unchanged).
    #[must_use]
    pub(crate) fn with_key(mut self, table_key: impl Into<String>) -> Self {
        if let Error::Scene { key, .. } = &mut self {
            *key = Some(table_key.into());
        }
        self
    }
}

/// `bytes` for people: `6.3 GiB`, `512.0 MiB`, `900 B`.
#[must_use]
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut v = bytes as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
