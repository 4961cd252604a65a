//! What every fuzz body shares: the bad-input rule, a scratch folder, bytes as text,
//! and the Cycab.

use odocab_model::Vehicle;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::{LazyLock, OnceLock};

/// Asserts the project's rule for bad input: an error of one non-empty line.
pub(crate) fn one_line(error: impl Display) {
    let text = error.to_string();
    assert!(!text.trim().is_empty(), "an empty error message");
    assert!(!text.contains('\n'), "an error of several lines: {text:?}");
}

/// A folder of this process's own for the files a reader must open by path. In
/// `/dev/shm` (memory) where there is one: `candump` and `csv_mapping` write every input
/// to a file, and on a disk's file system the create, truncate and close cost about a
/// quarter of each execution.
pub(crate) fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let shm = Path::new("/dev/shm");
        let base = if shm.is_dir() {
            shm.to_path_buf()
        } else {
            std::env::temp_dir()
        };
        let dir = base.join(format!("odocab-fuzz-{}", std::process::id()));
        // A failure shows at the first write, as a failed assertion naming the folder.
        let _ = std::fs::create_dir_all(&dir);
        dir
    })
}

pub(crate) fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// The Cycab, built once a process: `Vehicle::cycab()` parses its embedded TOML (comments
/// and all), which was over a third of each `candump` execution and a fifth of
/// `csv_mapping`'s, for a vehicle that does not depend on the input.
pub(crate) fn cycab() -> &'static Vehicle {
    static CYCAB: LazyLock<Vehicle> = LazyLock::new(Vehicle::cycab);
    &CYCAB
}
