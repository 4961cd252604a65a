//! A mapping's errors: each names the mapping file, and the key at fault or the line.

use crate::error::LogError;
use std::path::Path;

/// A TOML error as the mapping file's line.
pub(super) fn toml_error(text: &str, path: &Path, e: toml::de::Error) -> LogError {
    let line = e.span().map_or(1, |s| {
        1 + text[..s.start.min(text.len())].matches('\n').count()
    });
    LogError::Line {
        path: path.to_path_buf(),
        line: line as u64,
        message: e.message().trim().replace('\n', " "),
    }
}

/// The mapping's key `key` is wrong: `message` says how.
pub(super) fn err(path: &Path, key: &str, message: impl Into<String>) -> LogError {
    LogError::Mapping {
        path: path.to_path_buf(),
        key: key.to_string(),
        message: message.into(),
    }
}
