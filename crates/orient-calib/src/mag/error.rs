//! Why a magnetometer calibration was refused, and what to collect instead.

use thiserror::Error;

/// The broad class of a [`MagCalError`], for generic code that only needs to know whether to
/// collect different data, collect more data, or give up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MagCalErrorKind {
    /// The data are numerically unusable for the requested model (not finite, no ellipsoid
    /// fits them, a matrix came out singular).
    Degenerate,
    /// The sensor was not turned through enough orientations (or too few samples were given)
    /// to determine the parameters: collect more or different data.
    InsufficientCoverage,
    /// An iterative solver stopped before reaching its tolerance.
    NotConverged,
    /// An option or an argument is out of range.
    InvalidInput,
}

/// A refused magnetometer calibration. Every message says what was wrong and, where the data
/// were the problem, what to record instead.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum MagCalError {
    /// Fewer samples than the model needs.
    #[error(
        "{got} usable samples, {need} needed for this fit: record at least {need} samples \
         while turning the sensor through many orientations"
    )]
    TooFewSamples {
        /// Samples available (after discarding non-finite or rejected ones).
        got: usize,
        /// Samples needed.
        need: usize,
    },
    /// A sample holds NaN or infinity.
    #[error("sample {index} is not finite (NaN or infinite): remove it before fitting")]
    NotFinite {
        /// Index of the first offending sample.
        index: usize,
    },
    /// The directions of the readings around their mean span (almost) only a plane: the
    /// sensor was turned about a single axis, which leaves the field along that axis unknown.
    #[error(
        "the readings lie (almost) in one plane (smallest share of the direction scatter \
         {smallest_share:.2e}, the plane's normal ≈ [{:.2}, {:.2}, {:.2}] in sensor axes): the \
         sensor was rotated about one axis only. Record again while also tilting it: roll it \
         over on its side and turn it upside down so that every axis points both up and down",
         normal[0], normal[1], normal[2]
    )]
    PlanarRotation {
        /// Smallest eigenvalue of the direction scatter matrix divided by its trace.
        smallest_share: f64,
        /// Unit normal of the plane (the eigenvector of the smallest eigenvalue).
        normal: [f64; 3],
    },
    /// The data determine the requested parameters too poorly.
    #[error(
        "the orientations cover too little of the sphere to determine a {what} fit \
         (condition number {condition:.1e}): {advice}"
    )]
    PoorlyDetermined {
        /// Which fit was attempted.
        what: &'static str,
        /// Condition number of the parameter normal matrix.
        condition: f64,
        /// What to collect instead.
        advice: String,
    },
    /// The fitted ellipsoid describes the readings worse than no calibration at all: the
    /// readings cover a small cap of the sphere, through which a small ellipsoid fits about
    /// as well as the true one.
    #[error(
        "the fit does not describe the readings: their spread in magnitude is {calibrated:.1} % \
         after calibration but {raw:.1} % before. Either the fit kind cannot describe the \
         distortion (an offset-only or diagonal fit of a sensor with strong soft iron: try the \
         full or automatic kind), or the sensor was turned too little for the field's centre to \
         be found (record again while turning it through all orientations: every axis up and \
         down, and around)"
    )]
    WorseThanRaw {
        /// `std/mean` of the calibrated magnitudes, %.
        calibrated: f64,
        /// `std/mean` of the raw magnitudes, %.
        raw: f64,
    },
    /// The best quadric through the data is not an ellipsoid.
    #[error(
        "no ellipsoid fits the readings ({reason}): the data are not magnetometer readings of \
         a constant field, or the field changed during the recording"
    )]
    NotEllipsoid {
        /// What failed.
        reason: &'static str,
    },
    /// A matrix that must be inverted is singular.
    #[error("the {what} matrix is singular or not finite")]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// Too many samples were rejected as outliers for the fit to be trusted.
    #[error(
        "{rejected} of {total} samples were rejected as disturbed: the field was not constant \
         during the recording (a magnet or steel nearby, or a moving vehicle). Record again \
         away from the disturbance"
    )]
    TooManyOutliers {
        /// Rejected samples.
        rejected: usize,
        /// All samples.
        total: usize,
    },
    /// An iterative solver did not converge.
    #[error("{what} did not converge in {iterations} iterations")]
    NotConverged {
        /// Which solver.
        what: &'static str,
        /// Iterations performed.
        iterations: usize,
    },
    /// Accelerometer and magnetometer slices differ in length.
    #[error("{accel} accelerometer samples but {mag} magnetometer samples: pass paired samples")]
    LengthMismatch {
        /// Accelerometer samples.
        accel: usize,
        /// Magnetometer samples.
        mag: usize,
    },
    /// An option is out of range.
    #[error("invalid option {name}: {reason}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A value does not fit in a UM7 float32 register.
    #[error("register {name} value {value} is not representable as a finite float32")]
    NotRepresentable {
        /// Register name.
        name: &'static str,
        /// The value.
        value: f64,
    },
}

impl MagCalError {
    /// The broad class of this error.
    pub fn kind(&self) -> MagCalErrorKind {
        match self {
            MagCalError::TooFewSamples { .. }
            | MagCalError::PlanarRotation { .. }
            | MagCalError::PoorlyDetermined { .. }
            | MagCalError::WorseThanRaw { .. } => MagCalErrorKind::InsufficientCoverage,
            MagCalError::NotFinite { .. }
            | MagCalError::NotEllipsoid { .. }
            | MagCalError::Singular { .. }
            | MagCalError::TooManyOutliers { .. }
            | MagCalError::NotRepresentable { .. } => MagCalErrorKind::Degenerate,
            MagCalError::NotConverged { .. } => MagCalErrorKind::NotConverged,
            MagCalError::LengthMismatch { .. } | MagCalError::InvalidOption { .. } => {
                MagCalErrorKind::InvalidInput
            }
        }
    }
}
