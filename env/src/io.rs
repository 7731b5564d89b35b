//! File input and output: writes that never leave a half-written file nor delete what they did
//! not write, reads bounded to regular files of a known size, names that are safe to become file
//! names, and paths that stay inside their folder.

use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// The file that marks a folder as an output of r2s2r, and of which verb: such a folder may be
/// replaced by a later run of the same verb; any other non-empty folder is left alone.
pub const OUTPUT_MARKER: &str = ".r2s2r-output";

/// The longest name accepted where a name becomes a file name (Linux allows 255 bytes per
/// component; this leaves room for the suffixes added to it, such as `.parts.ply`).
pub const MAX_NAME_LEN: usize = 128;

/// Why an output could not be written where it was asked for.
#[derive(thiserror::Error, Debug)]
pub enum OutputError {
    /// The folder holds files that r2s2r did not write.
    #[error(
        "{path}: not replaced: the folder holds {count} entries that r2s2r did not write (such as {first:?}); \
         choose a new or empty folder, or pass --overwrite to replace it"
    )]
    NotOurs {
        /// The folder.
        path: PathBuf,
        /// How many entries it holds.
        count: usize,
        /// One of them.
        first: String,
    },
    /// The folder is the output of another verb.
    #[error(
        "{path}: not replaced: it was written by `{found}`, not `{verb}`; choose another folder, or pass --overwrite"
    )]
    OtherVerb {
        /// The folder.
        path: PathBuf,
        /// The verb writing now.
        verb: String,
        /// The verb its marker names.
        found: String,
    },
    /// The output would replace one of the run's inputs.
    #[error("{out}: not written: replacing it would destroy the input {input}; choose another output")]
    IsInput {
        /// The output asked for.
        out: PathBuf,
        /// The input it holds or is.
        input: PathBuf,
    },
    /// The output path exists and is not a folder.
    #[error("{path}: not replaced: it exists and is not a folder")]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
    /// The file system refused.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

fn io_at(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io { path: path.to_path_buf(), source }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`, so readers
/// see either the old file or the whole new one. Temporaries that killed runs left beside
/// `path` are removed first.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    remove_stale_temporaries(path);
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
    sibling(path, "tmp", std::process::id())
}

fn sibling(path: &Path, kind: &str, pid: u32) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{kind}-{pid}"))
}

/// Removes the temporaries (`.NAME.tmp-PID`, `.NAME.old-PID`) that runs no longer alive left
/// beside `path`; those of live processes, and anything else, are kept.
pub fn remove_stale_temporaries(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else { return };
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else { continue };
        let pid = rest.strip_prefix("tmp-").or_else(|| rest.strip_prefix("old-")).and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !process_alive(pid)
        {
            let p = e.path();
            let _ = if p.is_dir() && !p.is_symlink() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
        }
    }
}

fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else { return false };
    // Signal 0 checks only that the process exists; EPERM means it exists under another user.
    // SAFETY: kill with signal 0 sends nothing; it only reads the process table.
    unsafe { libc::kill(pid, 0) == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM) }
}

/// A folder that a verb writes whole: where it goes, what may be replaced there, and which
/// inputs it must not destroy.
#[derive(Clone, Debug)]
pub struct OutputDir {
    /// The folder to write.
    pub path: PathBuf,
    /// The verb writing it, recorded in its [`OUTPUT_MARKER`] (`scenes generate`, say).
    pub verb: String,
    /// Replace a non-empty folder that is not an earlier output of `verb`.
    pub overwrite: bool,
    /// Files and folders the run reads, which the output must neither be nor contain.
    pub inputs: Vec<PathBuf>,
}

impl OutputDir {
    /// The output folder `path` of `verb`, replacing only earlier outputs of `verb`.
    pub fn new(path: impl Into<PathBuf>, verb: impl Into<String>) -> Self {
        OutputDir { path: path.into(), verb: verb.into(), overwrite: false, inputs: Vec::new() }
    }

    /// The same, with `overwrite` set.
    pub fn overwrite(mut self, overwrite: bool) -> Self {
        self.overwrite = overwrite;
        self
    }

    /// The same, with `input` added to what the output must not destroy.
    pub fn input(mut self, input: impl Into<PathBuf>) -> Self {
        self.inputs.push(input.into());
        self
    }

    /// Checks, before any work, that the folder may be written: it is new, empty, an earlier
    /// output of the same verb, or `overwrite` is set; and it neither is nor holds an input.
    pub fn check(&self) -> Result<(), OutputError> {
        refuse_inputs(&self.path, &self.inputs)?;
        let out = absolute(&self.path);
        let Ok(meta) = std::fs::symlink_metadata(&out) else { return Ok(()) };
        if !meta.is_dir() {
            return Err(OutputError::NotAFolder { path: self.path.clone() });
        }
        let mut entries: Vec<String> = std::fs::read_dir(&out)
            .map_err(io_at(&self.path))?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        if entries.is_empty() || self.overwrite {
            return Ok(());
        }
        match read_marker(&out.join(OUTPUT_MARKER)) {
            Some(found) if found == self.verb => Ok(()),
            Some(found) => Err(OutputError::OtherVerb { path: self.path.clone(), verb: self.verb.clone(), found }),
            None => {
                entries.sort();
                Err(OutputError::NotOurs { path: self.path.clone(), count: entries.len(), first: entries[0].clone() })
            }
        }
    }

    /// Writes the folder: [`check`](Self::check)s it, lets `fill` populate a temporary sibling,
    /// marks it, and swaps it in, so that a kill at any point leaves the old folder or the new
    /// one, never neither. The old one is deleted only after the swap.
    pub fn write<E: From<OutputError>>(&self, fill: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
        self.check()?;
        let out = absolute(&self.path);
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(io_at(parent))?;
        }
        remove_stale_temporaries(&out);
        let tmp = temp_sibling(&out);
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io_at(&tmp))?;
        }
        std::fs::create_dir_all(&tmp).map_err(io_at(&tmp))?;
        let filled = fill(&tmp).and_then(|()| {
            let marker = serde_json::json!({ "verb": self.verb, "written_by": "r2s2r" });
            std::fs::write(tmp.join(OUTPUT_MARKER), format!("{marker}\n")).map_err(|e| io_at(&tmp)(e).into())
        });
        if let Err(e) = filled {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
        swap_in(&tmp, &out).map_err(|e| {
            let _ = std::fs::remove_dir_all(&tmp);
            E::from(io_at(&self.path)(e))
        })
    }
}

/// Refuses an output `out` (a file or a folder) that is one of `inputs` or holds one: writing
/// it would destroy what the run reads.
pub fn refuse_inputs<P: AsRef<Path>>(out: &Path, inputs: &[P]) -> Result<(), OutputError> {
    let target = absolute(out);
    for input in inputs {
        let input = absolute(input.as_ref());
        if input.starts_with(&target) {
            return Err(OutputError::IsInput { out: out.to_path_buf(), input });
        }
    }
    Ok(())
}

/// Renames `tmp` to `out`; an existing `out` is exchanged with `tmp` atomically (Linux) or moved
/// aside first, and deleted once the new folder is in place.
fn swap_in(tmp: &Path, out: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(out).is_err() {
        return std::fs::rename(tmp, out);
    }
    if exchange(tmp, out)? {
        // `tmp` now holds the old folder.
        return std::fs::remove_dir_all(tmp);
    }
    let old = sibling(out, "old", std::process::id());
    std::fs::rename(out, &old)?;
    if let Err(e) = std::fs::rename(tmp, out) {
        let _ = std::fs::rename(&old, out);
        return Err(e);
    }
    std::fs::remove_dir_all(&old)
}

/// Exchanges two paths in one step; `Ok(false)` where the system cannot.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::os::unix::ffi::OsStrExt;
    let ca = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let cb = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both are NUL-terminated paths that live across the call.
    let rc =
        unsafe { libc::renameat2(libc::AT_FDCWD, ca.as_ptr(), libc::AT_FDCWD, cb.as_ptr(), libc::RENAME_EXCHANGE) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    // File systems without the exchange flag answer EINVAL; old kernels ENOSYS.
    match e.raw_os_error() {
        Some(libc::EINVAL) | Some(libc::ENOSYS) => Ok(false),
        _ => Err(e),
    }
}

/// Exchanges two paths in one step; `Ok(false)` where the system cannot.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<bool> {
    Ok(false)
}

fn read_marker(path: &Path) -> Option<String> {
    let meta = std::fs::symlink_metadata(path).ok()?;
    if !meta.is_file() || meta.len() > 4096 {
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).ok()?).ok()?;
    v.get("verb")?.as_str().map(str::to_string)
}

/// `path` made absolute against the current folder and with `.` and `..` resolved by name, so
/// that `--out .` and `--out ../x` name the folder they mean.
pub fn absolute(path: &Path) -> PathBuf {
    let joined =
        if path.is_absolute() { path.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(path) };
    // Resolve symbolic links where the path exists, so that two names of one folder compare equal.
    if let Ok(real) = joined.canonicalize() {
        return real;
    }
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Checks that `name` can become a file name: 1 to [`MAX_NAME_LEN`] characters of ASCII letters,
/// digits, `_`, `-` and `.`, not starting with `.`: no separator, no `..`, no hidden file.
/// The reason is returned for the caller to put beside its file and field.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() || name.len() > MAX_NAME_LEN {
        return Err(format!("{} must be 1 to {MAX_NAME_LEN} characters", quote_short(name)));
    }
    if name.starts_with('.') {
        return Err(format!("{} must not start with '.'", quote_short(name)));
    }
    if let Some(c) = name.chars().find(|&c| !is_name_char(c)) {
        return Err(format!(
            "{} holds {c:?}: a name becomes a file name, so only letters, digits, '_', '-' and '.' are allowed",
            quote_short(name)
        ));
    }
    Ok(())
}

/// Whether `c` may stand in a name that becomes a file name (see [`check_name`]).
pub fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')
}

/// The environment variable naming further folders (separated by `:`) that the files a scene,
/// replica or object file references may lie in, beside the file's own folder.
pub const ALLOW_PATHS_VAR: &str = "R2S2R_ALLOW_PATHS";

/// Resolves `reference`, a path written inside the file `file`, against `file`'s folder, and
/// refuses it unless it stays inside that folder (or one named in [`ALLOW_PATHS_VAR`]), so that
/// a file from elsewhere cannot make r2s2r read (and quote) a foreign file. The reason is
/// returned for the caller to put beside its file and field; it never holds the target's content.
pub fn resolve_inside(file: &Path, reference: &str) -> Result<PathBuf, String> {
    let base = file.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let joined = base.join(reference);
    let target = absolute(&joined);
    let mut allowed = vec![absolute(base)];
    if let Some(extra) = std::env::var_os(ALLOW_PATHS_VAR) {
        allowed.extend(std::env::split_paths(&extra).filter(|p| !p.as_os_str().is_empty()).map(|p| absolute(&p)));
    }
    if allowed.iter().any(|a| target.starts_with(a)) {
        Ok(joined)
    } else {
        Err(format!(
            "{reference:?} lies outside the folder {} of the file that names it; move it there, or name its \
             folder in {ALLOW_PATHS_VAR}",
            absolute(base).display()
        ))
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
mod tests {
    use super::*;

    #[derive(Debug)]
    struct E(#[allow(dead_code)] String);
    impl From<OutputError> for E {
        fn from(e: OutputError) -> Self {
            E(e.to_string())
        }
    }

    fn fill_with(name: &'static str) -> impl FnOnce(&Path) -> Result<(), E> {
        move |d: &Path| std::fs::write(d.join(name), b"x").map_err(|e| E(e.to_string()))
    }

    #[test]
    fn regress_out_keeps_a_users_file() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("keep");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("important.txt"), b"precious").unwrap();
        let err = OutputDir::new(&out, "scenes generate").write(fill_with("a.json")).unwrap_err();
        assert!(err.0.contains("important.txt") && err.0.contains("--overwrite"), "{}", err.0);
        assert_eq!(std::fs::read(out.join("important.txt")).unwrap(), b"precious");
        assert!(!out.join("a.json").exists());
        let leftovers: Vec<_> = std::fs::read_dir(t.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(leftovers.len(), 1, "{leftovers:?}");
    }

    #[test]
    fn an_earlier_output_of_the_same_verb_is_replaced_and_others_are_not() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("o");
        OutputDir::new(&out, "scenes generate").write(fill_with("a.json")).unwrap();
        assert!(out.join(OUTPUT_MARKER).is_file());
        OutputDir::new(&out, "scenes generate").write(fill_with("b.json")).unwrap();
        assert!(out.join("b.json").exists() && !out.join("a.json").exists());
        let err = OutputDir::new(&out, "scenes rearrange").write(fill_with("c.json")).unwrap_err();
        assert!(err.0.contains("scenes generate"), "{}", err.0);
        OutputDir::new(&out, "scenes rearrange").overwrite(true).write(fill_with("c.json")).unwrap();
        assert!(out.join("c.json").exists() && !out.join("b.json").exists());
        let names: Vec<_> = std::fs::read_dir(t.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("o")], "no temporaries left");
    }

    #[test]
    fn regress_out_that_is_an_input_is_refused() {
        let t = tempfile::tempdir().unwrap();
        let src = t.path().join("src");
        std::fs::create_dir(&src).unwrap();
        std::fs::write(src.join("s.json"), b"{}").unwrap();
        for out in [src.clone(), t.path().to_path_buf(), src.join(".")] {
            let err = OutputDir::new(&out, "v").overwrite(true).input(&src).write(fill_with("x")).unwrap_err();
            assert!(err.0.contains("destroy the input"), "{}", err.0);
        }
        assert!(src.join("s.json").exists());
    }

    #[test]
    fn a_failed_fill_leaves_the_old_folder_and_no_temporary() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("o");
        OutputDir::new(&out, "v").write(fill_with("a")).unwrap();
        let err = OutputDir::new(&out, "v").write(|_: &Path| Err::<(), E>(E("no".into())));
        assert!(err.is_err());
        assert!(out.join("a").exists());
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 1);
    }

    #[test]
    fn stale_temporaries_of_dead_runs_are_removed() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("o");
        // PIDs above the kernel's maximum (2^22) belong to no process.
        let stale = t.path().join(".o.tmp-99999999");
        std::fs::create_dir(&stale).unwrap();
        let other = t.path().join(".other.tmp-99999999");
        std::fs::create_dir(&other).unwrap();
        OutputDir::new(&out, "v").write(fill_with("a")).unwrap();
        assert!(!stale.exists() && other.exists());
        let file = t.path().join("f.npz");
        std::fs::write(t.path().join(".f.npz.tmp-99999999"), b"half").unwrap();
        write_atomic(&file, b"whole").unwrap();
        assert!(!t.path().join(".f.npz.tmp-99999999").exists());
    }

    #[test]
    fn regress_names_are_not_paths() {
        for bad in ["../../x", "/etc/passwd", "a/b", "..", ".hidden", "", "a\\b", "x\0y", &"n".repeat(200)] {
            assert!(check_name(bad).is_err(), "{bad:?}");
        }
        for good in ["test_0000", "can_0123", "test_0000_convonet", "mug-2.v1"] {
            check_name(good).unwrap();
        }
    }

    #[test]
    fn regress_references_stay_inside_their_folder() {
        let t = tempfile::tempdir().unwrap();
        let scene = t.path().join("s").join("scene.json");
        std::fs::create_dir_all(scene.parent().unwrap().join("meshes")).unwrap();
        assert!(resolve_inside(&scene, "meshes/a.ply").is_ok());
        for bad in ["../../../../../../etc/passwd", "/etc/passwd", "meshes/../../x.ply"] {
            let why = resolve_inside(&scene, bad).unwrap_err();
            assert!(why.contains("outside the folder") && !why.contains("root:"), "{why}");
        }
        // A link inside the folder that points out of it is outside too.
        std::os::unix::fs::symlink("/etc", scene.parent().unwrap().join("meshes/etc")).unwrap();
        assert!(resolve_inside(&scene, "meshes/etc/passwd").is_err());
    }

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
