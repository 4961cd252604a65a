//! Real-time privileges for the executor's thread, taken when permitted.
//!
//! Three things make a periodic thread wake on time on Linux: the `SCHED_FIFO` policy
//! (it preempts every ordinary thread on its core), locked memory (`mlockall`: no page
//! fault stalls a cycle) and a 1 ns timer slack (the kernel otherwise lets an ordinary
//! thread's wake-up slip by up to 50 µs to batch timers; real-time threads have none).
//! [`enter_realtime`] asks for all three and never fails: what was refused comes back
//! as one warning line each, for the binary to print.

use nix::errno::Errno;
use nix::sys::mman::{mlockall, MlockAllFlags};
use serde::Serialize;
use std::fmt;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

/// A usual priority for a control loop: above ordinary threads and the kernel's
/// threaded interrupt handlers (50), below its own watchdog and migration threads (99).
pub const DEFAULT_PRIORITY: u8 = 80;

/// What [`enter_realtime`] obtained.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RealtimeReport {
    /// The `SCHED_FIFO` priority of the calling thread, if granted.
    pub fifo_priority: Option<u8>,
    /// Whether the process's memory, present and future, is locked in RAM.
    pub memory_locked: bool,
    /// The calling thread's timer slack in ns, if it could be set.
    pub timer_slack_ns: Option<u64>,
    /// One line for each thing refused, saying why and what to do.
    pub warnings: Vec<String>,
}

impl RealtimeReport {
    /// Whether both the real-time priority and the locked memory were granted.
    pub fn is_realtime(&self) -> bool {
        self.fifo_priority.is_some() && self.memory_locked
    }
}

impl fmt::Display for RealtimeReport {
    /// One line: what was obtained (the warnings are separate lines, to print apart).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.fifo_priority {
            Some(p) => write!(f, "SCHED_FIFO priority {p}")?,
            None => write!(f, "ordinary scheduling (no real-time priority)")?,
        }
        let memory = if self.memory_locked {
            "memory locked"
        } else {
            "memory not locked"
        };
        write!(f, ", {memory}")?;
        match self.timer_slack_ns {
            Some(ns) => write!(f, ", timer slack {ns} ns"),
            None => write!(f, ", default timer slack"),
        }
    }
}

/// Puts the calling thread under `SCHED_FIFO` at `priority` (1 to 99), locks the
/// process's memory (`MCL_CURRENT | MCL_FUTURE`) and sets the thread's timer slack to
/// 1 ns. Never fails. The priority applies to this thread (and threads it starts
/// later); the memory lock to the whole process.
pub fn enter_realtime(priority: u8) -> RealtimeReport {
    let mut report = RealtimeReport::default();
    match set_fifo(priority) {
        Ok(()) => report.fifo_priority = Some(priority),
        Err(warning) => report.warnings.push(warning),
    }
    match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
        Ok(()) => report.memory_locked = true,
        Err(errno) => report.warnings.push(mlock_warning(errno)),
    }
    // 1, not 0: zero means "back to the process default" to prctl.
    match nix::sys::prctl::set_timerslack(1) {
        Ok(()) => report.timer_slack_ns = Some(1),
        Err(errno) => report.warnings.push(format!(
            "timer slack not set ({errno:?}); ordinary wake-ups may be up to 50 µs late"
        )),
    }
    report
}

fn set_fifo(priority: u8) -> Result<(), String> {
    let value = ThreadPriorityValue::try_from(priority).map_err(|_| range_warning(priority))?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| match e {
        thread_priority::Error::OS(code) => fifo_warning(Errno::from_raw(code)),
        thread_priority::Error::PriorityNotInRange(_) => range_warning(priority),
        other => format!("real-time priority refused ({other}); jitter will be higher"),
    })
}

fn range_warning(priority: u8) -> String {
    format!("real-time priority {priority} is outside SCHED_FIFO's 1..=99; none taken, jitter will be higher")
}

fn fifo_warning(errno: Errno) -> String {
    match errno {
        Errno::EPERM => "real-time priority refused (EPERM): run as root or grant CAP_SYS_NICE / rtprio in limits.conf; jitter will be higher".to_string(),
        other => format!("real-time priority refused ({other:?}: {}); jitter will be higher", other.desc()),
    }
}

fn mlock_warning(errno: Errno) -> String {
    let fix = match errno {
        Errno::EPERM => "run as root or grant CAP_IPC_LOCK",
        Errno::ENOMEM | Errno::EAGAIN => {
            "raise the memlock limit (ulimit -l unlimited, memlock in limits.conf) or grant CAP_IPC_LOCK"
        }
        _ => "see mlockall(2)",
    };
    format!("memory locking refused ({errno:?}): {fix}; page faults may stall cycles")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_refusal_says_why_and_what_to_do_in_one_line() {
        let eperm = fifo_warning(Errno::EPERM);
        assert!(eperm.starts_with("real-time priority refused (EPERM): "));
        assert!(eperm.contains("CAP_SYS_NICE") && eperm.contains("rtprio"));
        assert!(fifo_warning(Errno::EINVAL).contains("EINVAL"));
        assert!(mlock_warning(Errno::ENOMEM).contains("ulimit -l"));
        assert!(mlock_warning(Errno::EPERM).contains("CAP_IPC_LOCK"));
        for line in [eperm, mlock_warning(Errno::EAGAIN), range_warning(0)] {
            assert!(!line.contains('\n'), "{line}");
        }
    }

    #[test]
    fn an_impossible_priority_is_refused_before_asking_the_kernel() {
        assert_eq!(set_fifo(0), Err(range_warning(0)));
        assert_eq!(set_fifo(100), Err(range_warning(100)));
    }

    #[test]
    fn the_summary_line_names_what_was_obtained() {
        let report = RealtimeReport {
            fifo_priority: Some(80),
            memory_locked: true,
            timer_slack_ns: Some(1),
            warnings: vec![],
        };
        assert!(report.is_realtime());
        assert_eq!(
            report.to_string(),
            "SCHED_FIFO priority 80, memory locked, timer slack 1 ns"
        );
        let refused = RealtimeReport::default();
        assert!(!refused.is_realtime());
        assert!(refused.to_string().starts_with("ordinary scheduling"));
    }
}
