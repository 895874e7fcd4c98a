//! The UM6/UM7/GP9 `snp` packet decoder (`orient_protocol::Decoder`) in caller memory: bytes in
//! any chunking in, checksum-verified packets out, resynchronising on its own (UM7 datasheet
//! rev. 1.6, "UART serial packet structure").
//!
//! ```c
//! size_t used;
//! OrientPacket p;
//! while (len > 0) {
//!     if (orient_decoder_decode(dec, bytes, len, &used, &p) == ORIENT_STATUS_OK) handle(&p);
//!     bytes += used; len -= used;
//! }
//! ```

use crate::{OrientStatus, guard, slot_init, slot_mut, slot_ref, write_opt};
use core::ffi::c_void;
use orient_protocol::Decoder;
use orient_protocol::packet::{MAX_DATA_LEN, Packet};

/// The largest data field of a packet, bytes (15 registers of 4 bytes).
pub const ORIENT_PACKET_MAX_DATA: usize = 60;
const _: () = assert!(ORIENT_PACKET_MAX_DATA == MAX_DATA_LEN);

/// One checksum-verified packet.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OrientPacket {
    /// The packet-type byte (bit 7 has data, 6 batch, 5:2 batch length, 1 hidden, 0 command
    /// failed).
    pub packet_type: u8,
    /// The (first) register address.
    pub address: u8,
    /// Bytes used in `data`: 0, 4 or 4 × batch length.
    pub data_len: u8,
    /// The register data, big-endian 32-bit words.
    pub data: [u8; ORIENT_PACKET_MAX_DATA],
}

impl From<&Packet> for OrientPacket {
    fn from(p: &Packet) -> Self {
        let mut data = [0; ORIENT_PACKET_MAX_DATA];
        let d = p.data();
        data[..d.len()].copy_from_slice(d);
        Self {
            packet_type: p.packet_type().0,
            address: p.address(),
            data_len: d.len() as u8,
            data,
        }
    }
}

/// The decoder's counters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OrientDecoderStats {
    /// Bytes given to the decoder.
    pub bytes_in: u64,
    /// Packets emitted.
    pub packets: u64,
    /// Bytes in emitted packets.
    pub packet_bytes: u64,
    /// Bytes that belonged to no packet.
    pub bytes_skipped: u64,
    /// Candidate packets whose checksum did not match.
    pub checksum_failures: u64,
    /// Headers followed by a malformed packet-type byte.
    pub malformed_headers: u64,
}

/// Tag word of a decoder ("DEC1").
const TAG_DEC: u32 = 0x3143_4544;

/// Bytes of memory a decoder needs.
#[unsafe(no_mangle)]
pub extern "C" fn orient_decoder_size() -> usize {
    crate::slot_size::<Decoder>()
}

/// Alignment of a decoder's memory, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn orient_decoder_align() -> usize {
    crate::slot_align::<Decoder>()
}

/// Creates an empty decoder in `mem`.
///
/// # Safety
/// `mem` is null or writable for `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_decoder_init(mem: *mut c_void, len: usize) -> OrientStatus {
    // SAFETY: forwarded contract.
    guard(|| unsafe { slot_init(mem, len, TAG_DEC, Decoder::new()) })
}

/// Feeds bytes from `bytes[0..len]` until a packet completes: returns `ORIENT_STATUS_OK` with
/// the packet in `packet`, or `ORIENT_STATUS_NEED_MORE` when the input is used up (partial
/// packets are kept for the next call). `*consumed` (unless null) is the number of bytes taken
/// from the input; call again with the rest. `bytes` may be null when `len` is 0.
///
/// # Safety
/// `dec` is null or memory given to [`orient_decoder_init`]; `bytes` null or readable for
/// `len` bytes; `consumed` and `packet` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_decoder_decode(
    dec: *mut c_void,
    bytes: *const u8,
    len: usize,
    consumed: *mut usize,
    packet: *mut OrientPacket,
) -> OrientStatus {
    guard(|| {
        // SAFETY: null or writable (caller).
        unsafe { write_opt(consumed, 0) };
        if packet.is_null() || (bytes.is_null() && len > 0) {
            return OrientStatus::ErrNull;
        }
        // SAFETY: forwarded contract.
        let d = match unsafe { slot_mut::<Decoder>(dec, TAG_DEC) } {
            Ok(d) => d,
            Err(e) => return e,
        };
        let all: &[u8] = if len == 0 {
            &[]
        } else {
            // SAFETY: non-null, readable for len bytes (caller).
            unsafe { core::slice::from_raw_parts(bytes, len) }
        };
        let mut rest = all;
        let got = d.decode(&mut rest);
        // SAFETY: null or writable (caller).
        unsafe { write_opt(consumed, all.len() - rest.len()) };
        // SAFETY: non-null (checked), writable (caller).
        unsafe { packet_out(got, packet) }
    })
}

/// Writes a completed packet: `Ok`, or `NeedMore` when there is none.
///
/// # Safety
/// `packet` is non-null and writable.
unsafe fn packet_out(got: Option<Packet>, packet: *mut OrientPacket) -> OrientStatus {
    match got {
        Some(p) => {
            // SAFETY: the caller's contract.
            unsafe { packet.write(OrientPacket::from(&p)) };
            OrientStatus::Ok
        }
        None => OrientStatus::NeedMore,
    }
}

/// End of stream: abandons the buffered partial packet and returns the complete packets hidden
/// in its tail one per call (`ORIENT_STATUS_OK`), then `ORIENT_STATUS_NEED_MORE` with the
/// buffer empty.
///
/// # Safety
/// As [`orient_decoder_decode`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_decoder_finish(
    dec: *mut c_void,
    packet: *mut OrientPacket,
) -> OrientStatus {
    guard(|| {
        if packet.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: forwarded contract.
        let d = match unsafe { slot_mut::<Decoder>(dec, TAG_DEC) } {
            Ok(d) => d,
            Err(e) => return e,
        };
        // SAFETY: non-null (checked), writable (caller).
        unsafe { packet_out(d.finish(), packet) }
    })
}

/// The decoder's counters so far.
///
/// # Safety
/// `dec` as [`orient_decoder_decode`]; `out` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_decoder_stats(
    dec: *const c_void,
    out: *mut OrientDecoderStats,
) -> OrientStatus {
    guard(|| {
        if out.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: forwarded contract.
        let s = match unsafe { slot_ref::<Decoder>(dec, TAG_DEC) } {
            Ok(d) => d.stats(),
            Err(e) => return e,
        };
        let c = OrientDecoderStats {
            bytes_in: s.bytes_in,
            packets: s.packets,
            packet_bytes: s.packet_bytes,
            bytes_skipped: s.bytes_skipped,
            checksum_failures: s.checksum_failures,
            malformed_headers: s.malformed_headers,
        };
        // SAFETY: non-null, writable (caller).
        unsafe { out.write(c) };
        OrientStatus::Ok
    })
}

/// Register word `i` of a packet (big-endian bytes `4i..4i+4` of the data), or
/// `ORIENT_STATUS_ERR_INVALID_ARGUMENT` beyond its data.
///
/// # Safety
/// `packet` null or valid; `out` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn orient_packet_word(
    packet: *const OrientPacket,
    i: usize,
    out: *mut u32,
) -> OrientStatus {
    guard(|| {
        if packet.is_null() || out.is_null() {
            return OrientStatus::ErrNull;
        }
        // SAFETY: non-null, valid (caller).
        let p = unsafe { &*packet };
        let n = (p.data_len as usize).min(ORIENT_PACKET_MAX_DATA) / 4;
        if i >= n {
            return OrientStatus::ErrInvalidArgument;
        }
        let w = u32::from_be_bytes([
            p.data[4 * i],
            p.data[4 * i + 1],
            p.data[4 * i + 2],
            p.data[4 * i + 3],
        ]);
        // SAFETY: non-null, writable (caller).
        unsafe { out.write(w) };
        OrientStatus::Ok
    })
}
