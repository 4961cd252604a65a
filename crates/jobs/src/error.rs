//! The one error type of `odocab-jobs`. A job's message says only its own part (the
//! file, the flag); the library's error that caused it is its [`source`], so the binary
//! prints the chain once: `run.csv: line 3: …`.
//!
//! [`source`]: std::error::Error::source

use odocab_calib::CalibError;
use odocab_eval::error::EvalError;
use odocab_filter::FilterError;
use odocab_log::LogError;
use odocab_model::ModelError;
use odocab_runtime::RuntimeError;
use odocab_sim::SimError;
use std::io;
use thiserror::Error;

/// What a job refuses or fails on.
#[derive(Debug, Error)]
pub enum JobsError {
    /// A setting, a file's content or a combination of them that the job refuses (the
    /// message says which, and what would be right).
    #[error("{0}")]
    Invalid(String),
    /// A file or directory that cannot be read, created or written (`what` says which;
    /// empty until the caller names it, and then the chain shows only the cause).
    #[error("{what}")]
    Io {
        /// The file, and what was done to it.
        what: String,
        /// Why.
        #[source]
        source: io::Error,
    },
    /// What the job was at (a file, a flag) when its cause failed.
    #[error("{what}")]
    In {
        /// The file or the flag.
        what: String,
        /// Why.
        #[source]
        source: Box<JobsError>,
    },
    /// A recorded file refused (its message names the file).
    #[error(transparent)]
    Log(#[from] LogError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// A calibration refused its data or its file.
    #[error(transparent)]
    Calib(#[from] CalibError),
    /// The model refused a vehicle or a value.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// An estimator refused a frame or its calibration.
    #[error(transparent)]
    Filter(#[from] FilterError),
    /// The simulator refused its settings.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The runtime refused a procedure or its settings.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// A TOML file that does not parse.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A JSON document that does not parse or cannot be made.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Result alias of this crate.
pub type Result<T, E = JobsError> = std::result::Result<T, E>;

impl From<io::Error> for JobsError {
    /// An I/O error with nothing to name: the caller names the file with [`Context`].
    fn from(source: io::Error) -> Self {
        JobsError::Io {
            what: String::new(),
            source,
        }
    }
}

impl JobsError {
    /// `self` as the cause of what the job was at.
    fn within(self, what: String) -> JobsError {
        match self {
            // An I/O error keeps its own variant, so that a closed pipe is still found
            // in the chain as the `io::Error` it is.
            JobsError::Io { source, what: w } if w.is_empty() => JobsError::Io { what, source },
            cause => JobsError::In {
                what,
                source: Box::new(cause),
            },
        }
    }
}

/// Names what the job was at when an error happened: `read(path).with_context(|| path)`.
pub trait Context<T> {
    /// Wraps the error (or a missing value) with `what`.
    fn with_context<S: Into<String>>(self, what: impl FnOnce() -> S) -> Result<T>;
    /// Wraps the error (or a missing value) with `what`.
    fn context(self, what: &str) -> Result<T>
    where
        Self: Sized,
    {
        self.with_context(|| what)
    }
}

impl<T, E: Into<JobsError>> Context<T> for std::result::Result<T, E> {
    fn with_context<S: Into<String>>(self, what: impl FnOnce() -> S) -> Result<T> {
        self.map_err(|e| e.into().within(what().into()))
    }
}

impl<T> Context<T> for Option<T> {
    /// A missing value: `what` is the whole message.
    fn with_context<S: Into<String>>(self, what: impl FnOnce() -> S) -> Result<T> {
        self.ok_or_else(|| JobsError::Invalid(what().into()))
    }
}

/// Returns a [`JobsError::Invalid`] made as `format!` makes a string.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::JobsError::Invalid(format!($($arg)*)))
    };
}
pub(crate) use bail;

/// The error and its causes on one line, `a: b: c`, each printed once (every message
/// says only its own part; a multi-line message is joined).
pub fn chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut parts = Vec::new();
    let mut cause = Some(error);
    while let Some(e) = cause {
        let text = e.to_string();
        let line = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        if !line.is_empty() {
            parts.push(line);
        }
        cause = e.source();
    }
    parts.join(": ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(path: &str) -> Result<String> {
        std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))
    }

    #[test]
    fn an_io_error_keeps_its_kind_under_its_file() {
        let e = read("/no/such/file").expect_err("no file");
        assert!(matches!(&e, JobsError::Io { what, source }
            if what == "cannot read /no/such/file" && source.kind() == io::ErrorKind::NotFound));
        let text = chain(&e);
        assert!(text.starts_with("cannot read /no/such/file: "), "{text}");
        assert_eq!(text.matches("/no/such/file").count(), 1, "{text}");
    }

    #[test]
    fn each_cause_is_printed_once_in_order() {
        let e = Err::<(), _>(CalibError::Undetermined("distance scale"))
            .context("fit failed")
            .with_context(|| "run.csv")
            .expect_err("an error");
        assert_eq!(
            chain(&e),
            "run.csv: fit failed: the runs do not determine the distance scale: \
             add straight runs between surveyed marks"
        );
    }

    #[test]
    fn a_multi_line_message_is_joined_and_a_missing_value_is_the_message() {
        let e = Err::<(), _>(JobsError::Invalid("first\n  second\n".into()))
            .context("file")
            .expect_err("an error");
        assert_eq!(chain(&e), "file: first second");
        let none = None::<u8>.context("no [gyro] section").expect_err("none");
        assert_eq!(chain(&none), "no [gyro] section");
    }
}
