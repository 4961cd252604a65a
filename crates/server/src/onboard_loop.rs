//! The onboard runtime on its own thread, under the periodic executor, until asked to
//! stop; the vehicle is braked before the thread ends.

use crate::error::{Result, ServerError};
use odocab_runtime::{
    enter_realtime, Clock, CycleSummary, Executor, ExecutorSettings, Runtime, RuntimeStats,
    VehicleBackend,
};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;

/// What the loop did, when it ended.
#[derive(Clone, Debug)]
pub struct OnboardReport {
    /// The executor's books: cycles, misses, jitter, compute time.
    pub cycles: CycleSummary,
    /// The runtime's counts.
    pub runtime: RuntimeStats,
    /// Whether the final brake reached the actuators.
    pub braked: bool,
}

/// The running loop.
#[derive(Debug)]
pub struct OnboardLoop {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<OnboardReport>>,
    /// One line per real-time privilege refused (see `odocab_runtime::enter_realtime`).
    pub warnings: Vec<String>,
}

impl OnboardLoop {
    /// Starts `runtime` on a new thread, ticked by an executor on `clock`, after asking
    /// for real-time privileges at `realtime_priority` (`None`: an ordinary thread, as
    /// tests want). Returns once the executor is made (its error, if it cannot be).
    pub fn spawn<B, C>(
        mut runtime: Runtime<B>,
        clock: C,
        settings: ExecutorSettings,
        realtime_priority: Option<u8>,
    ) -> Result<OnboardLoop>
    where
        B: VehicleBackend + Send + 'static,
        C: Clock + Send + 'static,
    {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<Vec<String>>>();
        let handle = std::thread::Builder::new()
            .name("odocab-onboard".into())
            .spawn(move || {
                let warnings = realtime_priority
                    .map(|p| enter_realtime(p).warnings)
                    .unwrap_or_default();
                let mut executor = match Executor::new(clock, settings) {
                    Ok(e) => e,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.into()));
                        return OnboardReport {
                            cycles: CycleSummary::default(),
                            runtime: *runtime.stats(),
                            braked: runtime.brake().is_ok(),
                        };
                    }
                };
                let _ = ready_tx.send(Ok(warnings));
                let stats = executor.run(|tick| {
                    if flag.load(Ordering::Relaxed) {
                        return ControlFlow::Break(());
                    }
                    runtime.tick(tick)
                });
                let cycles = stats.summary();
                let braked = runtime.brake().is_ok();
                // A recorder's tap: its end record, then its sender goes and the file closes.
                drop(runtime.take_tap());
                OnboardReport {
                    cycles,
                    runtime: *runtime.stats(),
                    braked,
                }
            })
            .map_err(|e| ServerError::Thread("onboard", e))?;
        match ready_rx.recv() {
            Ok(Ok(warnings)) => Ok(OnboardLoop {
                stop,
                handle: Some(handle),
                warnings,
            }),
            Ok(Err(e)) => {
                let _ = handle.join();
                Err(e)
            }
            Err(_) => {
                let _ = handle.join();
                Err(ServerError::OnboardPanicked)
            }
        }
    }

    /// Whether the loop has ended by itself (its procedure ended and the settings
    /// said to exit then).
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Stops the loop at its next tick, waits for it, and reports (the vehicle braked).
    pub fn stop(mut self) -> Result<OnboardReport> {
        self.stop.store(true, Ordering::Relaxed);
        match self.handle.take() {
            Some(h) => h.join().map_err(|_| ServerError::OnboardPanicked),
            None => Err(ServerError::OnboardPanicked),
        }
    }
}

impl Drop for OnboardLoop {
    fn drop(&mut self) {
        // Not stopped by hand: stop it anyway, and wait so the brake is written.
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
