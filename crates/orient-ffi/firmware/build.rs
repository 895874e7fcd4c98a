//! Links with cortex-m-rt's `link.x` (it includes `memory.x`), writes the linker map to
//! `<target>/thumbv7em-none-eabihf/<profile>/orient-firmware.map`, and compiles a short real log
//! into the firmware: rows `FIRST_ROW .. FIRST_ROW + ROWS` of the bundled BROAD excerpt
//! (data/broad_excerpt, CC BY 4.0, Laidig et al. 2021), each value parsed as f64 and rounded
//! to f32 — what the host test does with the same rows — and written as exact bit patterns.

use std::fmt::Write as _;
use std::path::PathBuf;

/// First data row (0-based, after the header): t ≈ 33.4 s, just before the movement starts at
/// 33.8 s, so the log holds rest, the start of rotation and the accelerometer filter settling.
const FIRST_ROW: usize = 2400;
/// Rows compiled in: 7 s at 285.7 Hz.
const ROWS: usize = 2000;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR"));
    std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg=-Tlink.x");
    // The linker map, beside the ELF (OUT_DIR is <profile>/build/<crate>-<hash>/out).
    if let Some(profile_dir) = out.ancestors().nth(3) {
        let map = profile_dir.join("orient-firmware.map");
        println!("cargo:rustc-link-arg=-Map={}", map.display());
    }
    println!("cargo:rerun-if-changed=memory.x");

    let log = "../../../data/broad_excerpt/01_undisturbed_slow_rotation_A_25-85s.csv";
    println!("cargo:rerun-if-changed={log}");
    let text = std::fs::read_to_string(log).expect("read the bundled log");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let names = [
        "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
    ];
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect();
    let t = col("t_s");
    let mut src = format!(
        "/// First row of the excerpt compiled in.\npub const FIRST_ROW: usize = {FIRST_ROW};\n\
         /// The rows: t_s, then gyro, accelerometer, magnetometer as f32 bit patterns.\n\
         pub static LOG: [Row; {ROWS}] = [\n"
    );
    for line in lines.skip(FIRST_ROW).take(ROWS) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| -> f64 {
            if f[i].is_empty() {
                f64::NAN
            } else {
                f[i].parse().expect("number")
            }
        };
        let ts: f64 = num(t);
        write!(
            src,
            "    Row {{ t_s: f64::from_bits(0x{:016x}), v: [",
            ts.to_bits()
        )
        .unwrap();
        for &i in &idx {
            write!(src, "0x{:08x},", (num(i) as f32).to_bits()).unwrap();
        }
        src.push_str("] },\n");
    }
    src.push_str("];\n");
    std::fs::write(out.join("log.rs"), src).expect("write log.rs");
}
