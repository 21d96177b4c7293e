//! Writing output files whole or not at all.
//!
//! Every file skyrast writes goes to a temporary file in the destination's folder first and is renamed
//! over the destination only once it is complete, so an error or a crash never leaves half a PNG.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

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
    // tempfile's error names its random file; the user needs the OS reason and the path they gave.
    let plain = |e: std::io::Error| e.raw_os_error().map_or(e, std::io::Error::from_raw_os_error);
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
