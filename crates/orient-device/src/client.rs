//! A serial-port client: streaming data, register reads and writes, and typed commands that
//! wait for COMMAND_COMPLETE / COMMAND_FAILED with a timeout.
//!
//! The client is generic over the port (`Read + Write`), so it runs on a real serial port
//! ([`Client::open`], through the `serialport` crate), on a pseudo-terminal, or on any byte
//! pipe. Packets that arrive while the client waits for an answer (broadcasts) are kept in an
//! inbox and handed out by [`Client::next_packet`] later, so nothing is lost.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::marker::PhantomData;
use std::time::{Duration, Instant};

use orient_core::{Matrix3, Vector3};
use orient_protocol::devices::um7::{self, BroadcastRates, MiscSettings};
use orient_protocol::request::{encode_batch_read, encode_command, encode_write};
use orient_protocol::{
    CommandCode, Decoder, DecoderStats, Device, MAX_PACKET_LEN, Packet, Reply, Um7, Um7Command,
};

use crate::error::DeviceError;

/// How a command ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandOutcome {
    /// COMMAND_COMPLETE.
    Completed,
    /// COMMAND_FAILED (CF bit set).
    Failed,
    /// The command answered with data (GET_FW_REVISION, BUILD_ID).
    Data(Packet),
}

/// Largest number of unsolicited packets kept while waiting for answers.
pub const INBOX_CAPACITY: usize = 8192;

/// The client. `D` fixes the register map and therefore which commands can be sent.
pub struct Client<D: Device, P: Read + Write> {
    port: P,
    decoder: Decoder,
    inbox: VecDeque<Packet>,
    inbox_dropped: u64,
    /// Timeout for register reads and writes.
    pub register_timeout: Duration,
    /// Timeout for commands (ZERO_GYROS takes a while on a real unit).
    pub command_timeout: Duration,
    /// Extra attempts after a timeout.
    pub retries: u32,
    buf: Vec<u8>,
    _device: PhantomData<D>,
}

impl<D: Device> Client<D, Box<dyn serialport::SerialPort>> {
    /// Opens a serial port (8N1, no flow control) at `baud`.
    pub fn open(path: &str, baud: u32) -> Result<Self, DeviceError> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(10))
            .open()
            .map_err(|source| DeviceError::Serial {
                port: path.to_string(),
                source,
            })?;
        Ok(Self::new(port))
    }
}

impl<D: Device, P: Read + Write> Client<D, P> {
    /// Wraps an open port. The port should have a short read timeout (tens of ms) so that the
    /// client can check its own deadlines.
    pub fn new(port: P) -> Self {
        Self {
            port,
            decoder: Decoder::new(),
            inbox: VecDeque::new(),
            inbox_dropped: 0,
            register_timeout: Duration::from_millis(500),
            command_timeout: Duration::from_secs(3),
            retries: 2,
            buf: vec![0; 4096],
            _device: PhantomData,
        }
    }

    /// The decoder's counters (bytes skipped, checksum failures, …).
    pub fn decoder_stats(&self) -> DecoderStats {
        self.decoder.stats()
    }

    /// Unsolicited packets dropped because the inbox was full.
    pub fn inbox_dropped(&self) -> u64 {
        self.inbox_dropped
    }

    /// The underlying port.
    pub fn port_mut(&mut self) -> &mut P {
        &mut self.port
    }

    fn stash(&mut self, p: Packet) {
        if self.inbox.len() >= INBOX_CAPACITY {
            self.inbox.pop_front();
            self.inbox_dropped += 1;
        }
        self.inbox.push_back(p);
    }

    /// Reads from the port once and decodes; returns the packets completed.
    fn pump(&mut self, out: &mut VecDeque<Packet>) -> Result<(), DeviceError> {
        match self.port.read(&mut self.buf) {
            Ok(0) => Err(DeviceError::Disconnected("reading the port".into())),
            Ok(n) => {
                let mut input = &self.buf[..n];
                while let Some(p) = self.decoder.decode(&mut input) {
                    out.push_back(p);
                }
                Ok(())
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                Ok(())
            }
            Err(e) if is_hang_up(&e) => {
                Err(DeviceError::Disconnected(format!("reading the port ({e})")))
            }
            Err(e) => Err(DeviceError::io("reading the port", e)),
        }
    }

    /// The next packet from the device (unsolicited ones first), or `None` after `timeout`.
    pub fn next_packet(&mut self, timeout: Duration) -> Result<Option<Packet>, DeviceError> {
        if let Some(p) = self.inbox.pop_front() {
            return Ok(Some(p));
        }
        let deadline = Instant::now() + timeout;
        let mut fresh = VecDeque::new();
        loop {
            self.pump(&mut fresh)?;
            if let Some(p) = fresh.pop_front() {
                for q in fresh {
                    self.stash(q);
                }
                return Ok(Some(p));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
        }
    }

    fn send(&mut self, bytes: &[u8], what: &str) -> Result<(), DeviceError> {
        self.port
            .write_all(bytes)
            .and_then(|_| self.port.flush())
            .map_err(|e| DeviceError::io(format!("sending {what}"), e))
    }

    /// Sends `request` and waits for the packet `matcher` accepts (`Some(result)`); others are
    /// stashed. Re-sends after a timeout, `retries` times.
    fn transact<T>(
        &mut self,
        what: &str,
        request: &[u8],
        timeout: Duration,
        mut matcher: impl FnMut(&Packet) -> Option<Result<T, DeviceError>>,
    ) -> Result<T, DeviceError> {
        let attempts = self.retries + 1;
        for _ in 0..attempts {
            self.send(request, what)?;
            let deadline = Instant::now() + timeout;
            let mut fresh = VecDeque::new();
            while Instant::now() < deadline {
                self.pump(&mut fresh)?;
                while let Some(p) = fresh.pop_front() {
                    if let Some(r) = matcher(&p) {
                        for q in fresh {
                            self.stash(q);
                        }
                        return r;
                    }
                    self.stash(p);
                }
            }
        }
        Err(DeviceError::Timeout {
            what: what.to_string(),
            timeout,
            attempts,
        })
    }

    /// Reads `count` (1..=15) consecutive registers.
    pub fn read_registers(
        &mut self,
        address: u8,
        count: usize,
        hidden: bool,
    ) -> Result<Vec<u32>, DeviceError> {
        let mut req = [0u8; MAX_PACKET_LEN];
        let n = encode_batch_read_or_single(address, count, hidden, &mut req)?;
        let what = format!("read of {count} register(s) at 0x{address:02X}");
        let w = what.clone();
        self.transact(
            &what,
            &req[..n],
            self.register_timeout,
            move |p| match Reply::from_packet(p) {
                Reply::Data(d)
                    if d.address() == address
                        && d.word_count() == count
                        && d.packet_type().is_hidden() == hidden =>
                {
                    Some(Ok((0..count).filter_map(|i| d.word(i)).collect()))
                }
                Reply::Error(reply) => Some(Err(DeviceError::ErrorReply {
                    what: w.clone(),
                    reply,
                })),
                _ => None,
            },
        )
    }

    /// Writes consecutive registers (1..=15 words) and waits for COMMAND_COMPLETE.
    pub fn write_registers(
        &mut self,
        address: u8,
        hidden: bool,
        words: &[u32],
    ) -> Result<(), DeviceError> {
        let mut req = [0u8; MAX_PACKET_LEN];
        let n = encode_write(address, hidden, words, &mut req)?;
        let what = format!("write of {} register(s) at 0x{address:02X}", words.len());
        let w = what.clone();
        self.transact(
            &what,
            &req[..n],
            self.register_timeout,
            move |p| match Reply::from_packet(p) {
                Reply::CommandComplete(a) if a == address => Some(Ok(())),
                Reply::CommandFailed(a) if a == address => {
                    Some(Err(DeviceError::WriteFailed { what: w.clone() }))
                }
                Reply::Error(reply) => Some(Err(DeviceError::ErrorReply {
                    what: w.clone(),
                    reply,
                })),
                _ => None,
            },
        )
    }

    /// Sends a command of this device and reports whether it completed or failed (or the data
    /// it returned). A timeout is an error.
    pub fn command(&mut self, command: D::Command) -> Result<CommandOutcome, DeviceError> {
        let code: CommandCode = command.into();
        let address = code.address();
        let mut req = [0u8; MAX_PACKET_LEN];
        let n = encode_command(code, &mut req)?;
        let what = format!("{} command {command:?} (0x{address:02X})", D::NAME);
        let w = what.clone();
        self.transact(
            &what,
            &req[..n],
            self.command_timeout,
            move |p| match Reply::from_packet(p) {
                Reply::CommandComplete(a) if a == address => Some(Ok(CommandOutcome::Completed)),
                Reply::CommandFailed(a) if a == address => Some(Ok(CommandOutcome::Failed)),
                Reply::Data(d) if d.address() == address => Some(Ok(CommandOutcome::Data(d))),
                Reply::Error(reply) => Some(Err(DeviceError::ErrorReply {
                    what: w.clone(),
                    reply,
                })),
                _ => None,
            },
        )
    }
}

/// Whether a read error means the other end is gone: a Linux pty whose master closed and a
/// USB-serial adapter that was unplugged report EIO (or EPIPE, ENXIO, ENODEV), not a
/// zero-length read.
fn is_hang_up(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::BrokenPipe
            | ErrorKind::ConnectionReset
            | ErrorKind::ConnectionAborted
            | ErrorKind::NotConnected
            | ErrorKind::UnexpectedEof
    ) || e
        .raw_os_error()
        .is_some_and(|c| [libc::EIO, libc::EPIPE, libc::ENXIO, libc::ENODEV].contains(&c))
}

fn encode_batch_read_or_single(
    address: u8,
    count: usize,
    hidden: bool,
    out: &mut [u8],
) -> Result<usize, DeviceError> {
    if count == 1 {
        Ok(orient_protocol::request::encode_read(address, hidden, out)?)
    } else {
        Ok(encode_batch_read(address, count, hidden, out)?)
    }
}

/// The UM7 configuration registers, decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Um7Config {
    /// `CREG_COM_SETTINGS` word.
    pub com_settings: u32,
    /// Main-port baud rate from `CREG_COM_SETTINGS.BAUD_RATE`.
    pub baud_rate: Option<u32>,
    /// Binary broadcast rates (`CREG_COM_RATES1..6`).
    pub rates: BroadcastRates,
    /// `CREG_COM_RATES7` (NMEA rate codes) word.
    pub nmea_rates: u32,
    /// `CREG_MISC_SETTINGS`.
    pub misc: MiscSettings,
    /// Home north, east, up.
    pub home: [f32; 3],
    /// Gyro trim x, y, z.
    pub gyro_trim: [f32; 3],
    /// Soft-iron matrix, row-major.
    pub mag_cal: [[f32; 3]; 3],
    /// Hard-iron bias.
    pub mag_bias: [f32; 3],
    /// Accelerometer calibration matrix, row-major.
    pub accel_cal: [[f32; 3]; 3],
    /// Accelerometer bias.
    pub accel_bias: [f32; 3],
}

/// Firmware identification.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Um7Info {
    /// Firmware revision, e.g. "U72B".
    pub firmware: String,
    /// `(major, minor, build)` from BUILD_ID where the firmware supports it.
    pub build_id: Option<(u8, u8, u16)>,
}

fn f(w: u32) -> f32 {
    f32::from_bits(w)
}

fn mat_words(m: &Matrix3<f64>) -> Result<[u32; 9], DeviceError> {
    let mut w = [0u32; 9];
    for r in 0..3 {
        for c in 0..3 {
            w[3 * r + c] = finite_f32(m[(r, c)])?.to_bits();
        }
    }
    Ok(w)
}

fn vec_words(v: &Vector3<f64>) -> Result<[u32; 3], DeviceError> {
    Ok([
        finite_f32(v.x)?.to_bits(),
        finite_f32(v.y)?.to_bits(),
        finite_f32(v.z)?.to_bits(),
    ])
}

fn finite_f32(x: f64) -> Result<f32, DeviceError> {
    let y = x as f32;
    if y.is_finite() {
        Ok(y)
    } else {
        Err(DeviceError::InvalidArgument(format!(
            "calibration value {x} is not a finite float32"
        )))
    }
}

fn expect_completed(o: CommandOutcome, what: &str) -> Result<CommandOutcome, DeviceError> {
    match o {
        CommandOutcome::Data(_) => Err(DeviceError::InvalidArgument(format!(
            "{what}: unexpected data reply"
        ))),
        other => Ok(other),
    }
}

impl<P: Read + Write> Client<Um7, P> {
    /// GET_FW_REVISION (and BUILD_ID where supported).
    pub fn info(&mut self) -> Result<Um7Info, DeviceError> {
        let firmware = match self.command(Um7Command::GetFwRevision)? {
            CommandOutcome::Data(p) => {
                let w = p.word(0).unwrap_or(0).to_be_bytes();
                String::from_utf8_lossy(&w).into_owned()
            }
            other => {
                return Err(DeviceError::InvalidArgument(format!(
                    "GET_FW_REVISION answered {other:?} instead of data"
                )));
            }
        };
        let build_id = match self.command(Um7Command::BuildId) {
            Ok(CommandOutcome::Data(p)) => p.word(0).map(|w| {
                let b = w.to_be_bytes();
                (b[0], b[1], u16::from_be_bytes([b[2], b[3]]))
            }),
            _ => None,
        };
        Ok(Um7Info { firmware, build_id })
    }

    /// Reads and decodes every configuration register (0x00-0x26).
    pub fn read_config(&mut self) -> Result<Um7Config, DeviceError> {
        let mut w = self.read_registers(0x00, 15, false)?;
        w.extend(self.read_registers(0x0F, 15, false)?);
        w.extend(self.read_registers(0x1E, 9, false)?);
        let m3 = |s: usize| {
            [
                [f(w[s]), f(w[s + 1]), f(w[s + 2])],
                [f(w[s + 3]), f(w[s + 4]), f(w[s + 5])],
                [f(w[s + 6]), f(w[s + 7]), f(w[s + 8])],
            ]
        };
        let v3 = |s: usize| [f(w[s]), f(w[s + 1]), f(w[s + 2])];
        Ok(Um7Config {
            com_settings: w[0],
            baud_rate: um7::baud_rate((w[0] >> 28) as u8),
            rates: BroadcastRates::from_words([w[1], w[2], w[3], w[4], w[5], w[6]]),
            nmea_rates: w[7],
            misc: MiscSettings::from_word(w[8]),
            home: v3(0x09),
            gyro_trim: v3(0x0C),
            mag_cal: m3(0x0F),
            mag_bias: v3(0x18),
            accel_cal: m3(0x1B),
            accel_bias: v3(0x24),
        })
    }

    /// Writes the binary broadcast rates (`CREG_COM_RATES1..6`).
    pub fn set_broadcast_rates(&mut self, rates: &BroadcastRates) -> Result<(), DeviceError> {
        self.write_registers(um7::CREG_COM_RATES1, false, &rates.to_words())
    }

    /// ZERO_GYROS (keep the unit still).
    pub fn zero_gyros(&mut self) -> Result<CommandOutcome, DeviceError> {
        let o = self.command(Um7Command::ZeroGyros)?;
        expect_completed(o, "ZERO_GYROS")
    }

    /// SET_MAG_REFERENCE (current heading becomes north).
    pub fn set_mag_reference(&mut self) -> Result<CommandOutcome, DeviceError> {
        let o = self.command(Um7Command::SetMagReference)?;
        expect_completed(o, "SET_MAG_REFERENCE")
    }

    /// FLASH_COMMIT (save the configuration).
    pub fn flash_commit(&mut self) -> Result<CommandOutcome, DeviceError> {
        let o = self.command(Um7Command::FlashCommit)?;
        expect_completed(o, "FLASH_COMMIT")
    }

    /// RESET_TO_FACTORY.
    pub fn reset_to_factory(&mut self) -> Result<CommandOutcome, DeviceError> {
        let o = self.command(Um7Command::ResetToFactory)?;
        expect_completed(o, "RESET_TO_FACTORY")
    }

    /// Writes `CREG_MAG_CAL` (soft iron, row-major) and `CREG_MAG_BIAS` (hard iron).
    pub fn write_mag_calibration(
        &mut self,
        matrix: &Matrix3<f64>,
        bias: &Vector3<f64>,
    ) -> Result<(), DeviceError> {
        let (m, b) = (mat_words(matrix)?, vec_words(bias)?);
        self.write_registers(um7::CREG_MAG_CAL, false, &m)?;
        self.write_registers(um7::CREG_MAG_BIAS, false, &b)
    }

    /// Writes `CREG_ACCEL_CAL` (row-major) and `CREG_ACCEL_BIAS`.
    pub fn write_accel_calibration(
        &mut self,
        matrix: &Matrix3<f64>,
        bias: &Vector3<f64>,
    ) -> Result<(), DeviceError> {
        let (m, b) = (mat_words(matrix)?, vec_words(bias)?);
        self.write_registers(um7::CREG_ACCEL_CAL, false, &m)?;
        self.write_registers(um7::CREG_ACCEL_BIAS, false, &b)
    }
}
