//! The bus the backend reads and writes: a log replayed or a SocketCAN interface.

use odocab_log::can::CanFrame;
use odocab_runtime::backend::BackendFault;

/// A CAN bus: frames received and sent, without blocking.
pub trait CanBus {
    /// The next frame waiting, time-stamped on receipt; `Ok(None)` when none is.
    fn recv(&mut self) -> Result<Option<CanFrame>, BackendFault>;
    /// Sends one frame.
    fn send(&mut self, frame: &CanFrame) -> Result<(), BackendFault>;
}
