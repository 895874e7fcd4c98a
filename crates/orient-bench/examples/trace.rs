//! Per-sample trace of the EKF on one trial, for diagnosis:
//! `t_s,err_total_deg,err_heading_deg(signed),err_incl_deg,sig_tilt_deg,sig_head_deg,acc_rej,mag_dist,rest,bias_x,bias_y,bias_z (°/s),gyr_dps,acc_dev_g`.
//!
//! `cargo run --release -p orient-bench --example trace -- TRIAL.csv [--set k=v]... [--smooth]`
use orient_bench::settings_override;
use orient_bench::trial::Trial;
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_filters::ekf::{Ekf, EkfSettings};
use std::io::Write;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("trial");
    let rest: Vec<String> = args.by_ref().collect();
    // The smoother's own defaults with --smooth, as `orient fuse --smooth` and `sweep --smooth`.
    let smoothed = rest.iter().any(|a| a == "--smooth");
    let mut s = if smoothed {
        EkfSettings::offline_with_frame(EarthFrame::Enu)
    } else {
        EkfSettings::with_frame(EarthFrame::Enu)
    };
    let mut from = f64::NEG_INFINITY;
    let mut args = rest.into_iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--set" => settings_override(&mut s, &args.next().unwrap()).unwrap(),
            "--smooth" => {}
            "--from" => from = args.next().unwrap().parse().unwrap(),
            _ => panic!("{a}"),
        }
    }
    let mut trial = Trial::load(std::path::Path::new(&path)).unwrap();
    let keep: Vec<bool> = trial.samples.iter().map(|x| x.t_s >= from).collect();
    let mut it = keep.iter();
    trial.samples.retain(|_| *it.next().unwrap());
    let mut it = keep.iter();
    trial.q_ref.retain(|_| *it.next().unwrap());
    let mut it = keep.iter();
    trial.movement.retain(|_| *it.next().unwrap());
    let est: Vec<_> = if smoothed {
        orient_filters::smoother::smooth(s, &trial.samples)
    } else {
        let mut f = Ekf::<f64>::new(s);
        trial.samples.iter().map(|x| f.update(x)).collect()
    };
    let out = std::io::stdout();
    let mut o = std::io::BufWriter::new(out.lock());
    writeln!(o, "t,et,eh,ei,st,sh,ar,md,rest,bx,by,bz,gyr,accdev").unwrap();
    for (k, e) in est.iter().enumerate() {
        let smp = &trial.samples[k];
        let q = EarthFrame::Enu.convert(e.frame, &e.q);
        let (et, eh, ei) = match trial.q_ref[k] {
            Some(r) => {
                let er = (q * r.inverse()).into_inner();
                let (w, z) = (er.w, er.k);
                let sgn = if (w * z) >= 0.0 { 1.0 } else { -1.0 };
                let t = 2.0 * w.abs().min(1.0).acos();
                let h = 2.0 * (z / w).abs().atan() * sgn;
                let i = 2.0 * (w * w + z * z).sqrt().min(1.0).acos();
                (t.to_degrees(), h.to_degrees(), i.to_degrees())
            }
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        let st = e.sigma_tilt_heading.unwrap_or_default();
        let b = e.gyro_bias.unwrap_or_default();
        writeln!(
            o,
            "{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{},{},{},{:.4},{:.4},{:.4},{:.1},{:.3}",
            smp.t_s,
            et,
            eh,
            ei,
            st.x.to_degrees(),
            st.y.to_degrees(),
            e.flags.acc_rejected as u8,
            e.flags.mag_disturbed as u8,
            e.flags.rest as u8,
            b.x.to_degrees(),
            b.y.to_degrees(),
            b.z.to_degrees(),
            smp.gyr.norm().to_degrees(),
            (smp.acc.norm() / 9.81 - 1.0)
        )
        .unwrap();
    }
}
