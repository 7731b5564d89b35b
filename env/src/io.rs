//! File output that never leaves a half-written file, and format-version checks.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`, so readers
/// see either the old file or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = temp_sibling(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A hidden temporary name in the same directory as `path` (same file system, so rename is atomic).
pub fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes a directory atomically: `fill` populates a temporary sibling directory, which is
/// renamed to `dir` only when `fill` succeeds. An existing `dir` is replaced.
pub fn write_dir_atomic<E>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
    io_err: impl Fn(std::io::Error) -> E,
) -> Result<(), E> {
    let tmp = temp_sibling(dir);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(&io_err)?;
    }
    std::fs::create_dir_all(&tmp).map_err(&io_err)?;
    match fill(&tmp) {
        Ok(()) => {
            if dir.exists() {
                std::fs::remove_dir_all(dir).map_err(&io_err)?;
            }
            std::fs::rename(&tmp, dir).map_err(&io_err)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            Err(e)
        }
    }
}
