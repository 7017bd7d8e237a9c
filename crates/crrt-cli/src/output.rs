//! Atomic file output: every file is written to a temporary file in the same folder
//! and renamed over the target, so readers see the old file or the new one, never half.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Failure;

/// Writes `bytes` to `path` atomically (temp file + fsync + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        Failure::input(format!("output path `{}` has no file name", path.display()))
    })?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let io = |e: std::io::Error| Failure::input(format!("cannot write {}: {e}", path.display()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

/// Checks before any work that `path`'s folder exists, so bad output paths fail fast.
pub fn check_writable(path: &Path) -> Result<(), Failure> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "output folder `{}` does not exist",
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Failure::input(format!(
            "output `{}` is a folder",
            path.display()
        )));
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
