//! `field=value` overrides of the EKF settings, for command lines and experiments.

use crate::BenchError;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::EkfSettings;

macro_rules! numeric_fields {
    ($s:ident, $key:ident, $val:ident, $($f:ident),* $(,)?) => {
        match $key {
            $(stringify!($f) => {
                $s.$f = $val
                    .parse()
                    .map_err(|_| BenchError::Setting(format!("{}: `{}` is not a number", $key, $val)))?;
                return check_value($key, $s.$f as f64);
            })*
            _ => {}
        }
        /// Every numeric field's name, for the error on an unknown one.
        const NUMERIC_FIELDS: &[&str] = &[$(stringify!($f)),*];
    };
}

/// A numeric setting must be finite; only the declination and the magnetometer delay may be
/// negative, and the delay is at most a second.
fn check_value(key: &str, v: f64) -> Result<(), BenchError> {
    let signed = matches!(
        key,
        "mag_declination_deg" | "mag_delay_s" | "mag_delay_min_s" | "mag_delay_max_s"
    );
    if !v.is_finite() || (!signed && v < 0.0) {
        return Err(BenchError::Setting(format!(
            "{key}: {v} is not allowed (must be finite{})",
            if signed { "" } else { " and not negative" }
        )));
    }
    if key == "gyro_scale_init" && v > EkfSettings::GYRO_SCALE_INIT_MAX {
        return Err(BenchError::Setting(format!(
            "gyro_scale_init: {v} is not a plausible gyro scale-factor error (at most {}; it is \
             a fraction: 0.3 % is 0.003)",
            EkfSettings::GYRO_SCALE_INIT_MAX
        )));
    }
    if key == "mag_delay_s" && v.abs() > 1.0 {
        return Err(BenchError::Setting(format!(
            "mag_delay_s: {v} s is not a plausible magnetometer delay (|d| ≤ 1 s; it is in \
             seconds: 10 ms is 0.01)"
        )));
    }
    Ok(())
}

/// Applies one `field=value` override to `settings` (field names as in [`EkfSettings`]).
pub fn settings_override(settings: &mut EkfSettings, kv: &str) -> Result<(), BenchError> {
    let (key, val) = kv
        .split_once('=')
        .ok_or_else(|| BenchError::Setting(format!("`{kv}` is not field=value")))?;
    let (key, val) = (key.trim(), val.trim());
    match key {
        "frame" => {
            settings.frame = EarthFrame::parse(val)
                .ok_or_else(|| BenchError::Setting(format!("unknown frame `{val}`")))?;
            return Ok(());
        }
        "use_mag" => {
            settings.use_mag = val
                .parse()
                .map_err(|_| BenchError::Setting(format!("use_mag: `{val}` is not a bool")))?;
            return Ok(());
        }
        "acc_lag_model" => {
            settings.acc_lag_model = val.parse().map_err(|_| {
                BenchError::Setting(format!("acc_lag_model: `{val}` is not a bool"))
            })?;
            return Ok(());
        }
        _ => {}
    }
    numeric_fields!(
        settings,
        key,
        val,
        gravity_m_s2,
        gyro_noise_dps_rt_hz,
        gyro_bias_rw_dps_rt_s,
        gyro_bias_init_dps,
        bias_motion_rate_dps,
        gyro_scale_noise_rt_s,
        gyro_scale_init,
        gyro_range_dps,
        gyro_saturation_excess,
        acc_lpf_tau_s,
        mag_delay_s,
        mag_delay_window_s,
        mag_delay_max_s,
        mag_delay_min_s,
        aid_max_interval_s,
        aid_timeout_s,
        acc_lpf_order,
        acc_noise_deg_rt_hz,
        acc_adapt_scale_g,
        acc_outlier_g,
        acc_consistency_window_s,
        acc_consistency_gain,
        acc_gate_g,
        acc_max_reject_s,
        mag_heading_noise_deg_rt_hz,
        mag_consistency_gain,
        mag_declination_deg,
        mag_norm_threshold,
        mag_dip_threshold_deg,
        mag_ref_tau_s,
        mag_new_time_s,
        mag_new_first_time_s,
        mag_new_min_gyr_dps,
        mag_max_reject_s,
        mag_start_window_s,
        mag_reject_noise_factor,
        mag_innovation_gate_sigma,
        mag_innovation_max_reject_s,
        rest_gyr_threshold_dps,
        rest_acc_threshold_m_s2,
        rest_lpf_tau_s,
        rest_min_s,
        rest_bias_noise_dps_rt_hz,
        max_dt_s,
        gap_rate_sigma_dps,
        init_tilt_sigma_deg,
        init_heading_sigma_deg,
        tilt_sigma_floor_deg,
        heading_sigma_floor_deg,
        heading_floor_window_s,
        settle_gain,
        settle_s,
    );
    Err(BenchError::Setting(format!(
        "unknown setting `{key}`; the settings are frame, use_mag, acc_lag_model, {}",
        NUMERIC_FIELDS.join(", ")
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_fields_and_rejects_nonsense() {
        let mut s = EkfSettings::default();
        settings_override(&mut s, "acc_lpf_tau_s=1.5").unwrap();
        assert_eq!(s.acc_lpf_tau_s, 1.5);
        settings_override(&mut s, "frame=enu").unwrap();
        assert_eq!(s.frame, EarthFrame::Enu);
        assert!(settings_override(&mut s, "nonsense=1").is_err());
        assert!(settings_override(&mut s, "acc_gate_g=x").is_err());
        assert!(settings_override(&mut s, "acc_gate_g").is_err());
        assert!(settings_override(&mut s, "gyro_noise_dps_rt_hz=-1").is_err());
        assert!(settings_override(&mut s, "mag_delay_s=5").is_err());
        assert!(settings_override(&mut s, "mag_delay_s=-0.01").is_ok());
        assert!(settings_override(&mut s, "gyro_scale_init=0.3").is_err());
        assert!(settings_override(&mut s, "gyro_scale_init=0.01").is_ok());
        assert!(settings_override(&mut s, "acc_gate_g=inf").is_err());
        let e = settings_override(&mut s, "nonsense=1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gyro_noise_dps_rt_hz"), "{e}");
    }
}
