//! How messages name the pipeline's options: as the CLI's flags (`--rate 100`, `--smooth`) or
//! as the Python package's keyword arguments (`rate_hz=100`, `smooth=True`).
//!
//! The errors and warnings of the pipeline tell the user what to change, and the user of
//! `orient` in Python has no `--units`. The style is one setting of the process: the CLI leaves
//! the default ([`OptionStyle::Cli`]); the Python extension sets [`OptionStyle::Python`] when it
//! is imported (a process runs one of the two front ends).

use core::sync::atomic::{AtomicU8, Ordering};
use std::fmt::Display;

/// The spelling of options in messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionStyle {
    /// `--rate 100`, `--smooth`, `--no-mag`.
    Cli,
    /// `rate_hz=100`, `smooth=True`, `use_mag=False`.
    Python,
}

static STYLE: AtomicU8 = AtomicU8::new(0);

/// Sets the spelling of options in the messages of this process.
pub fn set_option_style(style: OptionStyle) {
    STYLE.store(
        matches!(style, OptionStyle::Python) as u8,
        Ordering::Relaxed,
    );
}

/// The spelling of options in the messages of this process.
pub fn option_style() -> OptionStyle {
    if STYLE.load(Ordering::Relaxed) == 1 {
        OptionStyle::Python
    } else {
        OptionStyle::Cli
    }
}

/// The Python keyword of the CLI option `name` (without its dashes).
fn keyword(name: &str) -> String {
    match name {
        "rate" => "rate_hz".into(),
        "set" => "settings".into(),
        "no-mag" => "use_mag".into(),
        n => n.strip_prefix("no-").unwrap_or(n).replace('-', "_"),
    }
}

/// An option taking a value, by its CLI name without the dashes: `--rate` or `rate_hz`.
pub fn opt(name: &str) -> String {
    opt_in(option_style(), name)
}

fn opt_in(style: OptionStyle, name: &str) -> String {
    match style {
        OptionStyle::Cli => format!("--{name}"),
        OptionStyle::Python => keyword(name),
    }
}

/// An option with its value: `--units t=ms` or `units="t=ms"`, `--rate 100` or `rate_hz=100`
/// (numbers and placeholders such as `FILE` bare), `--set k=v` or `settings={"k": v}`.
pub fn opt_val(name: &str, value: impl Display) -> String {
    opt_val_in(option_style(), name, &value.to_string())
}

fn opt_val_in(style: OptionStyle, name: &str, v: &str) -> String {
    match style {
        OptionStyle::Cli => format!("--{name} {v}"),
        OptionStyle::Python if name == "set" => match v.split_once('=') {
            Some((k, x)) => format!("settings={{\"{k}\": {x}}}"),
            None => format!("settings={{\"{v}\": …}}"),
        },
        // A number, or a placeholder (`FILE`, `HZ`), bare.
        OptionStyle::Python
            if v.parse::<f64>().is_ok() || v.chars().all(|c| c.is_ascii_uppercase()) =>
        {
            format!("{}={v}", keyword(name))
        }
        OptionStyle::Python => format!("{}=\"{v}\"", keyword(name)),
    }
}

/// A switch: `--smooth` or `smooth=True`; `--no-mag` or `use_mag=False`.
pub fn flag(name: &str) -> String {
    flag_in(option_style(), name)
}

fn flag_in(style: OptionStyle, name: &str) -> String {
    match style {
        OptionStyle::Cli => format!("--{name}"),
        OptionStyle::Python if name.starts_with("no-") => format!("{}=False", keyword(name)),
        OptionStyle::Python => format!("{}=True", keyword(name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_and_python_spellings() {
        use OptionStyle::{Cli, Python};
        assert_eq!(option_style(), Cli, "the default is the CLI's");
        assert_eq!(opt_in(Cli, "rate"), "--rate");
        assert_eq!(opt_val_in(Cli, "units", "t=ms"), "--units t=ms");
        assert_eq!(
            opt_val_in(Cli, "set", "mag_delay_s=0.0103"),
            "--set mag_delay_s=0.0103"
        );
        assert_eq!(flag_in(Cli, "no-mag"), "--no-mag");
        assert_eq!(opt_in(Python, "rate"), "rate_hz");
        assert_eq!(opt_in(Python, "points-per-decade"), "points_per_decade");
        assert_eq!(opt_val_in(Python, "rate", "100"), "rate_hz=100");
        assert_eq!(opt_val_in(Python, "units", "t=ms"), "units=\"t=ms\"");
        assert_eq!(opt_val_in(Python, "cal", "FILE"), "cal=FILE");
        assert_eq!(opt_val_in(Python, "rate", "HZ"), "rate_hz=HZ");
        assert_eq!(
            opt_val_in(Python, "columns", "acc=PREFIX"),
            "columns=\"acc=PREFIX\""
        );
        assert_eq!(
            opt_val_in(Python, "set", "mag_delay_s=0.0103"),
            "settings={\"mag_delay_s\": 0.0103}"
        );
        assert_eq!(flag_in(Python, "smooth"), "smooth=True");
        assert_eq!(flag_in(Python, "no-mag"), "use_mag=False");
        assert_eq!(flag_in(Python, "no-gyro"), "gyro=False");
        assert_eq!(flag_in(Python, "allow-motion"), "allow_motion=True");
    }
}
