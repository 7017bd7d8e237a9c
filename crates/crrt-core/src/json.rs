//! The one JSON form of every document (`plan.json`, `smooth.json`, `track.json`):
//! pretty-printed with a final newline, parsed with an error naming the document.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{CrrtError, Result};

/// Pretty JSON text with a final newline (stable key order, shortest round-trip floats).
pub(crate) fn to_text<T: Serialize>(value: &T) -> String {
    // Serialising plain data with finite floats cannot fail.
    let mut s = serde_json::to_string_pretty(value).unwrap_or_default();
    s.push('\n');
    s
}

/// Parses document text; `what` names the input (`plan`, `trajectory`, `track`) and
/// `kind` the document (`plan`, `smooth`, `track`) in the error. A UTF-8 byte-order mark
/// is skipped.
pub(crate) fn from_text<T: DeserializeOwned>(text: &str, what: &str, kind: &str) -> Result<T> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    serde_json::from_str(text)
        .map_err(|e| CrrtError::input(what, format!("malformed {kind} JSON: {e}")))
}
