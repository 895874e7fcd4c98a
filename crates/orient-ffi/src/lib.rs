//! # orient-ffi
//!
//! The C API of **orient**: the orientation EKF in `f32` and `f64`, the AN-1008 calibration
//! models and the UM6/UM7/GP9 packet decoder, callable from C through the generated header
//! `include/orient.h` (cbindgen; `tests/ffi/header.rs` fails when it is stale).
//!
//! ## Rules of the interface
//! * **Caller-provided memory, no allocation.** Every object (filter, calibration model,
//!   decoder) lives in memory the caller owns: ask `orient_*_size()` and `orient_*_align()`,
//!   provide a buffer (static, stack or heap) and call `orient_*_init(mem, len, …)`. Nothing is
//!   ever freed; an object is dropped by forgetting its memory. Objects hold no pointers, so a
//!   buffer may be copied byte for byte (a snapshot of a filter).
//! * **Error codes, not aborts.** Every entry that can fail returns an [`OrientStatus`]:
//!   null pointers, a buffer that is too small or misaligned, memory that was not initialised by
//!   the matching `init` (a tag word is checked; this catches common mistakes, not every
//!   stray pointer), settings out of range and singular calibration matrices are reported.
//! * **No panic crosses the boundary.** The code behind the entry points is written not to
//!   panic on any input the checks above let through (fixed-size arrays, no slicing or
//!   indexing by input values, non-finite samples rejected by the filter itself); the tests
//!   exercise it, but the compiler still emits bounds-check panics, so this is not proven.
//!   With the `std` feature (the default, host builds) every entry point runs under
//!   `catch_unwind` and turns a panic into [`OrientStatus::ErrPanic`]. Without `std`
//!   (firmware) there is no unwinding: build with `panic = "abort"` (the default of the
//!   `thumbv*-none-*` targets); a panic then ends in the firmware's panic handler — the
//!   `panic-handler` feature adds one that stops in a loop, for C firmware without a Rust one.
//! * **Units and conventions** are those of the Rust crates: rad/s, m/s², µT (NaN: no
//!   magnetometer sample), seconds; quaternions `(w, x, y, z)`, Hamilton, sensor-to-earth; Euler
//!   angles yaw-pitch-roll Z-Y-X in degrees (CH Robotics AN-1005); earth frame NED, ENU or NWU
//!   ([`ORIENT_FRAME_NED`], …).
//! * Time stamps are always `double` (an `f32` time loses milliseconds after a few hours).
//!
//! The functions are `unsafe extern "C"`: their pointer arguments must be null or point to
//! valid objects of the documented type and size.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

use core::ffi::c_void;
use core::mem::{align_of, size_of};
use orient_core::frame::EarthFrame;

pub mod calibration;
pub mod decoder;
pub mod ekf;

/// The result of a call. Zero is success, negative values are errors, positive values are
/// non-error outcomes of specific calls.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientStatus {
    /// Success.
    Ok = 0,
    /// The decoder used up its input without completing a packet (not an error).
    NeedMore = 1,
    /// The filter has not processed a sample yet, so there is no estimate (not an error).
    NoEstimate = 2,
    /// A required pointer was null.
    ErrNull = -1,
    /// The buffer given to an `init` is smaller than `orient_*_size()`.
    ErrBufferTooSmall = -2,
    /// The buffer is not aligned to `orient_*_align()`.
    ErrMisaligned = -3,
    /// The object was not initialised by the matching `init` (its tag word does not match).
    ErrNotInitialised = -4,
    /// An argument is out of range (unknown frame, NaN setting, polynomial order, …).
    ErrInvalidArgument = -5,
    /// A calibration matrix is singular or not finite, or a sensitivity is zero.
    ErrSingular = -6,
    /// The library panicked (a bug); the object may be in any state: initialise it again.
    ErrPanic = -7,
}

/// Earth frame North-East-Down (the CH Robotics devices' frame; the default).
pub const ORIENT_FRAME_NED: u32 = 0;
/// Earth frame East-North-Up.
pub const ORIENT_FRAME_ENU: u32 = 1;
/// Earth frame North-West-Up.
pub const ORIENT_FRAME_NWU: u32 = 2;

/// Bytes that hold a `double` filter on every target (`orient_ekf_f64_size()` is the exact
/// need, at most this), for static buffers; the build fails if the filter outgrows it.
pub const ORIENT_EKF_F64_MEM_MAX: usize = 4096;
/// Bytes that hold a `float` filter on every target, as [`ORIENT_EKF_F64_MEM_MAX`].
pub const ORIENT_EKF_F32_MEM_MAX: usize = 2560;
/// Bytes that hold a prepared calibration on every target.
pub const ORIENT_CALIBRATION_MEM_MAX: usize = 4096;
/// Bytes that hold a decoder on every target.
pub const ORIENT_DECODER_MEM_MAX: usize = 256;
/// An alignment that suits every object (`_Alignas(ORIENT_MEM_ALIGN)` on a static buffer).
pub const ORIENT_MEM_ALIGN: usize = 8;

const _: () = {
    use orient_core::models::ImuModel;
    assert!(slot_size::<ekf::EkfState<f64>>() <= ORIENT_EKF_F64_MEM_MAX);
    assert!(slot_size::<ekf::EkfState<f32>>() <= ORIENT_EKF_F32_MEM_MAX);
    assert!(slot_size::<ImuModel<f64>>() <= ORIENT_CALIBRATION_MEM_MAX);
    assert!(slot_size::<orient_protocol::Decoder>() <= ORIENT_DECODER_MEM_MAX);
    assert!(slot_align::<ekf::EkfState<f64>>() <= ORIENT_MEM_ALIGN);
    assert!(slot_align::<ekf::EkfState<f32>>() <= ORIENT_MEM_ALIGN);
    assert!(slot_align::<ImuModel<f64>>() <= ORIENT_MEM_ALIGN);
    assert!(slot_align::<orient_protocol::Decoder>() <= ORIENT_MEM_ALIGN);
};

/// The version of this library, `major * 10000 + minor * 100 + patch`.
pub const ORIENT_VERSION: u32 = 100;

/// The frame a C frame code names.
pub(crate) fn frame_from_code(code: u32) -> Option<EarthFrame> {
    match code {
        ORIENT_FRAME_NED => Some(EarthFrame::Ned),
        ORIENT_FRAME_ENU => Some(EarthFrame::Enu),
        ORIENT_FRAME_NWU => Some(EarthFrame::Nwu),
        _ => None,
    }
}

/// The C frame code of a frame.
pub(crate) fn frame_code(f: EarthFrame) -> u32 {
    match f {
        EarthFrame::Ned => ORIENT_FRAME_NED,
        EarthFrame::Enu => ORIENT_FRAME_ENU,
        EarthFrame::Nwu => ORIENT_FRAME_NWU,
    }
}

/// Runs `f`, turning a panic into [`OrientStatus::ErrPanic`] where unwinding exists.
#[inline]
pub(crate) fn guard<F: FnOnce() -> OrientStatus>(f: F) -> OrientStatus {
    #[cfg(feature = "std")]
    {
        std::panic::catch_unwind(core::panic::AssertUnwindSafe(f)).unwrap_or(OrientStatus::ErrPanic)
    }
    #[cfg(not(feature = "std"))]
    {
        f()
    }
}

/// An object in caller memory: a tag word that says which kind (and that `init` ran), then
/// the object.
#[repr(C)]
pub(crate) struct Slot<S> {
    tag: u32,
    value: S,
}

/// Size of the slot for `S`, bytes.
pub(crate) const fn slot_size<S>() -> usize {
    size_of::<Slot<S>>()
}

/// Alignment of the slot for `S`, bytes.
pub(crate) const fn slot_align<S>() -> usize {
    align_of::<Slot<S>>()
}

/// Checks `mem` and `len` for an `S` and moves `value` in.
///
/// # Safety
/// `mem` is null or valid for writes of `len` bytes.
pub(crate) unsafe fn slot_init<S>(
    mem: *mut c_void,
    len: usize,
    tag: u32,
    value: S,
) -> OrientStatus {
    if mem.is_null() {
        return OrientStatus::ErrNull;
    }
    if len < slot_size::<S>() {
        return OrientStatus::ErrBufferTooSmall;
    }
    if !(mem as usize).is_multiple_of(slot_align::<S>()) {
        return OrientStatus::ErrMisaligned;
    }
    // SAFETY: non-null, large enough and aligned (checked above); the caller guarantees it is
    // writable. `write` does not read or drop the old bytes.
    unsafe { core::ptr::write(mem.cast::<Slot<S>>(), Slot { tag, value }) };
    OrientStatus::Ok
}

/// The object in `mem`, if `mem` is non-null, aligned and carries `tag`.
///
/// # Safety
/// `mem` is null or points to at least `slot_size::<S>()` readable bytes that are either an
/// object initialised by [`slot_init`] or memory whose first word differs from `tag`.
pub(crate) unsafe fn slot_ref<'a, S>(mem: *const c_void, tag: u32) -> Result<&'a S, OrientStatus> {
    if mem.is_null() {
        return Err(OrientStatus::ErrNull);
    }
    if !(mem as usize).is_multiple_of(slot_align::<S>()) {
        return Err(OrientStatus::ErrMisaligned);
    }
    let slot = mem.cast::<Slot<S>>();
    // SAFETY: aligned and readable (caller); the tag is the first field of a repr(C) struct.
    let t = unsafe { core::ptr::read_volatile(core::ptr::addr_of!((*slot).tag)) };
    if t != tag {
        return Err(OrientStatus::ErrNotInitialised);
    }
    // SAFETY: the tag says `init` wrote an `S` here.
    Ok(unsafe { &(*slot).value })
}

/// As [`slot_ref`], mutable.
///
/// # Safety
/// As [`slot_ref`], and no other reference to the object is alive during the call.
pub(crate) unsafe fn slot_mut<'a, S>(
    mem: *mut c_void,
    tag: u32,
) -> Result<&'a mut S, OrientStatus> {
    // SAFETY: forwarded contract.
    unsafe { slot_ref::<S>(mem, tag) }?;
    // SAFETY: checked above; exclusive by the caller's contract.
    Ok(unsafe { &mut (*mem.cast::<Slot<S>>()).value })
}

/// Writes `v` to `out` when `out` is not null.
///
/// # Safety
/// `out` is null or valid for a write of `T`.
pub(crate) unsafe fn write_opt<T>(out: *mut T, v: T) {
    if !out.is_null() {
        // SAFETY: non-null and valid (caller).
        unsafe { out.write(v) };
    }
}

/// The version of the library ([`ORIENT_VERSION`] of the build).
#[unsafe(no_mangle)]
pub extern "C" fn orient_version() -> u32 {
    ORIENT_VERSION
}

#[cfg(all(not(feature = "std"), feature = "panic-handler"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Unreachable by design (see the crate documentation); stop where a debugger finds it.
    loop {
        core::hint::spin_loop();
    }
}
