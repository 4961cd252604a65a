//! A Linux SocketCAN interface as a [`CanBus`]: a non-blocking CAN FD raw socket
//! (classic and FD frames), each frame time-stamped by the kernel on receipt.
//! Untested live here (no CAN in this kernel): `docs/can.md` says what to run on a
//! vehicle.

use crate::bus::CanBus;
use odocab_log::can::CanFrame;
use odocab_runtime::backend::BackendFault;
use socketcan::{
    CanAnyFrame, CanDataFrame, CanFdFrame, CanFdSocket, EmbeddedFrame, ExtendedId, Id, Socket,
    StandardId,
};
use std::io::ErrorKind;
use std::time::UNIX_EPOCH;

/// An open SocketCAN interface (`can0`).
pub struct SocketCanBus {
    socket: CanFdSocket,
}

impl SocketCanBus {
    /// Opens `interface` (it must be up: `ip link set can0 up type can bitrate 500000`).
    pub fn open(interface: &str) -> std::io::Result<SocketCanBus> {
        let socket = CanFdSocket::open(interface)?;
        socket.set_nonblocking(true)?;
        Ok(SocketCanBus { socket })
    }
}

fn id_of(id: Id) -> (u32, bool) {
    match id {
        Id::Standard(s) => (u32::from(s.as_raw()), false),
        Id::Extended(e) => (e.as_raw(), true),
    }
}

impl CanBus for SocketCanBus {
    fn recv(&mut self) -> Result<Option<CanFrame>, BackendFault> {
        let (any, at) = match self.socket.read_frame_with_timestamp() {
            Ok(r) => r,
            Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(None),
            Err(_) => return Err(BackendFault::Disconnected),
        };
        let time_ns = at
            .duration_since(UNIX_EPOCH)
            .ok()
            .map(|d| i128::try_from(d.as_nanos()).unwrap_or(i128::MAX));
        let mut frame = CanFrame {
            time_ns,
            id: 0,
            extended: false,
            remote: false,
            error: false,
            fd_flags: None,
            len: 0,
            data: [0; 64],
        };
        let data = match &any {
            CanAnyFrame::Normal(f) => {
                (frame.id, frame.extended) = id_of(f.id());
                f.data()
            }
            CanAnyFrame::Fd(f) => {
                (frame.id, frame.extended) = id_of(f.id());
                frame.fd_flags = Some(u8::from(f.is_brs()) | (u8::from(f.is_esi()) << 1));
                f.data()
            }
            CanAnyFrame::Remote(f) => {
                (frame.id, frame.extended) = id_of(f.id());
                frame.remote = true;
                &[]
            }
            CanAnyFrame::Error(_) => {
                frame.error = true;
                &[]
            }
        };
        let n = data.len().min(64);
        frame.data[..n].copy_from_slice(&data[..n]);
        frame.len = n as u8;
        Ok(Some(frame))
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), BackendFault> {
        let id: Id = if frame.extended {
            ExtendedId::new(frame.id).map(Id::Extended)
        } else {
            u16::try_from(frame.id)
                .ok()
                .and_then(StandardId::new)
                .map(Id::Standard)
        }
        .ok_or(BackendFault::Device("a CAN id out of range"))?;
        let any: CanAnyFrame = match frame.fd_flags {
            None => CanDataFrame::new(id, frame.data())
                .ok_or(BackendFault::Device("a CAN frame over 8 bytes"))?
                .into(),
            Some(_) => CanFdFrame::new(id, frame.data())
                .ok_or(BackendFault::Device("a CAN FD frame of a bad length"))?
                .into(),
        };
        self.socket
            .write_frame(&any)
            .map_err(|_| BackendFault::Device("the CAN socket refused a frame"))
    }
}
