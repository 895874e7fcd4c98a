//! The error type of the device crate.

use orient_protocol::{EncodeError, ErrorReply, RegisterError};
use std::time::Duration;
use thiserror::Error;

/// Everything that can go wrong talking to a device or decoding a capture.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DeviceError {
    /// Reading or writing the port or a file failed.
    #[error("I/O error while {context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Opening or configuring the serial port failed.
    #[error("serial port {port}: {source}")]
    Serial {
        /// Port path.
        port: String,
        /// The underlying error.
        #[source]
        source: serialport::Error,
    },
    /// No answer within the timeout.
    #[error("no answer to {what} within {timeout:?} ({attempts} attempt(s))")]
    Timeout {
        /// The request.
        what: String,
        /// Timeout per attempt.
        timeout: Duration,
        /// Attempts made.
        attempts: u32,
    },
    /// The device answered with an error report (0xFD / 0xFE / 0xFF).
    #[error("device reported {reply:?} for {what}")]
    ErrorReply {
        /// The request.
        what: String,
        /// The report.
        reply: ErrorReply,
    },
    /// The device answered COMMAND_FAILED to a write.
    #[error("device answered COMMAND_FAILED to {what}")]
    WriteFailed {
        /// The request.
        what: String,
    },
    /// The port closed.
    #[error("the port closed (end of file or hang-up) while {0}")]
    Disconnected(String),
    /// A request could not be encoded.
    #[error("cannot encode request: {0}")]
    Encode(#[from] EncodeError),
    /// A reply could not be interpreted.
    #[error("cannot interpret reply: {0}")]
    Register(#[from] RegisterError),
    /// Bad input to a function (e.g. a non-finite calibration value).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

impl DeviceError {
    pub(crate) fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        DeviceError::Io {
            context: context.into(),
            source,
        }
    }
}
