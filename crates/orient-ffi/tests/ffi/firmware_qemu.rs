//! The f32 EKF on a Cortex-M4F: builds `firmware/` for `thumbv7em-none-eabihf` (its own
//! workspace, in `<target>/firmware`), runs it under QEMU (`mps2-an386`, semihosting, `-icount
//! shift=0`), and compares every quaternion it prints with the host f32 filter on the same
//! rows. Prints the filter's flash (the firmware's image minus that of the same program without
//! the filter), its RAM (state and peak stack of one update) and its instructions per update.
//!
//! Skips with a message where `qemu-system-arm` or the Rust target is missing; under CI (`CI`
//! set) a missing QEMU fails instead, since `scripts/setup.sh` installs it (a missing target
//! still skips: `.ci/run` falls back to a host build when rustup cannot add it).

use orient_core::filter::OrientationFilter;
use orient_core::{ImuSample, UnitQuaternion};
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_io::log::{LogReader, ReadOptions};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const TARGET: &str = "thumbv7em-none-eabihf";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `Err` with the reason when the tools are missing, and whether CI must have them.
fn tools_present() -> Result<(), (String, bool)> {
    if Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_err()
    {
        return Err((
            "qemu-system-arm not found (Debian package qemu-system-arm)".into(),
            true,
        ));
    }
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .map_err(|e| (format!("rustc: {e}"), false))?;
    let sysroot = String::from_utf8_lossy(&sysroot.stdout).trim().to_string();
    if !Path::new(&sysroot)
        .join("lib/rustlib")
        .join(TARGET)
        .exists()
    {
        return Err((
            format!("the Rust target {TARGET} is not installed (rustup target add {TARGET})"),
            false,
        ));
    }
    Ok(())
}

/// Builds the firmware (release) with `features`; returns the ELF.
fn build(features: &[&str]) -> PathBuf {
    let dir = root().join("crates/orient-ffi/firmware");
    let target_dir = root().join("target/firmware");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(&dir)
        .args(["build", "--release", "--locked", "--target", TARGET])
        .arg("--target-dir")
        .arg(&target_dir)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS");
    if !features.is_empty() {
        cmd.args(["--features", &features.join(",")]);
    }
    let st = cmd.status().expect("run cargo for the firmware");
    assert!(st.success(), "the firmware did not build");
    target_dir.join(TARGET).join("release/orient-firmware")
}

/// Bytes of the image (flash: allocated sections with contents, `.data`'s initial values
/// included) and of RAM (allocated sections at 0x2000_0000 and above: `.data`, `.bss`), from
/// the ELF32 section headers (System V ABI, "ELF header" and "Sections").
fn flash_ram(elf: &Path) -> (u64, u64) {
    let b = std::fs::read(elf).expect("read the ELF");
    assert_eq!(&b[..5], b"\x7fELF\x01", "not an ELF32 file");
    let u16_at = |o: usize| u16::from_le_bytes([b[o], b[o + 1]]) as usize;
    let u32_at = |o: usize| u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    let shoff = u32_at(0x20) as usize;
    let (shentsize, shnum) = (u16_at(0x2E), u16_at(0x30));
    let (mut flash, mut ram) = (0u64, 0u64);
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        let (ty, flags, addr, size) =
            (u32_at(h + 4), u32_at(h + 8), u32_at(h + 12), u32_at(h + 20));
        const SHF_ALLOC: u32 = 2;
        const SHT_NOBITS: u32 = 8;
        if flags & SHF_ALLOC == 0 {
            continue;
        }
        if ty != SHT_NOBITS {
            flash += u64::from(size);
        }
        if addr >= 0x2000_0000 {
            ram += u64::from(size);
        }
    }
    (flash, ram)
}

/// Runs the ELF under QEMU; its standard output.
fn run_qemu(elf: &Path) -> String {
    let mut child = Command::new("qemu-system-arm")
        .args(["-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-icount", "shift=0", "-kernel"])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start qemu-system-arm");
    let mut stdout = child.stdout.take().expect("stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).map(|_| s)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for qemu") {
            break st;
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("QEMU did not finish within 300 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = reader.join().expect("reader").expect("qemu output");
    assert!(
        status.success(),
        "the firmware failed under QEMU ({status}):\n{out}"
    );
    out
}

/// The numbers after `key` on the line starting with `# {line}`.
fn field(out: &str, line: &str, key: &str) -> f64 {
    let l = out
        .lines()
        .find(|l| l.starts_with(&format!("# {line} ")))
        .unwrap_or_else(|| panic!("no `# {line}` line in the firmware output"));
    let mut it = l.split_whitespace();
    it.position(|w| w == key)
        .and_then(|_| it.next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no `{key}` in `{l}`"))
}

#[test]
fn f32_filter_under_qemu_equals_the_host_f32_filter() {
    if let Err((why, ci_needs_it)) = tools_present() {
        assert!(
            !(ci_needs_it && std::env::var_os("CI").is_some()),
            "{why}: CI must run this test (scripts/setup.sh installs QEMU)"
        );
        eprintln!("skipping: {why}");
        return;
    }
    let baseline = flash_ram(&build(&["baseline"]));
    let elf = build(&[]);
    let full = flash_ram(&elf);
    let out = run_qemu(&elf);

    // `# rows FIRST N`
    let first = field(&out, "rows", "rows") as usize;
    let n = field(&out, "rows", &first.to_string()) as usize;
    let fw: Vec<[f32; 4]> = out
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            [1, 2, 3, 4].map(|i| f32::from_bits(u32::from_str_radix(w[i], 16).expect("hex")))
        })
        .collect();
    assert_eq!(fw.len(), n, "rows printed");

    // The host f32 filter on the same rows, rounded to f32 as build.rs does.
    let log = root().join("data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv");
    let mut ekf = Ekf::<f32>::new(EkfSettings::default());
    let host: Vec<[f32; 4]> = LogReader::open(&log, &ReadOptions::default())
        .expect("open the bundled log")
        .skip(first)
        .take(n)
        .map(|r| {
            let s = r.expect("row").sample;
            let s = ImuSample {
                t_s: s.t_s,
                gyr: s.gyr.map(|v| v as f32),
                acc: s.acc.map(|v| v as f32),
                mag: s.mag.map(|m| m.map(|v| v as f32)),
                temp_c: None,
            };
            orient_core::attitude::quat_to_wxyz(&ekf.update(&s).q)
        })
        .collect();
    let q = |v: &[f32; 4]| {
        UnitQuaternion::new_normalize(orient_core::nalgebra::Quaternion::new(
            f64::from(v[0]),
            f64::from(v[1]),
            f64::from(v[2]),
            f64::from(v[3]),
        ))
    };
    let identical = fw.iter().zip(&host).filter(|(a, b)| a == b).count();
    let max_deg = fw
        .iter()
        .zip(&host)
        .map(|(a, b)| orient_core::attitude::angle_between(&q(a), &q(b)).to_degrees())
        .fold(0.0, f64::max);

    let per_tick = field(&out, "ticks", "insns") / field(&out, "ticks", "calib");
    let empty = field(&out, "ticks", "empty");
    let mean = (field(&out, "ticks", "sum") / n as f64 - empty) * per_tick;
    let max = (field(&out, "ticks", "max") - empty) * per_tick;
    println!(
        "Cortex-M4F (QEMU mps2-an386) vs host, f32 EKF, {n} rows from row {first} of the bundled log:"
    );
    println!("  bit-identical quaternions: {identical} of {n}; max difference {max_deg:e}°");
    println!(
        "  instructions per update: mean {mean:.0}, max {max:.0} (QEMU -icount; ±{per_tick:.0} per \
         reading, SysTick resolution)"
    );
    println!(
        "  flash: filter {} B (image {} B, without the filter {} B); RAM: state {} B, peak stack \
         of an update {} B (image RAM {} B)",
        full.0 as i64 - baseline.0 as i64,
        full.0,
        baseline.0,
        field(&out, "stack", "state"),
        field(&out, "stack", "stack"),
        full.1
    );
    assert!(
        max_deg <= 1e-6,
        "the firmware's attitude differs from the host f32 filter by up to {max_deg}°"
    );
}
