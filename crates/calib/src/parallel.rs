//! Work shared between the machine's cores on scoped threads. A worker that panicked
//! (a bug) makes the whole an error: its share of the results is missing, and a
//! Jacobian with zero columns or an Allan curve with holes would look like data.

use crate::error::{CalibError, Result};

/// Threads for `jobs` pieces of work: the available cores, at most `max`, at least 1.
pub(crate) fn threads(jobs: usize, max: usize) -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, max.max(1))
        .min(jobs.max(1))
}

/// `work(t)` for each t in 0..`threads`, each on its own scoped thread, in the order of
/// t; a worker's panic as [`CalibError::WorkerPanicked`] naming `what` was computed.
pub(crate) fn on_threads<R: Send>(
    threads: usize,
    what: &'static str,
    work: impl Fn(usize) -> R + Sync,
) -> Result<Vec<R>> {
    std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = (0..threads).map(|t| scope.spawn(move || work(t))).collect();
        // Every handle is joined (a scope joins the rest anyway), the first panic told.
        let joined: Vec<_> = handles.into_iter().map(|h| h.join()).collect();
        joined
            .into_iter()
            .map(|r| {
                r.map_err(|payload| CalibError::WorkerPanicked {
                    what,
                    message: panic_message(payload.as_ref()),
                })
            })
            .collect()
    })
}

/// A panic's message, when it has one (`panic!` with a literal or a format).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_workers_result_comes_back_in_order() {
        let squares = on_threads(3, "squares", |t| t * t).expect("no worker panics");
        assert_eq!(squares, vec![0, 1, 4]);
    }

    #[test]
    fn a_worker_that_panics_makes_the_whole_an_error_with_its_message() {
        let out = on_threads(3, "test sums", |t| {
            if t == 1 {
                panic!("worker {t} fails");
            }
            t
        });
        assert_eq!(
            out,
            Err(CalibError::WorkerPanicked {
                what: "test sums",
                message: "worker 1 fails".into()
            })
        );
        let text = out.expect_err("an error").to_string();
        assert_eq!(
            text,
            "a worker thread of the test sums panicked (a bug): worker 1 fails"
        );
    }

    #[test]
    fn there_is_always_one_thread_and_never_more_than_asked() {
        assert_eq!(threads(0, 8), 1);
        assert_eq!(threads(5, 0), 1);
        assert!(threads(1000, 3) <= 3);
        assert_eq!(threads(1, 8), 1);
    }
}
