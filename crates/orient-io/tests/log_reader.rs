//! Reader tests: conversions, mapping, preambles, gaps and every bad-input error with its line.

use orient_io::log::{
    AccUnit, GyrUnit, LogError, LogReader, MagUnit, ReadOptions, Record, UnitOverrides,
};
use std::f64::consts::PI;

fn read(csv: &str, opts: &ReadOptions) -> Result<LogReader, LogError> {
    LogReader::from_reader(std::io::Cursor::new(csv.to_string()), "test.csv", opts)
}

fn all(csv: &str, opts: &ReadOptions) -> Result<Vec<Record>, LogError> {
    read(csv, opts)?.read_all()
}

/// The first error of reading `csv` with default options.
fn first_err(csv: &str) -> LogError {
    match all(csv, &ReadOptions::default()) {
        Ok(_) => panic!("expected an error for\n{csv}"),
        Err(e) => e,
    }
}

const HEAD: &str = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";

#[test]
fn broad_style_row() {
    let csv = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_qw,ref_qx,ref_qy,ref_qz,movement\n\
               0.000000,-0.001064651,-0.004260349,0.005326745,-0.2361874,-0.3631649,9.919315,0.2226069,15.82182,-38.33789,0.9997327,-0.01964271,0.01212263,-0.001288933,0\n\
               0.003500,1,2,3,4,5,6,,,,NaN,NaN,NaN,NaN,1\n";
    let r = all(csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.len(), 2);
    let a = &r[0];
    assert_eq!(a.line, 2);
    assert_eq!(a.sample.t_s, 0.0);
    assert_eq!(a.sample.gyr.x, -0.001064651);
    assert_eq!(a.sample.acc.z, 9.919315);
    assert_eq!(a.sample.mag.unwrap().z, -38.33789);
    let q = a.ref_q.unwrap();
    assert!((q.w - 0.9997327).abs() < 1e-6 && (q.norm() - 1.0).abs() < 1e-12);
    assert_eq!(a.movement, Some(false));
    let b = &r[1];
    assert_eq!(b.line, 3);
    assert_eq!(b.sample.t_s, 0.0035);
    assert_eq!(b.sample.mag, None);
    assert_eq!(b.ref_q, None);
    assert_eq!(b.movement, Some(true));
}

#[test]
fn units_by_suffix_are_converted() {
    let csv = "t_ms,gyr_x_deg_s,gyr_y_deg_s,gyr_z_deg_s,acc_x_g,acc_y_g,acc_z_g,mag_x_gauss,mag_y_gauss,mag_z_gauss,temp_c\n\
               1000,90,-180,360,1,0.5,-2,0.5,-0.25,0.01,31.5\n";
    let r = all(csv, &ReadOptions::default()).unwrap();
    let s = r[0].sample;
    // Hand-checked: 1000 ms = 1 s; 90 °/s = π/2 rad/s; 1 g = 9.80665 m/s²; 1 G = 100 µT.
    assert_eq!(s.t_s, 1.0);
    assert!((s.gyr.x - PI / 2.0).abs() < 1e-15);
    assert!((s.gyr.y + PI).abs() < 1e-15);
    assert!((s.gyr.z - 2.0 * PI).abs() < 1e-15);
    assert_eq!(s.acc.x, 9.80665);
    assert_eq!(s.acc.y, 4.903325);
    assert_eq!(s.acc.z, -19.6133);
    let m = s.mag.unwrap();
    assert_eq!((m.x, m.y, m.z), (50.0, -25.0, 1.0));
    assert_eq!(s.temp_c, Some(31.5));

    let csv = "t_us,gyr_x_counts,gyr_y_counts,gyr_z_counts,acc_x_mg,acc_y_mg,acc_z_mg,mag_x_nt,mag_y_nt,mag_z_nt\n\
               2500,100,-7,32768,1000,-500,0,48000,-1500,250\n";
    let r = read(csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.units().gyr, GyrUnit::Counts);
    let s = r.read_all_first();
    assert_eq!(s.t_s, 0.0025);
    assert_eq!((s.gyr.x, s.gyr.y, s.gyr.z), (100.0, -7.0, 32768.0));
    assert!((s.acc.x - 9.80665).abs() < 1e-14 && (s.acc.y + 4.903325).abs() < 1e-14);
    let m = s.mag.unwrap();
    assert!((m.x - 48.0).abs() < 1e-12 && (m.y + 1.5).abs() < 1e-12 && (m.z - 0.25).abs() < 1e-12);
}

trait FirstSample {
    fn read_all_first(self) -> orient_core::ImuSample<f64>;
}
impl FirstSample for LogReader {
    fn read_all_first(mut self) -> orient_core::ImuSample<f64> {
        self.next().unwrap().unwrap().sample
    }
}

#[test]
fn caller_units_override_suffixes() {
    let csv = "t_s,gyr_x_rad_s,gyr_y_rad_s,gyr_z_rad_s,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n\
               0,180,0,0,1,0,0,1,2,3\n";
    let opts = ReadOptions {
        units: UnitOverrides {
            gyr: Some(GyrUnit::DegPerSec),
            acc: Some(AccUnit::G),
            mag: Some(MagUnit::Normalized),
            time: None,
        },
        ..ReadOptions::default()
    };
    let r = read(csv, &opts).unwrap();
    assert_eq!(r.units().mag, MagUnit::Normalized);
    let s = r.read_all_first();
    assert!((s.gyr.x - PI).abs() < 1e-15);
    assert_eq!(s.acc.x, 9.80665);
    assert_eq!(s.mag.unwrap().z, 3.0);
}

#[test]
fn column_map_rate_and_extras() {
    let csv = "part,AccX,AccY,AccZ,GyrX,GyrY,GyrZ\nx_a,1,2,3,4,5,6\nx_a,7,8,9,10,11,12\n";
    let opts = ReadOptions::default()
        .parse_column_map("acc=Acc,gyr=Gyr")
        .unwrap()
        .rate_hz(4.0);
    let mut r = read(csv, &opts).unwrap();
    assert_eq!(r.columns().extra(), vec!["part"]);
    let a = r.next().unwrap().unwrap();
    let b = r.next().unwrap().unwrap();
    assert!(r.next().is_none());
    assert_eq!(a.sample.t_s, 0.0);
    assert_eq!(b.sample.t_s, 0.25);
    assert_eq!(b.sample.acc.y, 8.0);
    assert_eq!(b.sample.gyr.z, 12.0);
    assert_eq!(a.get("part"), Some("x_a"));
    assert_eq!(a.get("PART"), Some("x_a"));
    assert_eq!(b.get_f64("AccZ").unwrap().unwrap(), 9.0);
    assert!(a.get_f64("part").unwrap().is_err());
    assert_eq!(a.get("missing"), None);
}

#[test]
fn preamble_is_skipped_and_gives_the_rate() {
    let csv = "Fs,100\nLogging Type,0\nInitialization time,36.5\nWaiting time,3\nax,ay,az,gx,gy,gz\n\
               -12,-812,15032,-447,156,-86\n-208,-828,14796,-398,132,-63\n";
    let opts = ReadOptions::default()
        .parse_column_map("acc=a,gyr=g")
        .unwrap();
    let mut r = read(csv, &opts).unwrap();
    assert_eq!(r.header_line(), 5);
    assert_eq!(r.preamble().len(), 4);
    assert_eq!(r.rate_hz(), Some(100.0));
    let a = r.next().unwrap().unwrap();
    let b = r.next().unwrap().unwrap();
    assert_eq!(a.line, 6);
    assert_eq!(b.line, 7);
    assert_eq!(b.sample.t_s, 0.01);
    assert_eq!(a.sample.acc.z, 15032.0);

    // Magnetometer only (QMC5883L layout), sensors optional.
    let csv = "Fs,50.00\nInitialization time,60\nmx,my,mz\n6202,682,4812\n6177,682,4827\n";
    let opts = ReadOptions::default()
        .parse_column_map("mag=m")
        .unwrap()
        .sensors_optional();
    let r = all(csv, &opts).unwrap();
    assert_eq!(r[1].sample.t_s, 0.02);
    assert_eq!(r[1].line, 5);
    assert_eq!(r[0].sample.mag.unwrap().x, 6202.0);
    assert!(r[0].sample.gyr.x.is_nan());

    // An explicit skip count.
    let csv = "some title\nt_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,0\n";
    let opts = ReadOptions {
        skip_lines: Some(1),
        ..ReadOptions::default()
    };
    let r = all(csv, &opts).unwrap();
    assert_eq!(r[0].line, 3);
}

#[test]
fn gaps_are_reported() {
    let mut csv = String::from(HEAD);
    let mut t = 0.0;
    for k in 0..100 {
        t += if k == 50 { 0.5 } else { 0.01 };
        csv.push_str(&format!("{t},0,0,0,0,0,9.8\n"));
    }
    let mut r = read(&csv, &ReadOptions::default()).unwrap();
    let n = r.by_ref().filter(|x| x.is_ok()).count();
    assert_eq!(n, 100);
    assert_eq!(r.gaps().len(), 1);
    assert_eq!(r.gap_count(), 1);
    let g = r.gaps()[0];
    // Data row k sits on line k + 2; the gap is before row 50.
    assert_eq!(g.line, 52);
    assert!((g.dt() - 0.5).abs() < 1e-9);
    assert!((r.nominal_dt().unwrap() - 0.01).abs() < 1e-9);

    // With a nominal rate, even an early gap is found.
    let csv = format!("{HEAD}0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n0.51,0,0,0,0,0,0\n");
    let mut r = read(&csv, &ReadOptions::default().rate_hz(100.0)).unwrap();
    r.by_ref().for_each(|x| assert!(x.is_ok()));
    assert_eq!(r.gaps().len(), 1);
    assert_eq!(r.gaps()[0].line, 3);
}

fn assert_names(e: &LogError, line: u64, column: Option<&str>) {
    let m = e.to_string();
    assert_eq!(e.line(), Some(line), "{m}");
    assert!(m.contains("test.csv"), "no file in: {m}");
    assert!(
        m.contains(&format!("line {line}")),
        "no line {line} in: {m}"
    );
    if let Some(c) = column {
        assert!(m.contains(&format!("`{c}`")), "no column {c} in: {m}");
    }
}

#[test]
fn missing_column_names_it_and_lists_headers() {
    let e = first_err("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_z,Foo\n0,0,0,0,0,0,0\n");
    assert!(matches!(e, LogError::MissingColumn { .. }));
    assert_names(&e, 1, Some("acc_y"));
    assert!(
        e.to_string()
            .contains("headers found: t_s, gyr_x, gyr_y, gyr_z, acc_x, acc_z, Foo")
    );
}

#[test]
fn non_numeric_field() {
    let e = first_err(&format!("{HEAD}0,0,0,0,0,0,0\n0.01,0,zero,0,0,0,0\n"));
    assert!(matches!(e, LogError::NonNumeric { .. }));
    assert_names(&e, 3, Some("gyr_y"));
    assert!(e.to_string().contains("`zero`"));
}

#[test]
fn nan_in_gyr_and_inf_in_acc() {
    let e = first_err(&format!("{HEAD}0,0,0,0,0,0,0\n0.01,0,0,NaN,0,0,0\n"));
    assert!(matches!(e, LogError::NotFinite { .. }));
    assert_names(&e, 3, Some("gyr_z"));
    let e = first_err(&format!("{HEAD}0,0,0,0,0,inf,0\n"));
    assert_names(&e, 2, Some("acc_y"));
    let e = first_err(&format!("{HEAD}NaN,0,0,0,0,0,0\n"));
    assert_names(&e, 2, Some("t_s"));
    let e = first_err(&format!("{HEAD}0,,0,0,0,0,0\n"));
    assert!(matches!(e, LogError::EmptyField { .. }));
    assert_names(&e, 2, Some("gyr_x"));
    // Magnetometer NaN is "no sample", infinity is an error.
    let csv = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n0,0,0,0,0,0,0,NaN,1,2\n0.1,0,0,0,0,0,0,1,-inf,2\n";
    let mut r = read(csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.next().unwrap().unwrap().sample.mag, None);
    let e = r.next().unwrap().unwrap_err();
    assert_names(&e, 3, Some("mag_y"));
}

#[test]
fn non_increasing_time() {
    let e = first_err(&format!(
        "{HEAD}0,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n"
    ));
    assert!(matches!(e, LogError::NonIncreasingTime { .. }));
    assert_names(&e, 4, Some("t_s"));
    let e = first_err(&format!("{HEAD}1,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n"));
    assert_names(&e, 3, Some("t_s"));
}

#[test]
fn wrong_field_count() {
    let e = first_err(&format!("{HEAD}0,0,0,0,0,0,0\n0.01,0,0,0,0,0\n"));
    assert!(matches!(
        e,
        LogError::FieldCount {
            expected: 7,
            found: 6,
            ..
        }
    ));
    assert_names(&e, 3, None);
    let e = first_err(&format!("{HEAD}0,0,0,0,0,0,0,0\n"));
    assert_names(&e, 2, None);
}

#[test]
fn bad_flag_and_quaternion() {
    let csv = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,ref_qw,ref_qx,ref_qy,ref_qz,movement\n\
               0,0,0,0,0,0,0,1,0,0,0,2\n0.1,0,0,0,0,0,0,0,0,0,0,1\n";
    let mut r = read(csv, &ReadOptions::default()).unwrap();
    let e = r.next().unwrap().unwrap_err();
    assert_names(&e, 2, Some("movement"));
    // A row error leaves the reader usable.
    let e = r.next().unwrap().unwrap_err();
    assert!(matches!(e, LogError::BadQuaternion { .. }));
    assert_names(&e, 3, None);
    assert!(r.next().is_none());
}

#[test]
fn line_numbers_stay_right_after_quoted_newlines_and_blank_lines() {
    let csv = format!("{HEAD}0,0,0,0,0,0,0\n\n0.01,0,0,0,0,0,0\n0.02,0,0,0,0,0,x\n");
    let mut r = read(&csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.next().unwrap().unwrap().line, 2);
    assert_eq!(r.next().unwrap().unwrap().line, 4);
    assert_names(&r.next().unwrap().unwrap_err(), 5, Some("acc_z"));
}

#[test]
fn empty_and_missing_files() {
    assert!(matches!(first_err(""), LogError::Empty { .. }));
    let e = LogReader::open("/nonexistent/dir/x.csv", &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, LogError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/x.csv"));
    let e = read(HEAD, &ReadOptions::default().rate_hz(-1.0)).unwrap_err();
    assert!(matches!(e, LogError::BadOption { .. }), "{e}");
    // Header only: no rows, no error.
    assert!(all(HEAD, &ReadOptions::default()).unwrap().is_empty());
    // Invalid UTF-8 in a row is an error naming the line, not a panic.
    let mut bytes = HEAD.as_bytes().to_vec();
    bytes.extend_from_slice(b"0,0,0,0,0,0,\xff\n");
    let mut r = LogReader::from_reader(
        std::io::Cursor::new(bytes),
        "test.csv",
        &ReadOptions::default(),
    )
    .unwrap();
    let e = r.next().unwrap().unwrap_err();
    assert_eq!(e.line(), Some(2), "{e}");
}

#[test]
fn crlf_quotes_and_bom() {
    let csv = "\u{feff}\"t_s\",gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,\"note, with comma\"\r\n0,1,2,3,4,5,6,\"a, b\"\r\n0.01,1,2,3,4,5,6,c\r\n0.02,1,2,x,4,5,6,c";
    let mut r = read(csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.header()[0], "t_s");
    assert_eq!(r.columns().extra(), vec!["note, with comma"]);
    let a = r.next().unwrap().unwrap();
    assert_eq!(a.get("note, with comma"), Some("a, b"));
    assert_eq!(r.next().unwrap().unwrap().line, 3);
    // The last line has no line end and still gets its number.
    assert_names(&r.next().unwrap().unwrap_err(), 4, Some("gyr_z"));
    assert!(r.next().is_none());
}

#[test]
fn classic_mac_line_ends() {
    let csv = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\r0,0,0,0,0,0,0\r\r0.1,0,0,0,0,0,z\r";
    let mut r = read(csv, &ReadOptions::default()).unwrap();
    assert_eq!(r.next().unwrap().unwrap().line, 2);
    assert_names(&r.next().unwrap().unwrap_err(), 4, Some("acc_z"));
    assert!(r.next().is_none());
}

/// A stream that hands out at most `step` bytes per read: every line end and CR falls on a
/// read boundary somewhere.
struct Trickle {
    data: Vec<u8>,
    at: usize,
    step: usize,
}

impl std::io::Read for Trickle {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.step.min(buf.len()).min(self.data.len() - self.at);
        buf[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// A row as read: the record and its raw `note` field, or the error message.
type Row = Result<(Record, Option<String>), String>;

/// Every row of `data` (read `step` bytes at a time) as the iterator gives it, and as
/// `read_into` gives it into one reused record.
fn both_ways(data: &[u8], step: usize) -> [Vec<Row>; 2] {
    let open = || {
        let t = Trickle {
            data: data.to_vec(),
            at: 0,
            step,
        };
        LogReader::from_reader(t, "t.csv", &ReadOptions::default()).unwrap()
    };
    let note = |r: &Record| r.get("note").map(str::to_string);
    let iterated = open()
        .map(|r| r.map(|r| (r.clone(), note(&r))).map_err(|e| e.to_string()))
        .collect();
    let mut reader = open();
    let mut rec = Record::default();
    let mut reused = Vec::new();
    while let Some(r) = reader.read_into(&mut rec) {
        reused.push(
            r.map(|()| (rec.clone(), note(&rec)))
                .map_err(|e| e.to_string()),
        );
    }
    [iterated, reused]
}

#[test]
fn read_into_gives_the_rows_and_errors_of_the_iterator_at_any_read_size() {
    let lf = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,ref_qw,ref_qx,ref_qy,ref_qz,movement,note\n\
              0.0,-0.001064651,0.002131047,0.007457792,-0.2361874,-0.3298109,9.899695,0.2226069,15.82182,-38.33789,0.9997339,-0.0194924,0.01225045,-0.001444285,0,a\n\
              0.01,1,2,3,4,5,6,,,,nan,nan,nan,nan,1,\"b, quoted\"\n\
              \n\
              0.02,1,2,x,4,5,6,1,2,3,1,0,0,0,TRUE,c\n\
              0.03,1,2,3,4,5,6,1,2,3,1,0,0,0,yes,d\n\
              0.04,1,2,3,4,5,6,1,2,3,1,0,0,0\n\
              0.04,1,2,3,4,5,6,1,2,3,1,0,0,0,0.0,e\n\
              0.05, 1 ,2,3,4,5,6,1,2,3,0,0,0,0,1,f\n\
              0.06,1e-3,+2,3.,.4,5,6,1,2,3,2,0,0,0,False,g\n";
    let crlf = lf.replace('\n', "\r\n");
    let cr = lf.replace('\n', "\r");
    let reference = both_ways(lf.as_bytes(), 1 << 16);
    let [it, reused] = &reference;
    assert_eq!(it, reused);
    assert_eq!(it.len(), 8, "{it:#?}");
    assert_eq!(it[1].as_ref().unwrap().1.as_deref(), Some("b, quoted"));
    for (row, text) in [
        (2, "t.csv line 5, column `gyr_z`"),
        (3, "line 6, column `movement`"),
        (4, "line 7: 14 fields, the header has 16"),
        (6, "line 9, columns `ref_qw"),
    ] {
        let e = it[row].as_ref().unwrap_err();
        assert!(e.contains(text), "{e}");
    }
    let last = it[7].as_ref().unwrap();
    assert_eq!(last.0.line, 10);
    assert_eq!(last.0.sample.gyr.x, 1e-3);
    assert_eq!(last.0.sample.acc.x, 0.4);
    assert_eq!(last.0.movement, Some(false));
    for text in [lf, crlf.as_str(), cr.as_str()] {
        for step in [1, 2, 3, 7, 64, 1 << 16] {
            assert_eq!(both_ways(text.as_bytes(), step), reference, "step {step}");
        }
    }
}

#[test]
fn a_line_longer_than_the_cap_is_an_error_with_its_line_at_any_read_size() {
    let max = orient_io::log::reader::MAX_LINE_BYTES;
    for (len, step) in [
        (max, 1 << 16),
        (max + 1, 1 << 16),
        (max + 1, 4093),
        (max, 4093),
    ] {
        let mut data = format!("{HEAD}0,0,0,0,0,0,0\n").into_bytes();
        data.extend(std::iter::repeat_n(b'1', len));
        data.extend_from_slice(b"\r\n0.1,0,0,0,0,0,0\n");
        let t = Trickle { data, at: 0, step };
        let r = LogReader::from_reader(t, "t.csv", &ReadOptions::default()).unwrap();
        let rows: Vec<_> = r.collect();
        assert!(rows[0].is_ok());
        let e = rows[1].as_ref().unwrap_err();
        if len > max {
            assert!(matches!(e, LogError::LineTooLong { line: 3, .. }), "{e}");
            assert_eq!(rows.len(), 2);
        } else {
            // A line of exactly the cap is read (and is one field, not seven).
            assert!(matches!(e, LogError::FieldCount { line: 3, .. }), "{e}");
            assert_eq!(rows.len(), 3);
        }
    }
}
