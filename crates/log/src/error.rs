//! The one error type of `odocab-log`: every message names the file, and the line when
//! there is one, so a user finds the bad row at once.

use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What reading or writing a recorded file refuses.
#[derive(Debug, Error)]
pub enum LogError {
    /// The file cannot be opened, read or written.
    #[error("{}", Shown(path))]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A row (or the header, line 1) that is not what the format says.
    #[error("{}:{line}: {message}", Shown(path))]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// A mapping file whose key is wrong for the data it maps (a column the header does
    /// not have, two settings that contradict each other).
    #[error("{}: {key}: {message}", Shown(path))]
    Mapping {
        /// The mapping file.
        path: PathBuf,
        /// The dotted key, `wheels.rl.counts`.
        key: String,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// A recording damaged or not what the format says, at a byte offset.
    #[error("{}: byte {offset}: {message}", Shown(path))]
    Recording {
        /// The file.
        path: PathBuf,
        /// Where the damage (or the record refused) starts.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// The file as a whole does not make a usable run (no rows, no overlap with its
    /// truth, a mapping that contradicts itself).
    #[error("{}: {message}", Shown(path))]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A path as the messages show it: as it is, or quoted with its escapes when it holds a
/// control character (a mapping's `dbc = "x\n"`), so that a message stays one line.
struct Shown<'a>(&'a Path);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = self.0.to_string_lossy();
        if text.chars().any(char::is_control) {
            write!(f, "{text:?}")
        } else {
            f.write_str(&text)
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = LogError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_with_a_control_character_is_shown_quoted_on_one_line() {
        let io = || std::io::Error::from(std::io::ErrorKind::NotFound);
        let plain = LogError::Io {
            path: "runs/a b.csv".into(),
            source: io(),
        };
        assert_eq!(plain.to_string(), "runs/a b.csv");
        let odd = LogError::File {
            path: "maps/x\n ".into(),
            message: "m".into(),
        };
        assert_eq!(odd.to_string(), "\"maps/x\\n \": m");
    }
}
