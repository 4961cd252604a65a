//! The one error type of `odocab-sim`.

use odocab_model::ModelError;
use thiserror::Error;

/// What the simulator refuses.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The simulator's TOML could not be parsed, or has an unknown or mistyped key.
    #[error("simulator config: {0}")]
    Toml(String),
    /// A simulator setting is impossible; `key` is its dotted TOML key.
    #[error("simulator config: {key}: {message}")]
    Config {
        /// The dotted key, e.g. `tyre.friction`.
        key: String,
        /// What was expected and what was found.
        message: String,
    },
    /// No scenario of that name.
    #[error("unknown scenario {name:?}; scenarios: {known}")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// The names there are, comma separated.
        known: String,
    },
    /// A scenario's script asks for what the vehicle cannot do.
    #[error("scenario {scenario}: {reason}")]
    Script {
        /// The scenario's name.
        scenario: String,
        /// What the vehicle model refused.
        reason: ModelError,
    },
    /// A fault schedule could not be read or is impossible: the entry (`fault[2].wheel`,
    /// counted from 0), with the TOML's line and column when it came from a file.
    #[error("fault schedule: {0}")]
    FaultSchedule(String),
    /// A command-line fault spec is malformed.
    #[error("fault spec {spec:?}: {message}")]
    FaultSpec {
        /// The spec as given.
        spec: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A scheduled fault concerns a wheel, encoder or motor the vehicle does not have.
    #[error("fault[{index}] {fault}: {message}")]
    FaultVehicle {
        /// The fault's place in its schedule, from 0.
        index: usize,
        /// The fault, in spec form.
        fault: String,
        /// What the vehicle lacks.
        message: String,
    },
    /// The vehicle model refused something.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Result alias of this crate.
pub type Result<T, E = SimError> = std::result::Result<T, E>;
