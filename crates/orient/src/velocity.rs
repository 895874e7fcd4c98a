//! Velocity fixes (GPS, odometry) in a log: the columns of each earth frame and the fix of a row.

use anyhow::{Result, bail};
use orient_core::Vector3;
use orient_core::frame::EarthFrame;
use orient_io::log::{LogReader, Record};
use std::path::Path;

/// The velocity columns of a log in `frame`, in the frame's axis order.
pub fn velocity_columns(frame: EarthFrame) -> [&'static str; 3] {
    match frame {
        EarthFrame::Ned => ["vel_n_m_s", "vel_e_m_s", "vel_d_m_s"],
        EarthFrame::Enu => ["vel_e_m_s", "vel_n_m_s", "vel_u_m_s"],
        EarthFrame::Nwu => ["vel_n_m_s", "vel_w_m_s", "vel_u_m_s"],
    }
}

/// The earth frame of the log's velocity columns, if it has a complete set.
pub fn velocity_frame(reader: &LogReader) -> Option<EarthFrame> {
    [EarthFrame::Ned, EarthFrame::Enu, EarthFrame::Nwu]
        .into_iter()
        .find(|f| {
            velocity_columns(*f)
                .iter()
                .all(|n| reader.columns().index_of(n).is_some())
        })
}

/// The velocity fix of a row (in `to`), `None` where its fields are empty.
pub fn velocity_fix(
    rec: &Record,
    from: EarthFrame,
    to: EarthFrame,
    path: &Path,
) -> Result<Option<Vector3<f64>>> {
    let mut v = Vector3::zeros();
    for (i, name) in velocity_columns(from).iter().enumerate() {
        match rec.get_f64(name) {
            None => return Ok(None),
            Some(Ok(x)) => v[i] = x,
            Some(Err(_)) => bail!(
                "{}: line {}: column {name}: `{}` is not a number",
                path.display(),
                rec.line,
                rec.get(name).unwrap_or_default()
            ),
        }
    }
    Ok(Some(to.convert_vector(from, &v)))
}
