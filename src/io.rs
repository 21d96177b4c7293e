//! Writing output files whole or not at all.
//!
//! Every file skyrast writes goes to a temporary file in the destination's folder first and is renamed
//! over the destination only once it is complete, so an error or a crash never leaves half a PNG.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// The OS's own error inside `e`: tempfile wraps errors with the name of its random file, while the
/// user needs the reason and the path they gave (which the caller adds).
#[must_use]
pub fn os_error(e: std::io::Error) -> std::io::Error {
    let code = e.raw_os_error().or_else(|| {
        let inner = e.get_ref()?;
        let source = std::error::Error::source(inner)?;
        source.downcast_ref::<std::io::Error>()?.raw_os_error()
    });
    match code {
        Some(c) => std::io::Error::from_raw_os_error(c),
        // tempfile keeps the OS code out of reach: keep its kind, drop the temporary name.
        None if e.get_ref().is_some() => std::io::Error::from(e.kind()),
        None => e,
    }
}

/// Writes what `fill` produces to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".skyrast-").suffix(".tmp");
    // tempfile creates files readable by their owner only; an output image is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let plain = os_error;
    // A missing or unusable folder, in the OS's own words, before tempfile wraps them.
    std::fs::metadata(dir).map_err(|e| Error::io(path, e))?;
    let mut tmp = builder.tempfile_in(dir).map_err(|e| Error::io(path, plain(e)))?;
    {
        let mut buf = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut buf)?;
        buf.flush().map_err(|e| Error::io(path, e))?;
    }
    tmp.persist(path).map_err(|e| Error::io(path, plain(e.error)))?;
    Ok(())
}

/// Encodes `image` as PNG into `path` atomically.
pub fn save_png(path: &Path, image: &image::DynamicImage) -> Result<()> {
    write_atomic(path, |w| {
        let mut bytes = Vec::new();
        image
            .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
            .map_err(|e| Error::Image { path: path.to_path_buf(), message: e.to_string() })?;
        w.write_all(&bytes).map_err(|e| Error::io(path, e))
    })
}
