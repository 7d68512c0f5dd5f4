//! Atomic file writes: write a temporary file in the destination's folder, then rename it.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::ImageError;

/// Distinguishes temporary files written concurrently by one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary sibling of `path`: `.<name>.<pid>.<n>.tmp` in the same folder, so the final
/// `rename` never crosses a file system (and is atomic on POSIX).
fn temp_path(path: &Path) -> Result<PathBuf, ImageError> {
    let name = path.file_name().ok_or_else(|| ImageError::Io {
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id());
    Ok(path.with_file_name(tmp_name))
}

/// Writes a file atomically: `write` fills a temporary file next to `path`, which is flushed,
/// synced and renamed onto `path`. On any error the temporary file is removed and `path` is left
/// as it was (absent, or its old content).
///
/// `write` reports its own failures as [`ImageError`]s (it knows the format); I/O errors of the
/// temporary file itself are reported against `path`.
///
/// # Errors
/// [`ImageError::Io`] when the temporary file cannot be created, flushed or renamed, or whatever
/// `write` returns.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), ImageError>,
{
    let tmp = temp_path(path)?;
    let io_err = |source: io::Error| ImageError::Io {
        path: path.to_path_buf(),
        source,
    };
    let result = (|| {
        let file = File::create(&tmp).map_err(io_err)?;
        let mut writer = BufWriter::new(file);
        write(&mut writer)?;
        writer.flush().map_err(io_err)?;
        let file = writer.into_inner().map_err(|e| io_err(e.into_error()))?;
        // Step: make the bytes durable before the rename makes them visible.
        file.sync_all().map_err(io_err)?;
        drop(file);
        fs::rename(&tmp, path).map_err(io_err)
    })();
    if result.is_err() {
        // Best effort: the temporary file may not even exist (creation failed).
        let _ = fs::remove_file(&tmp);
    }
    result
}
