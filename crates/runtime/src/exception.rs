//! Exceptions and their three levels (digest §5, the ORCCAD tradition).

use serde::Serialize;

/// How grave an exception is, and so who handles it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Type 1: handled inside the task, which goes on (reported only).
    Handled,
    /// Type 2: the task ends and its procedure chooses what runs next.
    EndsTask,
    /// Type 3: fatal; the vehicle is brought to a braked safe stop.
    Fatal,
}

impl Level {
    /// The tradition's number: 1, 2 or 3.
    pub const fn number(self) -> u8 {
        match self {
            Level::Handled => 1,
            Level::EndsTask => 2,
            Level::Fatal => 3,
        }
    }
}
