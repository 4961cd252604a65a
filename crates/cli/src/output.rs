//! The binary's one writer of stdout, and how an error ends a command. A report goes
//! through a buffered writer whose errors are returned, never a panic: a closed pipe
//! (`odocab scenario all | head`) ends the command quietly, a full disk with one line.
//! An error is printed once, as its chain of causes on one line.

use anyhow::Result;
use odocab_jobs::report::{write, ErasedReport};
use std::io::{self, Write};

/// Writes `report` on stdout: one JSON document with `json`, else the table.
pub fn emit(report: &dyn ErasedReport, json: bool) -> Result<()> {
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    write(report, json, &mut out)?;
    out.flush()?;
    Ok(())
}

/// Writes `text` on stdout as it is (a CSV, a DOT graph, a list).
pub fn emit_text(text: &str) -> Result<()> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

/// Whether `error` is a write into a closed pipe (the reader went away: not a failure).
pub fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
            || cause
                .downcast_ref::<serde_json::Error>()
                .and_then(|e| e.io_error_kind())
                .is_some_and(|k| k == io::ErrorKind::BrokenPipe)
    })
}

// The error and its causes on one line (the jobs' helper, which the Python module
// shares).
pub use odocab_jobs::report::chain;

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[derive(Debug, thiserror::Error)]
    #[error("fit failed")]
    struct Fit(#[source] io::Error);

    #[test]
    fn each_cause_is_printed_once_in_order() {
        let inner = io::Error::other("the runs never turn");
        let e = Err::<(), _>(Fit(inner))
            .context("run.csv")
            .expect_err("an error");
        assert_eq!(
            chain(e.as_ref()),
            "run.csv: fit failed: the runs never turn"
        );
        // anyhow's own chain printer agrees.
        assert_eq!(format!("{e:#}"), chain(e.as_ref()));
    }

    #[test]
    fn a_multi_line_message_is_joined() {
        let e = anyhow::anyhow!("first\n  second\n").context("file");
        assert_eq!(chain(e.as_ref()), "file: first second");
    }

    #[test]
    fn a_broken_pipe_is_recognized_through_context() {
        let e = Err::<(), _>(io::Error::from(io::ErrorKind::BrokenPipe))
            .context("writing the table")
            .expect_err("an error");
        assert!(is_broken_pipe(&e));
        assert!(!is_broken_pipe(&anyhow::anyhow!("other")));
    }
}
