//! Robot procedures (digest §5): a declarative [`Description`] compiled into an
//! [`Automaton`] whose one reaction function both drives the runtime and is explored
//! exhaustively by [`crate::verify`]; the shipped procedures in [`shipped`].

pub mod automaton;
pub mod description;
pub mod shipped;

pub use automaton::{Actuation, Automaton, Context, Outcome, Position, Reaction, State};
pub use description::{Description, Handling, Step, StepBody, TaskKind};
