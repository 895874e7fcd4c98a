//! The tests of the C API, in one test executable (one link instead of four):
//!
//! * [`api`] — the entry points called from Rust: results equal to the Rust crates', error
//!   codes for misuse;
//! * [`header`] — `include/orient.h` is what cbindgen generates now;
//! * [`c_example`] — `examples/fuse.c` built with the system C compiler equals `orient fuse`;
//! * [`firmware_qemu`] — the f32 EKF on a Cortex-M4F under QEMU equals the host f32 filter.

mod api;
mod c_example;
mod firmware_qemu;
mod header;
