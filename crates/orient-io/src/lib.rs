//! # orient-io
//!
//! The file formats of **orient**:
//!
//! * [`atomic`] — [`atomic::AtomicFile`]: temporary file renamed over the target when
//!   complete; every writer of orient uses it.
//! * [`log`] — the project's one CSV IMU log format: [`log::LogReader`] (streaming,
//!   header-driven, unit-converting, with line-precise errors and gap reports) and
//!   [`log::LogWriter`] (atomic: temporary file renamed on [`log::LogWriter::finish`]).
//! * [`bag`] — robot recordings read as logs (ROS 2 MCAP, with `.db3` and ROS 1 `.bag`
//!   recognised) through [`log::LogReader::open`], and the MCAP writer of fused estimates.
//! * [`calfile`] — the versioned TOML calibration file, converted to and from
//!   [`orient_core::models::ImuModel`].
#![deny(missing_docs)]

pub mod atomic;
pub mod bag;
pub mod calfile;
pub mod log;
pub mod num;
