//! CAN bus data: candump's text logs ([`candump`]), DBC files and the bit-level
//! decoding and encoding of their signals ([`dbc`], [`bits`]); a candump log read as a
//! run through a CAN mapping (`run_csv::Mapping` with a `dbc` key, see
//! `docs/formats.md`, "CAN logs"); the frames of a vehicle's sensors and actuators
//! ([`vehicle`]) for a CAN backend.

pub mod bits;
pub mod candump;
pub mod dbc;
pub(crate) mod rows;
pub mod vehicle;
pub mod write;

/// One CAN or CAN FD frame, as candump logs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanFrame {
    /// The log's timestamp, ns since its epoch (`None` in candump's untimed ASCII form).
    pub time_ns: Option<i128>,
    /// The identifier: 11 bits, or 29 when `extended`.
    pub id: u32,
    /// A 29-bit identifier.
    pub extended: bool,
    /// A remote request (no data).
    pub remote: bool,
    /// An error frame (CAN_ERR_FLAG): `id` holds its error class.
    pub error: bool,
    /// A CAN FD frame, with its flags nibble (BRS = 1, ESI = 2).
    pub fd_flags: Option<u8>,
    /// Data length, bytes (0 … 8; CAN FD up to 64).
    pub len: u8,
    /// The data, `len` bytes used.
    pub data: [u8; 64],
}

impl CanFrame {
    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..usize::from(self.len).min(64)]
    }
}
