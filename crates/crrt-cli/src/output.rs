//! File output. A regular file (or a new name) is written to a temporary file in the
//! same folder and renamed over the target, so readers see the old file or the new one,
//! never half. Anything else is never replaced: a character device (`/dev/null`, a
//! terminal) is written in place with every error checked (a full device is an error),
//! and FIFOs, sockets and block devices are refused.

use std::fs::Metadata;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Failure;

/// What an output path names today.
enum Target {
    /// A regular file, or nothing yet: replaced atomically by rename.
    Replace,
    /// A character device: written in place.
    InPlace,
}

/// Classifies `path` (following symlinks), refusing kinds that must not be written.
fn target(path: &Path) -> Result<Target, Failure> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Target::Replace),
        Err(e) => {
            return Err(Failure::input(format!(
                "cannot write {}: {e}",
                path.display()
            )));
        }
    };
    if meta.is_file() {
        return Ok(Target::Replace);
    }
    if meta.is_dir() {
        return Err(Failure::input(format!(
            "output `{}` is a folder",
            path.display()
        )));
    }
    match special_kind(&meta) {
        Some("character device") => Ok(Target::InPlace),
        kind => Err(Failure::input(format!(
            "output `{}` is a {}: crrt writes only regular files (or character devices such as /dev/null)",
            path.display(),
            kind.unwrap_or("special file")
        ))),
    }
}

#[cfg(unix)]
fn special_kind(meta: &Metadata) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_char_device() {
        Some("character device")
    } else if t.is_block_device() {
        Some("block device")
    } else if t.is_fifo() {
        Some("FIFO")
    } else if t.is_socket() {
        Some("socket")
    } else {
        None
    }
}

#[cfg(not(unix))]
fn special_kind(_meta: &Metadata) -> Option<&'static str> {
    None
}

/// The folder `path` lives in (`.` for a bare name).
fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary name beside `path` that [`write_atomic`] writes first.
fn temp_name(path: &Path, tag: &str) -> Result<PathBuf, Failure> {
    let name = path.file_name().ok_or_else(|| {
        Failure::input(format!("output path `{}` has no file name", path.display()))
    })?;
    Ok(folder(path).join(format!(
        ".{}.{tag}-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

fn write_error(path: &Path, e: std::io::Error) -> Failure {
    Failure::input(format!("cannot write {}: {e}", path.display()))
}

/// Writes `bytes` to `path`: atomically (temp file + fsync + rename) for a regular
/// file or a new name, in place for a character device; refuses other kinds of file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    if let Target::InPlace = target(path)? {
        return write_in_place(path, bytes);
    }
    let tmp = temp_name(path, "tmp")?;
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| write_error(path, e))
}

/// Writes `bytes` into an existing character device, checking every error.
fn write_in_place(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| write_error(path, e))?;
    f.write_all(bytes).map_err(|e| write_error(path, e))?;
    f.flush().map_err(|e| write_error(path, e))
}

/// Writes several files, each like [`write_atomic`], so that a failure leaves none of
/// them changed as far as possible: every temporary file is written and synced first
/// (a full disk or an unwritable folder fails here, before any target is touched),
/// then the character devices among the targets are written (a full device fails
/// here, before any rename), then the temporaries are renamed into place.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), Failure> {
    let mut staged: Vec<(PathBuf, &Path)> = Vec::new();
    let cleanup = |staged: &[(PathBuf, &Path)]| {
        for (tmp, _) in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    let mut in_place = Vec::new();
    for &(path, bytes) in files {
        if let Target::InPlace = target(path).inspect_err(|_| cleanup(&staged))? {
            in_place.push((path, bytes));
            continue;
        }
        let tmp = temp_name(path, "tmp").inspect_err(|_| cleanup(&staged))?;
        let written = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()
        })();
        staged.push((tmp, path));
        if let Err(e) = written {
            cleanup(&staged);
            return Err(write_error(path, e));
        }
    }
    for (path, bytes) in in_place {
        write_in_place(path, bytes).inspect_err(|_| cleanup(&staged))?;
    }
    for (i, (tmp, path)) in staged.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, path) {
            cleanup(&staged[i..]);
            return Err(write_error(path, e));
        }
    }
    Ok(())
}

/// [`write_all_atomic`] for owned paths and contents (a command's JSON and its
/// pictures and exports, rendered first).
pub fn write_files(files: &[(PathBuf, Vec<u8>)]) -> Result<(), Failure> {
    let batch: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|(p, bytes)| (p.as_path(), bytes.as_slice()))
        .collect();
    write_all_atomic(&batch)
}

/// Checks before any work that `path` can be written: its folder exists and accepts a
/// new file (a probe file is created and removed), and it is not a folder, FIFO,
/// socket or block device. So bad output paths fail fast, before other outputs are
/// written.
pub fn check_writable(path: &Path) -> Result<(), Failure> {
    let dir = folder(path);
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "output folder `{}` does not exist",
            dir.display()
        )));
    }
    if let Target::InPlace = target(path)? {
        return std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map(drop)
            .map_err(|e| write_error(path, e));
    }
    let probe = temp_name(path, "probe")?;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(|e| write_error(path, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// A key identifying the file an existing path names (device and inode on Unix, the
/// canonical path elsewhere), `None` if it does not exist.
fn file_key(path: &Path) -> Option<(u64, u64, PathBuf)> {
    let meta = std::fs::metadata(path).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.dev(), meta.ino(), PathBuf::new()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        Some((0, 0, std::fs::canonicalize(path).ok()?))
    }
}

/// Refuses an output that is one of the command's inputs (the same file, by device
/// and inode, whatever path names it), and two outputs naming the same file. Character
/// devices (`/dev/null`) may be named more than once.
pub fn check_not_inputs(outputs: &[&Path], inputs: &[PathBuf]) -> Result<(), Failure> {
    let input_keys: Vec<_> = inputs
        .iter()
        .filter_map(|p| Some((file_key(p)?, p)))
        .collect();
    let mut seen: Vec<((u64, u64, PathBuf), &Path)> = Vec::new();
    for &out in outputs {
        if let Some((_, input)) = file_key(out)
            .and_then(|k| input_keys.iter().find(|(ik, _)| *ik == k))
            .map(|(k, p)| (k.clone(), *p))
        {
            return Err(Failure::input(format!(
                "output `{}` is the input `{}`: writing it would destroy the input",
                out.display(),
                input.display()
            )));
        }
        if matches!(target(out), Ok(Target::InPlace)) {
            continue;
        }
        let key = file_key(out).or_else(|| {
            let dir = std::fs::canonicalize(folder(out)).ok()?;
            Some((0, 0, dir.join(out.file_name()?)))
        });
        if let Some(key) = key {
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
                return Err(Failure::input(format!(
                    "outputs `{}` and `{}` are the same file",
                    first.display(),
                    out.display()
                )));
            }
            seen.push((key, out));
        }
    }
    Ok(())
}

/// One output file a command will write: its path (if requested), the extension it must
/// have (`None`: any) and the flag that named it.
pub struct Output<'a> {
    path: Option<&'a Path>,
    ext: Option<&'static str>,
    flag: &'static str,
}

impl<'a> Output<'a> {
    /// A JSON document (any extension).
    pub fn json(path: &'a Path, flag: &'static str) -> Self {
        Output {
            path: Some(path),
            ext: None,
            flag,
        }
    }
    /// A PNG picture, if requested.
    pub fn png(path: Option<&'a Path>, flag: &'static str) -> Self {
        Output {
            path,
            ext: Some("png"),
            flag,
        }
    }
    /// A file of any extension (an export), if requested.
    pub fn file(path: Option<&'a Path>, flag: &'static str) -> Self {
        Output {
            path,
            ext: None,
            flag,
        }
    }
    /// A GIF animation, if requested.
    pub fn gif(path: Option<&'a Path>, flag: &'static str) -> Self {
        Output {
            path,
            ext: Some("gif"),
            flag,
        }
    }
}

/// The one check of a command's outputs before any work: each requested path has its
/// extension and a folder to go in. Every subcommand calls it first.
pub fn check_outputs(outputs: &[Output<'_>]) -> Result<(), Failure> {
    for o in outputs {
        let Some(path) = o.path else { continue };
        if let Some(ext) = o.ext {
            check_ext(path, ext, o.flag)?;
        }
        check_writable(path)?;
    }
    Ok(())
}

/// `--png` must end in .png; `--gif` in .gif.
pub fn check_ext(path: &Path, ext: &str, flag: &str) -> Result<(), Failure> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if ok {
        Ok(())
    } else {
        Err(Failure::input(format!(
            "{flag} `{}` must end in .{ext}",
            path.display()
        )))
    }
}
