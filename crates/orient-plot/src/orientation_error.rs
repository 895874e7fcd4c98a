//! Orientation error over time for one trial: total, heading and inclination error of one or
//! several filters, with movement phases shaded.
//!
//! The error definitions are the caller's (typically those of Laidig et al., "BROAD — A
//! Benchmark for Robust Inertial Orientation Estimation", Data 6(7), 2021: total = rotation
//! angle of the error quaternion, heading = its rotation about the vertical, inclination =
//! the rest); this module only draws them.

use crate::error::invalid;
use crate::series_data::fmt_sig;
use crate::time_series::{Series, TimeInterval, TimePanel, TimeSeriesPlot};
use crate::{Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Errors of one filter over a trial, degrees.
#[derive(Clone, Debug)]
pub struct ErrorTrace {
    /// Filter name for the legend.
    pub filter: String,
    /// Sample times, seconds.
    pub time_s: Vec<f64>,
    /// Total orientation error, degrees.
    pub total_deg: Vec<f64>,
    /// Heading error, degrees.
    pub heading_deg: Vec<f64>,
    /// Inclination error, degrees.
    pub inclination_deg: Vec<f64>,
    /// The RMS errors (total, heading, inclination, degrees) the legend gives, when the caller
    /// scores only some samples (BROAD: the movement phases); `None`: the RMS of all finite
    /// values.
    pub rms_deg: Option<[f64; 3]>,
}

/// Orientation error of one trial for several filters.
#[derive(Clone, Debug)]
pub struct OrientationErrorPlot {
    /// Figure title (e.g. the trial name).
    pub title: String,
    /// One trace per filter.
    pub traces: Vec<ErrorTrace>,
    /// Movement phases to shade.
    pub movement: Vec<TimeInterval>,
}

/// RMS of the finite values.
fn rms(v: &[f64]) -> Option<f64> {
    let (s, n) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (n > 0).then(|| (s / n as f64).sqrt())
}

impl OrientationErrorPlot {
    /// The equivalent three-panel [`TimeSeriesPlot`] (legends carry each filter's RMS).
    pub fn to_time_series(&self) -> Result<TimeSeriesPlot, PlotError> {
        if self.traces.is_empty() {
            return Err(invalid("orientation-error plot: no traces"));
        }
        let mut panels: Vec<TimePanel> = [
            "total error [°]",
            "heading error [°]",
            "inclination error [°]",
        ]
        .iter()
        .map(|l| TimePanel {
            y_label: (*l).to_string(),
            series: Vec::new(),
            legend: true,
        })
        .collect();
        for tr in &self.traces {
            let n = tr.time_s.len();
            for (k, (values, what)) in [
                (&tr.total_deg, "total"),
                (&tr.heading_deg, "heading"),
                (&tr.inclination_deg, "inclination"),
            ]
            .into_iter()
            .enumerate()
            {
                if values.len() != n {
                    return Err(invalid(format!(
                        "trace {:?}: {} times but {} {what} errors",
                        tr.filter,
                        n,
                        values.len()
                    )));
                }
                let name = match tr.rms_deg.map(|r| r[k]).or_else(|| rms(values)) {
                    Some(r) => format!("{} (RMS {}°)", tr.filter, fmt_sig(r)),
                    None => tr.filter.clone(),
                };
                panels[k]
                    .series
                    .push(Series::new(name, tr.time_s.clone(), values.clone()));
            }
        }
        Ok(TimeSeriesPlot {
            title: self.title.clone(),
            panels,
            shaded: self.movement.clone(),
            shaded_label: (!self.movement.is_empty()).then(|| "movement".to_string()),
            max_points_per_series: 3000,
        })
    }
}

impl Figure for OrientationErrorPlot {
    fn default_size(&self) -> (u32, u32) {
        (1200, 1000)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        self.to_time_series()?.draw(root)
    }
}
