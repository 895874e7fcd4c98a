//! Every orientation filter by name, behind the one trait.
//!
//! ```
//! use orient::{EarthFrame, FilterChoice};
//! let mut f = FilterChoice::new("ekf", EarthFrame::Ned).build().unwrap();
//! let s = orient::ImuSample::new(0.0, orient::Vector3::zeros(), orient::Vector3::new(0.0, 0.0, -9.81));
//! let e = f.update(&s);
//! assert!(e.q.w.is_finite());
//! ```

use anyhow::{Result, bail};
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_filters::chr_euler::{ChrEuler, ChrSettings};
use orient_filters::chr_quaternion::ChrQuaternion;
use orient_filters::complementary::{Complementary, ComplementarySettings};
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::madgwick::{Madgwick, MadgwickSettings};
use orient_filters::mahony::{Mahony, MahonySettings};

/// The filter names `--filter` accepts, default first.
pub const FILTERS: [&str; 6] = [
    "ekf",
    "madgwick",
    "mahony",
    "complementary",
    "chr-euler",
    "chr-quaternion",
];

/// What `--filter` and the settings flags describe.
#[derive(Clone, Debug)]
pub struct FilterChoice {
    /// One of [`FILTERS`].
    pub name: String,
    /// Earth frame of the output.
    pub frame: EarthFrame,
    /// Use the magnetometer (9D) or not (6D).
    pub use_mag: bool,
    /// `field=value` overrides of the EKF settings.
    pub ekf_overrides: Vec<String>,
}

impl FilterChoice {
    /// The filter `name` in `frame`, 9D (with the magnetometer), default settings.
    pub fn new(name: &str, frame: EarthFrame) -> Self {
        Self {
            name: name.into(),
            frame,
            use_mag: true,
            ekf_overrides: Vec::new(),
        }
    }

    /// The EKF settings this choice describes.
    pub fn ekf_settings(&self) -> Result<EkfSettings> {
        self.settings_from(EkfSettings::with_frame(self.frame))
    }

    /// The settings of the offline smoother: [`EkfSettings::offline_with_frame`] with the
    /// same magnetometer choice and overrides.
    pub fn smoother_settings(&self) -> Result<EkfSettings> {
        self.settings_from(EkfSettings::offline_with_frame(self.frame))
    }

    fn settings_from(&self, mut s: EkfSettings) -> Result<EkfSettings> {
        if !self.use_mag {
            s = s.without_mag();
        }
        for kv in &self.ekf_overrides {
            orient_bench::overrides::settings_override(&mut s, kv)?;
        }
        Ok(s)
    }

    /// Builds the filter.
    pub fn build(&self) -> Result<Box<dyn OrientationFilter<f64>>> {
        if !self.ekf_overrides.is_empty() && self.name != "ekf" {
            bail!(
                "{} applies to the ekf filter only",
                crate::options::opt("set")
            );
        }
        let f = self.frame;
        let m = self.use_mag;
        Ok(match self.name.as_str() {
            "ekf" => Box::new(Ekf::<f64>::new(self.ekf_settings()?)),
            "madgwick" => Box::new(Madgwick::new(MadgwickSettings {
                use_mag: m,
                ..MadgwickSettings::broad_tuned(f)
            })),
            "mahony" => Box::new(Mahony::new(MahonySettings {
                use_mag: m,
                ..MahonySettings::broad_tuned(f)
            })),
            "complementary" => Box::new(Complementary::new(ComplementarySettings {
                frame: f,
                use_mag: m,
                ..Default::default()
            })),
            "chr-euler" => Box::new(ChrEuler::new(ChrSettings {
                frame: f,
                mag_updates: m,
                ..Default::default()
            })),
            "chr-quaternion" => Box::new(ChrQuaternion::new(ChrSettings {
                frame: f,
                mag_updates: m,
                ..Default::default()
            })),
            other => bail!("unknown filter `{other}` (known: {})", FILTERS.join(", ")),
        })
    }
}
