//! The f32 EKF on a Cortex-M4F (QEMU `mps2-an386`): runs the default filter over the log that
//! `build.rs` compiled in and prints, over semihosting (ARM "Semihosting for AArch32 and
//! AArch64", SYS_WRITE and SYS_EXIT), one line per update with the quaternion's f32 bit
//! patterns, then the cost figures:
//!
//! * `# ticks` — SysTick ticks per update (sum, max) and those of an empty measurement, and the
//!   ticks of a calibration loop of known instruction count. Under QEMU's `-icount shift=0`
//!   each instruction advances the virtual clock by 1 ns and SysTick counts that clock, so ticks
//!   convert to instructions (the host test does the arithmetic). These are instructions, not
//!   Cortex-M4 cycles: loads, FPU divisions and square roots and taken branches cost more
//!   than one cycle on silicon.
//! * `# stack` — the peak stack depth of one update, found by painting the stack below `main`'s
//!   frame with a pattern and looking for the deepest overwritten word after a second pass.
//! * `# state` — `size_of` of the filter state (in `main`'s frame, outside the painted stack).
//!
//! The `baseline` feature passes the input through instead of filtering (the same program
//! otherwise), so that the filter's flash is the difference of the two images.
#![no_std]
#![no_main]

use core::fmt::Write;
use core::ptr::{read_volatile, write_volatile};
use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::{debug, hio};

/// One compiled-in row: time stamp and 9 sensor values (f32 bits).
pub struct Row {
    t_s: f64,
    v: [u32; 9],
}

include!(concat!(env!("OUT_DIR"), "/log.rs"));

// SysTick registers (ARMv7-M Architecture Reference Manual, B3.3).
const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;

fn ticks() -> u32 {
    // SAFETY: SysTick's current-value register, always readable.
    unsafe { read_volatile(SYST_CVR) }
}

/// Ticks elapsed between two readings of the 24-bit down counter.
fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// Instructions of [`spin`]'s loop per iteration (`subs`, `bne`).
const SPIN_INSNS_PER_ITER: u32 = 2;
const SPIN_ITERS: u32 = 1_000_000;

#[inline(never)]
fn spin(n: u32) {
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n => _, options(nomem, nostack));
    }
}

/// A line buffer, so that each output line is one semihosting call.
struct Line {
    buf: [u8; 96],
    len: usize,
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let b = s.as_bytes();
        let end = self.len + b.len();
        if end > self.buf.len() {
            return Err(core::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(b);
        self.len = end;
        Ok(())
    }
}

fn emit(out: &mut hio::HostStream, args: core::fmt::Arguments) {
    let mut l = Line {
        buf: [0; 96],
        len: 0,
    };
    if l.write_fmt(args).is_err() || out.write_all(&l.buf[..l.len]).is_err() {
        fail();
    }
}

fn fail() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        core::hint::spin_loop();
    }
}

fn sample(r: &Row) -> orient_core::ImuSample<f32> {
    let v = |i: usize| {
        orient_core::Vector3::new(
            f32::from_bits(r.v[i]),
            f32::from_bits(r.v[i + 1]),
            f32::from_bits(r.v[i + 2]),
        )
    };
    let mag = v(6);
    orient_core::ImuSample {
        t_s: r.t_s,
        gyr: v(0),
        acc: v(3),
        mag: (!mag.iter().any(|x| x.is_nan())).then_some(mag),
        temp_c: None,
    }
}

#[cfg(not(feature = "baseline"))]
mod filter {
    use orient_core::filter::OrientationFilter;
    use orient_filters::ekf::{Ekf, EkfSettings};

    pub type State = Ekf<f32>;

    pub fn new() -> State {
        Ekf::new(EkfSettings::default())
    }

    /// One update: the quaternion w, x, y, z (w ≥ 0).
    #[inline(never)]
    pub fn step(f: &mut State, s: &orient_core::ImuSample<f32>) -> [f32; 4] {
        orient_core::attitude::quat_to_wxyz(&f.update(s).q)
    }
}

#[cfg(feature = "baseline")]
mod filter {
    pub type State = [f32; 4];

    pub fn new() -> State {
        [0.0; 4]
    }

    #[inline(never)]
    pub fn step(f: &mut State, s: &orient_core::ImuSample<f32>) -> [f32; 4] {
        *f = [s.gyr.x, s.acc.x, s.acc.y, s.acc.z];
        *f
    }
}

const PAINT: u32 = 0xA5C3_5A3C;
/// Bytes of stack painted below `main`'s frame.
const PAINT_BYTES: usize = 64 * 1024;

fn stack_pointer() -> usize {
    let sp: usize;
    // SAFETY: reads the stack pointer.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack)) };
    sp
}

/// Paints `[sp - PAINT_BYTES, sp - 256)` and returns its bounds.
fn paint() -> (usize, usize) {
    let top = (stack_pointer() - 256) & !3;
    let bottom = top - PAINT_BYTES;
    let mut a = bottom;
    while a < top {
        // SAFETY: free stack below the current frame (the RAM is 4 MiB, the image's data small).
        unsafe { write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
    (bottom, top)
}

/// Bytes of the painted region that were overwritten (from its top down).
fn painted_depth((bottom, top): (usize, usize)) -> usize {
    let mut a = bottom;
    // SAFETY: the region painted by `paint`.
    while a < top && unsafe { read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    top - a
}

#[entry]
fn main() -> ! {
    let Ok(mut out) = hio::hstdout() else { fail() };
    // SAFETY: SysTick set-up: largest reload, processor clock, no interrupt.
    unsafe {
        write_volatile(SYST_RVR, 0x00FF_FFFF);
        write_volatile(SYST_CVR, 0);
        write_volatile(SYST_CSR, 0b101);
    }
    // In `main`'s frame, above the stack region painted for the second pass.
    let state = &mut filter::new();
    emit(
        &mut out,
        format_args!("# rows {} {}\n", FIRST_ROW, LOG.len()),
    );

    let (mut sum, mut max) = (0u64, 0u32);
    for (i, r) in LOG.iter().enumerate() {
        let s = sample(r);
        let t0 = ticks();
        let q = filter::step(state, &s);
        let t1 = ticks();
        let d = elapsed(t0, t1);
        sum += u64::from(d);
        max = max.max(d);
        emit(
            &mut out,
            format_args!(
                "{i} {:08x} {:08x} {:08x} {:08x}\n",
                q[0].to_bits(),
                q[1].to_bits(),
                q[2].to_bits(),
                q[3].to_bits()
            ),
        );
    }
    let t0 = ticks();
    let t1 = ticks();
    let empty = elapsed(t0, t1);
    let t0 = ticks();
    spin(SPIN_ITERS);
    let t1 = ticks();
    let calib = elapsed(t0, t1);
    emit(
        &mut out,
        format_args!(
            "# ticks sum {sum} max {max} empty {empty} calib {calib} insns {}\n",
            SPIN_ITERS * SPIN_INSNS_PER_ITER
        ),
    );

    // Second pass on a fresh filter, only for the stack depth.
    *state = filter::new();
    let region = paint();
    for r in LOG.iter() {
        let q = filter::step(state, &sample(r));
        core::hint::black_box(q);
    }
    emit(
        &mut out,
        format_args!(
            "# stack {} state {}\n",
            painted_depth(region),
            core::mem::size_of::<filter::State>()
        ),
    );
    debug::exit(debug::EXIT_SUCCESS);
    fail()
}

#[exception]
unsafe fn HardFault(_: &ExceptionFrame) -> ! {
    fail()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fail()
}
