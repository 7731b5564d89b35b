//! File input and output: writes that never leave a half-written file, and reads bounded to
//! regular files of a known size.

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

/// Reads the file at `path` whole, refusing what is not a regular file (a directory, a FIFO, a
/// device such as `/dev/zero`) and a file larger than `max_bytes`.
///
/// The kind and size are checked before any byte is read, and again on the opened handle (the
/// path may have been swapped in between); the file is opened non-blocking, so a FIFO never
/// blocks, and at most `max_bytes + 1` bytes are read even from a file that grows. The refusals
/// are `InvalidInput` errors whose message names the kind or the size and the limit.
pub fn read_regular(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    check_regular(&std::fs::metadata(path)?, max_bytes)?;
    let file = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(path)?;
    let meta = file.metadata()?;
    check_regular(&meta, max_bytes)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        let reason = format!("the file grew past this reader's limit of {max_bytes} bytes while read");
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, reason));
    }
    Ok(bytes)
}

/// [`read_regular`] of a text file: bytes that are not UTF-8 are an `InvalidData` error.
pub fn read_regular_text(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    String::from_utf8(read_regular(path, max_bytes)?).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        std::io::Error::new(std::io::ErrorKind::InvalidData, format!("byte {at} is not UTF-8 text"))
    })
}

fn check_regular(meta: &std::fs::Metadata, max_bytes: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    let kind = if t.is_file() {
        return check_regular_size(meta.len(), max_bytes);
    } else if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    };
    Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("is {kind}, not a regular file")))
}

fn check_regular_size(len: u64, max_bytes: u64) -> std::io::Result<()> {
    if len <= max_bytes {
        return Ok(());
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("file size {len} bytes is over this reader's limit of {max_bytes} bytes"),
    ))
}

/// The first line of `bytes` (1-based number, length in bytes) longer than `max_len`, if any:
/// text readers refuse such a file before splitting it into lines.
pub fn first_long_line(bytes: &[u8], max_len: usize) -> Option<(usize, usize)> {
    bytes.split(|&b| b == b'\n').enumerate().find(|(_, l)| l.len() > max_len).map(|(i, l)| (i + 1, l.len()))
}

/// `text` quoted for an error message, cut to its first 32 characters: a message shows the
/// offending value without echoing a long stretch of someone else's file.
pub fn quote_short(text: &str) -> String {
    const SHOWN: usize = 32;
    match text.char_indices().nth(SHOWN) {
        None => format!("{text:?}"),
        Some((cut, _)) => format!("{:?}... ({} bytes)", &text[..cut], text.len()),
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn regress_read_regular_refuses_other_kinds_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_regular(dir.path(), 100).unwrap_err().to_string();
        assert!(e.contains("a directory"), "{e}");
        let e = read_regular(Path::new("/dev/zero"), 100).unwrap_err().to_string();
        assert!(e.contains("a character device"), "{e}");
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        // Opening a FIFO for reading without O_NONBLOCK would wait here for a writer.
        let e = read_regular(&fifo, 100).unwrap_err().to_string();
        assert!(e.contains("a FIFO"), "{e}");
    }

    #[test]
    fn regress_read_regular_bounds_size() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, [7u8; 101]).unwrap();
        let e = read_regular(&p, 100).unwrap_err().to_string();
        assert!(e.contains("file size 101 bytes") && e.contains("limit of 100 bytes"), "{e}");
        assert_eq!(read_regular(&p, 101).unwrap().len(), 101);
        std::fs::write(&p, [0xff, b'a']).unwrap();
        let e = read_regular_text(&p, 100).unwrap_err().to_string();
        assert!(e.contains("byte 0 is not UTF-8"), "{e}");
    }

    #[test]
    fn long_lines_and_quotes_are_bounded() {
        assert_eq!(first_long_line(b"ab\ncdef\ng", 3), Some((2, 4)));
        assert_eq!(first_long_line(b"ab\ncde\n", 3), None);
        assert_eq!(quote_short("x1"), "\"x1\"");
        let q = quote_short(&"a".repeat(5000));
        assert!(q.len() < 60 && q.contains("5000 bytes"), "{q}");
    }
}
