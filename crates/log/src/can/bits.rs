//! A DBC signal's bits in a frame's bytes, read and written (leaf module, no I/O).
//!
//! Bit `n` of a frame is bit `n % 8` (0 = least significant) of byte `n / 8`. Intel
//! (little-endian, `@1`) signals start at their least significant bit and go up;
//! Motorola (big-endian, `@0`) ones start at their most significant bit and go down
//! within a byte, then on to the next byte's bit 7 (the DBC's "sawtooth" numbering).

/// Where a signal's bits are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The DBC's start bit.
    pub start: u32,
    /// Width, 1 … 64 bits.
    pub size: u32,
    /// Intel (`@1`) when true, Motorola (`@0`) when false.
    pub little_endian: bool,
}

impl Layout {
    /// The frame bit of each of the signal's bits, most significant first; `None` when
    /// a bit would fall before bit 0 or at or past `len_bytes · 8`.
    fn positions(&self, len_bytes: usize) -> impl Iterator<Item = Option<usize>> + '_ {
        let limit = len_bytes * 8;
        let (start, size) = (self.start as i64, self.size as i64);
        (0..size).map(move |i| {
            let pos = if self.little_endian {
                start + size - 1 - i
            } else {
                // Down from the start bit within its byte, then each next byte from
                // its bit 7 down.
                let (byte, bit) = (start / 8, start % 8);
                if i <= bit {
                    start - i
                } else {
                    let j = i - bit - 1;
                    (byte + 1 + j / 8) * 8 + 7 - j % 8
                }
            };
            usize::try_from(pos).ok().filter(|p| *p < limit)
        })
    }

    /// Whether every bit lies within `len_bytes` bytes.
    pub fn fits(&self, len_bytes: usize) -> bool {
        (1..=64).contains(&self.size) && self.positions(len_bytes).all(|p| p.is_some())
    }

    /// The raw unsigned value, or `None` when the signal does not fit in `data`.
    pub fn extract(&self, data: &[u8]) -> Option<u64> {
        if !(1..=64).contains(&self.size) {
            return None;
        }
        let mut v = 0u64;
        for p in self.positions(data.len()) {
            let p = p?;
            v = (v << 1) | u64::from((data[p / 8] >> (p % 8)) & 1);
        }
        Some(v)
    }

    /// Writes the low `size` bits of `raw` into `data`; false (nothing written) when
    /// the signal does not fit.
    pub fn insert(&self, data: &mut [u8], raw: u64) -> bool {
        if !self.fits(data.len()) {
            return false;
        }
        let positions: Vec<usize> = self.positions(data.len()).flatten().collect();
        for (i, p) in positions.iter().enumerate() {
            let bit = (raw >> (self.size as usize - 1 - i)) & 1;
            let mask = 1u8 << (p % 8);
            if bit == 1 {
                data[p / 8] |= mask;
            } else {
                data[p / 8] &= !mask;
            }
        }
        true
    }
}

/// `raw`'s low `size` bits as a two's complement number.
pub fn sign_extend(raw: u64, size: u32) -> i64 {
    let shift = 64 - size.clamp(1, 64);
    ((raw << shift) as i64) >> shift
}
