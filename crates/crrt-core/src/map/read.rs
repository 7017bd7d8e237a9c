//! Reading map files with bounded memory: only regular files are opened (a FIFO would
//! block, `/dev/zero` never ends), an image's header is read and its size checked
//! before the rest, and no file is read beyond what its header can justify.

use std::fs::File;
use std::io::{Cursor, Read};
use std::path::Path;

use image::ImageReader;

use super::check_size;
use crate::error::{CrrtError, Result};

/// Bytes read first from an image, enough for any header we accept.
const HEADER_BYTES: u64 = 1 << 20;
/// Most bytes per cell an image file may hold (16-bit RGBA), plus [`SLACK_BYTES`].
const BYTES_PER_CELL: u64 = 8;
/// Room for ancillary chunks, comments and compression overhead.
const SLACK_BYTES: u64 = 16 << 20;
/// Largest YAML or sidecar JSON file read.
pub(crate) const MAX_TEXT_BYTES: u64 = 1 << 20;

fn load_err(path: &Path, reason: impl Into<String>) -> CrrtError {
    CrrtError::MapLoad {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Opens `path` for reading if it is a regular file (checked before opening, so a FIFO
/// is never opened), with its length.
fn open_regular(path: &Path) -> Result<(File, u64)> {
    let meta = std::fs::metadata(path).map_err(|e| load_err(path, e.to_string()))?;
    if meta.is_dir() {
        return Err(load_err(path, "is a folder, not a file"));
    }
    if !meta.is_file() {
        return Err(load_err(
            path,
            "not a regular file (a device, FIFO or socket cannot be read as a map)",
        ));
    }
    let f = File::open(path).map_err(|e| load_err(path, e.to_string()))?;
    Ok((f, meta.len()))
}

/// Reads at most `limit` bytes from `f` into `buf`, failing if there are more.
fn read_capped(f: &mut File, buf: &mut Vec<u8>, limit: u64, path: &Path) -> Result<()> {
    let before = buf.len() as u64;
    f.take(limit.saturating_sub(before) + 1)
        .read_to_end(buf)
        .map_err(|e| load_err(path, e.to_string()))?;
    if buf.len() as u64 > limit {
        return Err(load_err(
            path,
            format!("file is larger than the {limit} bytes expected"),
        ));
    }
    Ok(())
}

/// Reads a small text file (YAML, sidecar JSON): a regular file of at most
/// [`MAX_TEXT_BYTES`], as UTF-8 with a leading byte-order mark removed.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    let (mut f, len) = open_regular(path)?;
    if len > MAX_TEXT_BYTES {
        return Err(load_err(
            path,
            format!("file is {len} bytes, above the limit of {MAX_TEXT_BYTES} for a text file"),
        ));
    }
    let mut buf = Vec::new();
    read_capped(&mut f, &mut buf, MAX_TEXT_BYTES, path)?;
    let text =
        String::from_utf8(buf).map_err(|_| load_err(path, "stream did not contain valid UTF-8"))?;
    Ok(strip_bom(&text).to_string())
}

/// `text` without a leading UTF-8 byte-order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Reads an image file: its header first (the declared size is checked against the
/// map limits before anything else is read), then the rest, refusing a file longer
/// than the declared size can need.
pub(crate) fn read_image(path: &Path) -> Result<Vec<u8>> {
    let (mut f, len) = open_regular(path)?;
    if len == 0 {
        return Err(load_err(path, "file is empty"));
    }
    let mut buf = Vec::new();
    f.by_ref()
        .take(HEADER_BYTES)
        .read_to_end(&mut buf)
        .map_err(|e| load_err(path, e.to_string()))?;
    let (w, h) = header_size(&buf, path)?;
    check_size(w, h, &path.display().to_string())?;
    let limit = w * h * BYTES_PER_CELL + SLACK_BYTES;
    if len > limit {
        return Err(load_err(
            path,
            format!(
                "file is {len} bytes, more than a {w}x{h} image can hold (at most {limit} bytes)"
            ),
        ));
    }
    buf.try_reserve_exact(len.saturating_sub(buf.len() as u64) as usize)
        .map_err(|e| load_err(path, format!("cannot allocate {len} bytes: {e}")))?;
    read_capped(&mut f, &mut buf, limit, path)?;
    Ok(buf)
}

/// The width and height an image header declares: parsed directly for PNG (IHDR) and
/// PNM (P1–P6); other formats through the decoder's header reader on the first bytes.
pub(crate) fn header_size(bytes: &[u8], path: &Path) -> Result<(u64, u64)> {
    const PNG: &[u8] = b"\x89PNG\r\n\x1a\n";
    if bytes.starts_with(PNG) {
        if bytes.len() < 24 || &bytes[12..16] != b"IHDR" {
            return Err(load_err(path, "bad image header: PNG without IHDR chunk"));
        }
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as u64;
        return Ok((be(&bytes[16..20]), be(&bytes[20..24])));
    }
    if let Some(size) = pnm_size(bytes) {
        return Ok(size);
    }
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| load_err(path, e.to_string()))?;
    if reader.format().is_none() {
        return Err(load_err(
            path,
            "not a PNG or PGM image (unrecognised format)",
        ));
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| load_err(path, format!("bad image header: {e}")))?;
    Ok((w as u64, h as u64))
}

/// Width and height of a P1–P6 header (`P5 <ws> W <ws> H …`, `#` comments), or `None`
/// when `bytes` does not start with such a header (the decoder then has the last word).
fn pnm_size(bytes: &[u8]) -> Option<(u64, u64)> {
    if bytes.len() < 2 || bytes[0] != b'P' || !(b'1'..=b'6').contains(&bytes[1]) {
        return None;
    }
    let mut i = 2;
    let mut next = || -> Option<u64> {
        loop {
            match bytes.get(i)? {
                b'#' => {
                    while *bytes.get(i)? != b'\n' {
                        i += 1;
                    }
                }
                c if c.is_ascii_whitespace() => i += 1,
                _ => break,
            }
        }
        let start = i;
        while bytes.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        std::str::from_utf8(&bytes[start..i]).ok()?.parse().ok()
    };
    let w = next()?;
    let h = next()?;
    Some((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_are_read_without_the_pixels() {
        let p = Path::new("x");
        assert_eq!(
            header_size(b"P5\n# a comment\n60000 7\n255\n", p).unwrap(),
            (60000, 7)
        );
        assert_eq!(header_size(b"P2 3 4 255 0 0", p).unwrap(), (3, 4));
        let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
        png.extend(70000u32.to_be_bytes());
        png.extend(2u32.to_be_bytes());
        assert_eq!(header_size(&png, p).unwrap(), (70000, 2));
        assert!(header_size(b"\x89PNG\r\n\x1a\n\0\0", p).is_err());
        assert!(header_size(b"hello", p).is_err());
    }

    #[test]
    fn bom_is_stripped() {
        assert_eq!(strip_bom("\u{feff}{}"), "{}");
        assert_eq!(strip_bom("{}"), "{}");
    }
}
