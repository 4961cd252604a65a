//! # odocab-runtime
//!
//! The onboard runtime (seed §4.2.2, digest §5: ORCCAD on VxWorks), rebuilt as
//! deterministic Rust: one synchronous tick every 2 ms reads the vehicle, reacts, and
//! commands it, allocating nothing and never blocking.
//!
//! - [`onboard`]: [`Runtime`], the tick: the frame, the station's requests, the watchdog
//!   and the watch's verdicts in; the estimators updated; the procedure's reaction; the
//!   command out, held to the [`grip`] limit, through the wheel law.
//! - [`executor`], [`clock`], [`realtime`]: the periodic executor on absolute deadlines
//!   (wall clock or lockstep), and the real-time priority it takes when it may;
//!   [`jitter`]: its latency histograms and cycle statistics.
//! - [`backend`]: what the runtime reads and writes, [`VehicleBackend`], and
//!   [`SimBackend`], the simulated vehicle behind it.
//! - [`procedure`]: procedures (TOML or builder) compiled to automata with one reaction
//!   function; [`verify`], the exhaustive checker; [`catalogue`], the verified set a
//!   runtime may run; [`task`] and [`laws`], the tasks a step runs around plain laws.
//! - [`event`] and [`exception`]: what an automaton reacts to, and the three levels of
//!   exceptions; [`watch`]: the speed, standstill and sensors watched every frame.
//! - [`link`]: the station's requests in and the notices out, bounded;
//!   [`telemetry`]: the snapshot published every tick through a triple buffer;
//!   [`tap`]: what a recorder sees of every tick; [`stats`]: what the runtime counts.
//! - [`settings`]: [`RuntimeSettings`], the defaults a Cycab runs with; [`error`]: the
//!   one error type.
//!
//! ```
//! use odocab_model::{Vehicle, WheelLaw};
//! use odocab_runtime::{
//!     Catalogue, Executor, ExecutorSettings, LockstepClock, Pace, Runtime, RuntimeSettings,
//! };
//! use odocab_sim::{SimSettings, Simulator};
//! use std::ops::ControlFlow;
//!
//! // The simulated Cycab in lockstep under the shipped `manual` procedure, no estimator,
//! // for one second: 500 ticks, none late, and nobody drives, so it stands still.
//! let sim = Simulator::new(&Vehicle::cycab(), &SimSettings::quiet(), WheelLaw::Separate, 1)?;
//! let catalogue = Catalogue::shipped()?;
//! let manual = catalogue.index("manual").expect("a shipped procedure");
//! let settings = RuntimeSettings::default();
//! let (mut runtime, _station, _telemetry) =
//!     Runtime::simulated(sim, Pace::Lockstep, settings, catalogue, manual, Vec::new())?;
//! let mut executor = Executor::new(LockstepClock::new(), ExecutorSettings::default())?;
//! let stats = executor.run(|tick| match runtime.tick(tick) {
//!     ControlFlow::Continue(()) if tick.index < 499 => ControlFlow::Continue(()),
//!     _ => ControlFlow::Break(()),
//! });
//! assert_eq!((stats.cycles, stats.deadline_misses), (500, 0));
//! assert_eq!(runtime.stats().cycles, 500);
//! assert_eq!(runtime.in_force().front_speed_m_s, 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod exception;

pub use exception::Level;
pub mod backend;
pub mod catalogue;
pub mod clock;
pub mod error;
pub mod event;
pub mod executor;
pub mod grip;
pub mod jitter;
pub mod laws;
pub mod link;
pub mod onboard;
pub mod procedure;
pub mod realtime;
pub mod settings;
pub mod stats;
pub mod tap;
pub mod task;
pub mod telemetry;
pub mod verify;
pub mod watch;

pub use backend::{BackendFault, Pace, Reading, SimBackend, VehicleBackend};
pub use catalogue::Catalogue;
pub use clock::{Clock, LockstepClock, WallClock};
pub use error::{Result, RuntimeError};
pub use event::{Event, Events};
pub use executor::{Executor, ExecutorSettings, MissPolicy, Tick, DEFAULT_PERIOD};
pub use jitter::{CycleStats, CycleSummary, LatencyHistogram, LatencySummary};
pub use onboard::{Runtime, RuntimeStats};
pub use realtime::{enter_realtime, RealtimeReport};
pub use settings::RuntimeSettings;
pub use tap::{Tap, TickRecord};
pub use telemetry::{telemetry, Telemetry, TelemetryReader};
