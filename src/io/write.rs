//! Writing output files whole or not at all, without destroying what the path names.
//!
//! A regular file (or a name that does not exist yet) is written to a temporary file in the same
//! folder and renamed over the destination only once complete, so an error, a crash or a signal never
//! leaves half a PNG. A symbolic link is followed and the file it points at is replaced, never the link.
//! A device, FIFO or socket (`/dev/null`, `/dev/stdout`, a pipe) is written in place, and its write
//! errors are reported (`/dev/full` fails, it does not succeed silently). Several files that belong
//! together (a cube map's six faces) are all written beside the old ones before any is renamed.
//! Temporaries in flight are listed, so a signal handler can remove them
//! ([`remove_temporaries_before_exit`]); docs/DESIGN.md §10.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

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

/// Temporary files and folders being written now.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes every temporary file or folder an atomic write has in flight, and keeps any more from
/// being listed: for a SIGINT or SIGTERM handler that exits right after. The skyrast binary installs
/// such a handler; a program using the library can call this from its own.
pub fn remove_temporaries_before_exit() {
    let mut list = pending();
    for p in list.drain(..) {
        let _ = std::fs::remove_file(&p).or_else(|_| std::fs::remove_dir_all(&p));
    }
    // Held until the process ends: a write that starts now blocks instead of leaving a new file.
    std::mem::forget(list);
}

/// A temporary path listed in [`PENDING`] while it exists.
pub(crate) struct Listed(PathBuf);

impl Listed {
    /// Creates the temporary with `create` while holding the list, so a signal cannot fall between
    /// creating it and listing it.
    pub(crate) fn create<T>(
        create: impl FnOnce() -> std::io::Result<T>,
        path_of: impl Fn(&T) -> PathBuf,
    ) -> std::io::Result<(T, Self)> {
        let mut list = pending();
        let t = create()?;
        let p = path_of(&t);
        list.push(p.clone());
        Ok((t, Listed(p)))
    }
}

impl Drop for Listed {
    fn drop(&mut self) {
        let mut list = pending();
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

/// Where an output path really leads.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Destination {
    /// A regular file, or nothing yet: replaced by renaming a complete temporary over it.
    Replace(PathBuf),
    /// A device, FIFO or socket: written in place.
    InPlace(PathBuf),
}

/// Follows symbolic links from `path` (relative targets from the link's folder) to what they name.
pub(crate) fn destination(path: &Path) -> Result<Destination> {
    let mut p = path.to_path_buf();
    // Linux's own limit on links followed in one lookup.
    for _ in 0..40 {
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Destination::Replace(p)),
            Err(e) => return Err(Error::io(path, e)),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let target = std::fs::read_link(&p).map_err(|e| Error::io(path, e))?;
            p = match p.parent() {
                Some(dir) if target.is_relative() => dir.join(target),
                _ => target,
            };
        } else if kind.is_dir() {
            return Err(Error::Input { path: path.to_path_buf(), message: "is a folder, not a file to write".into() });
        } else if kind.is_file() {
            return Ok(Destination::Replace(p));
        } else {
            return Ok(Destination::InPlace(p));
        }
    }
    Err(Error::Input { path: path.to_path_buf(), message: "too many levels of symbolic links".into() })
}

/// True when the output `path` would write over `input` (the same file, through any link or name).
#[must_use]
pub fn same_file(path: &Path, input: &Path) -> bool {
    let (Ok(a), Ok(b)) = (std::fs::metadata(path), std::fs::metadata(input)) else { return false };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        a.dev() == b.dev() && a.ino() == b.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (a, b);
        matches!((std::fs::canonicalize(path), std::fs::canonicalize(input)), (Ok(x), Ok(y)) if x == y)
    }
}

/// Refuses an output that is one of the run's inputs (exit 2): writing it would destroy the input.
pub fn check_not_input(output: &Path, inputs: &[PathBuf]) -> Result<()> {
    match inputs.iter().find(|i| same_file(output, i)) {
        Some(input) => Err(Error::Input {
            path: output.to_path_buf(),
            message: format!("is an input of this run ({}); choose another output", input.display()),
        }),
        None => Ok(()),
    }
}

/// Checks that `path` may receive a file of `format` (exit 2 otherwise): a regular destination's
/// extension must be the format's (`.png`), while a device or pipe (`/dev/null`) takes any bytes.
pub fn check_output_extension(path: &Path, extensions: &[&str], format: &str) -> Result<()> {
    if let Destination::InPlace(_) = destination(path)? {
        return Ok(());
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        return Ok(());
    }
    let want = extensions.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(" or ");
    Err(Error::Input {
        path: path.to_path_buf(),
        message: format!("the output is written as {format}; name it with the extension {want}"),
    })
}

fn temp_builder(keep_mode_of: Option<&Path>) -> tempfile::Builder<'static, 'static> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(".skyrast-").suffix(".tmp");
    // tempfile creates files readable by their owner only; an output image is an ordinary file, and a
    // file replaced keeps its own permissions.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = keep_mode_of.and_then(|p| std::fs::metadata(p).ok()).map_or(0o644, |m| m.permissions().mode());
        builder.permissions(std::fs::Permissions::from_mode(mode & 0o7777));
    }
    #[cfg(not(unix))]
    let _ = keep_mode_of;
    builder
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A complete temporary beside its destination, renamed over it by [`Staged::commit`].
struct Staged {
    file: tempfile::NamedTempFile,
    target: PathBuf,
    given: PathBuf,
    _listed: Listed,
}

impl Staged {
    fn commit(self) -> Result<()> {
        let Staged { file, target, given, _listed } = self;
        file.persist(&target).map_err(|e| Error::io(&given, os_error(e.error)))?;
        Ok(())
    }
}

/// Writes `bytes` to the destination of `given`: in place for devices and pipes (then `None`), or
/// to a complete temporary beside a regular destination, returned for renaming.
fn stage(given: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<Option<Staged>> {
    let target = match destination(given)? {
        Destination::InPlace(p) => {
            let mut f = std::fs::OpenOptions::new().write(true).open(&p).map_err(|e| Error::io(given, e))?;
            let mut buf = std::io::BufWriter::new(&mut f);
            fill(&mut buf)?;
            buf.flush().map_err(|e| Error::io(given, e))?;
            return Ok(None);
        }
        Destination::Replace(p) => p,
    };
    let dir = folder_of(&target);
    // A missing or unusable folder, in the OS's own words, before tempfile wraps them.
    std::fs::metadata(dir).map_err(|e| Error::io(given, e))?;
    let builder = temp_builder(Some(&target));
    let (mut file, listed) = Listed::create(|| builder.tempfile_in(dir), |f| f.path().to_path_buf())
        .map_err(|e| Error::io(given, os_error(e)))?;
    {
        let mut buf = std::io::BufWriter::new(file.as_file_mut());
        fill(&mut buf)?;
        buf.flush().map_err(|e| Error::io(given, e))?;
    }
    Ok(Some(Staged { file, target, given: given.to_path_buf(), _listed: listed }))
}

/// Writes what `fill` produces to `path` whole or not at all (see the module docs).
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    match stage(path, fill)? {
        Some(staged) => staged.commit(),
        None => Ok(()),
    }
}

/// Writes several files that belong together: every one is complete beside its destination before
/// the first is renamed into place, so a full disk or an error leaves all the old files as they were.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        staged.push(stage(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, e)))?);
    }
    for s in staged.into_iter().flatten() {
        s.commit()?;
    }
    Ok(())
}

/// Creates a listed temporary folder beside `dir` (for a folder that appears complete or not at all).
pub(crate) fn temp_dir_beside(dir: &Path) -> Result<(tempfile::TempDir, Listed)> {
    let parent = folder_of(dir);
    std::fs::metadata(parent).map_err(|e| Error::io(dir, e))?;
    Listed::create(
        || tempfile::Builder::new().prefix(".skyrast-").suffix(".tmp").tempdir_in(parent),
        |t| t.path().to_path_buf(),
    )
    .map_err(|e| Error::io(dir, os_error(e)))
}

/// Encodes `image` as PNG into `path` whole or not at all, streaming into the temporary (a large
/// frame's encode takes seconds: a signal then removes the temporary, the old file stays). A failure to
/// write is [`Error::Io`], any other encoder failure [`Error::Encode`].
pub fn save_png(path: &Path, image: &image::DynamicImage) -> Result<()> {
    write_atomic(path, |w| {
        image.write_with_encoder(image::codecs::png::PngEncoder::new(w)).map_err(|e| match e {
            image::ImageError::IoError(e) => Error::io(path, e),
            other => Error::Encode { path: path.to_path_buf(), message: other.to_string() },
        })
    })
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn links_are_followed_to_the_file_they_name() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.png");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink("real.png", dir.path().join("link.png")).unwrap();
        write_atomic(&dir.path().join("link.png"), |w| w.write_all(b"new").map_err(|e| Error::io(&real, e))).unwrap();
        assert!(std::fs::symlink_metadata(dir.path().join("link.png")).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
    }

    #[test]
    fn devices_are_written_in_place_and_their_errors_reported() {
        assert_eq!(destination(Path::new("/dev/null")).unwrap(), Destination::InPlace("/dev/null".into()));
        write_atomic(Path::new("/dev/null"), |w| w.write_all(b"x").map_err(|e| Error::io(Path::new("n"), e))).unwrap();
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
        if Path::new("/dev/full").exists() {
            let e = write_atomic(Path::new("/dev/full"), |w| {
                w.write_all(&[0; 1 << 16]).map_err(|e| Error::io(Path::new("/dev/full"), e))
            })
            .unwrap_err();
            assert!(matches!(e, Error::Io { .. }), "{e}");
        }
    }

    #[test]
    fn a_group_of_files_is_replaced_only_when_every_one_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::write(&a, b"old a").unwrap();
        // The second destination is a folder: nothing may change, the first file included.
        std::fs::create_dir(&b).unwrap();
        assert!(write_all_atomic(&[(a.clone(), b"new a".to_vec()), (b, b"new b".to_vec())]).is_err());
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 2, "a temporary was left: {names:?}");
    }

    #[test]
    fn an_output_that_is_an_input_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scene.toml");
        std::fs::write(&input, b"").unwrap();
        std::os::unix::fs::symlink(&input, dir.path().join("alias")).unwrap();
        assert!(check_not_input(&dir.path().join("alias"), std::slice::from_ref(&input)).is_err());
        assert!(check_not_input(&dir.path().join("other.png"), &[input]).is_ok());
    }

    #[test]
    fn extensions_must_name_the_format_written_except_on_devices() {
        assert!(check_output_extension(Path::new("x.PNG"), &["png"], "PNG").is_ok());
        let e = check_output_extension(Path::new("x.txt"), &["png"], "PNG").unwrap_err().to_string();
        assert!(e.contains("x.txt") && e.contains(".png"), "{e}");
        assert!(check_output_extension(Path::new("/dev/null"), &["png"], "PNG").is_ok());
    }
}
