//! What every fuzz body shares: the bad-input rule, a scratch folder, bytes as text.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Asserts the project's rule for bad input: an error of one non-empty line.
pub(crate) fn one_line(error: impl Display) {
    let text = error.to_string();
    assert!(!text.trim().is_empty(), "an empty error message");
    assert!(!text.contains('\n'), "an error of several lines: {text:?}");
}

/// A folder of this process's own for the files a reader must open by path.
pub(crate) fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("odocab-fuzz-{}", std::process::id()));
        // A failure shows at the first write, as a failed assertion naming the folder.
        let _ = std::fs::create_dir_all(&dir);
        dir
    })
}

pub(crate) fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}
