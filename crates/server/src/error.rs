//! The one error type of `odocab-server`.

use std::net::SocketAddr;
use thiserror::Error;

/// What the server can fail on.
#[derive(Debug, Error)]
pub enum ServerError {
    /// A non-loopback address was asked for without saying so.
    #[error(
        "--bind {addr}: not a loopback address; it would expose the vehicle's controls \
         to the network (pass --allow-remote to do so anyway)"
    )]
    RemoteBind {
        /// The address asked for.
        addr: SocketAddr,
    },
    /// A non-loopback `--foxglove` address was asked for without saying so.
    #[error(
        "--foxglove {addr}: not a loopback address; Foxglove clients drive without the \
         token, so anyone who can reach it could drive the vehicle (pass --allow-remote to \
         do so anyway)"
    )]
    RemoteFoxglove {
        /// The address asked for.
        addr: SocketAddr,
    },
    /// The Foxglove bridge could not start (the address in use, not ours…).
    #[error("cannot start the Foxglove bridge on {addr}")]
    Foxglove {
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        #[source]
        source: foxglove::FoxgloveError,
    },
    /// The address cannot be listened on (in use, not ours, no permission).
    #[error("cannot listen on {addr}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The telemetry rate is not a rate the server can keep.
    #[error("--telemetry-hz {0}: expected a rate from 1 to 500 Hz")]
    TelemetryRate(f64),
    /// The rate limit is not a positive rate with a burst of at least one message.
    #[error("rate limit {per_second}/s, burst {burst}: expected a positive rate and a burst of at least 1")]
    RateLimit {
        /// Messages per second, sustained.
        per_second: f64,
        /// Messages at once.
        burst: f64,
    },
    /// The driver token is empty (anyone could drive).
    #[error("the driver token must not be empty")]
    EmptyToken,
    /// The HTTP server failed while serving.
    #[error("serving HTTP")]
    Serve(#[source] std::io::Error),
    /// A thread could not be started.
    #[error("cannot start the {0} thread")]
    Thread(&'static str, #[source] std::io::Error),
    /// The onboard runtime refused to start.
    #[error(transparent)]
    Runtime(#[from] odocab_runtime::RuntimeError),
    /// The onboard loop's thread panicked (the vehicle may not have been braked by it).
    #[error("the onboard loop panicked")]
    OnboardPanicked,
    /// The latency histogram could not be made.
    #[error("latency histogram")]
    Histogram(#[from] hdrhistogram::CreationError),
}

/// Result alias of this crate.
pub type Result<T, E = ServerError> = std::result::Result<T, E>;
