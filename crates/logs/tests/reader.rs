//! The log reader's contract: the documented format reads, units convert, and every bad
//! input of issue 13 gives an error naming the line and the column — never a panic, never a
//! silently repaired value.

use logs::{Error, Log};

fn read(text: &str) -> Result<Log, Error> {
    Log::from_reader(text.as_bytes(), "run.csv", Some(0.3))
}

const GOOD: &str = "time_s,engine_speed_rpm,gear,rear_left_rad_s,front_right_rpm,rear_right_km_h\n\
                    0.000,1000,4,30.0,300,32.4\n0.005,1001,4,30.1,300,32.4\n0.010,1002,4,30.2,300,32.4\n";

#[test]
fn the_documented_format_reads_and_converts_units() {
    let log = read(GOOD).unwrap();
    assert_eq!(log.times_s.len(), 3);
    assert!((log.sample_rate_hz() - 200.0).abs() < 1e-9);
    assert_eq!(log.single_gear(), Some(4));
    assert_eq!(log.wheel("rear_left").unwrap()[2], 30.2);
    // 300 rpm = 10π rad/s; 32.4 km/h = 9 m/s on a 0.3 m radius = 30 rad/s.
    assert!((log.wheel("front_right").unwrap()[0] - 10.0 * std::f64::consts::PI).abs() < 1e-12);
    assert!((log.wheel("rear_right").unwrap()[0] - 30.0).abs() < 1e-12);
}

#[test]
fn a_log_round_trips_through_its_writer() {
    let log = read(GOOD).unwrap();
    let mut bytes = Vec::new();
    log.write_csv(&mut bytes).unwrap();
    let again = Log::from_reader(bytes.as_slice(), "again.csv", None).unwrap();
    assert_eq!(again.wheels, log.wheels);
    assert_eq!(again.gears, log.gears);
}

fn error(text: &str) -> String {
    read(text).unwrap_err().to_string()
}

#[test]
fn bad_input_is_named() {
    let h = "time_s,engine_speed_rpm,rear_left_rad_s\n";
    assert!(error("").contains("empty"));
    assert!(error(h).contains("empty"));
    assert!(error(&format!("{h}0,1000,30\n")).contains("1 samples"));
    // Truncated last row.
    let e = error(&format!("{h}0,1000,30\n0.005,1000,30\n0.01,1000\n"));
    assert!(e.contains("run.csv:4") && e.contains("2 cells"), "{e}");
    // Text in a number column.
    let e = error(&format!("{h}0,1000,30\n0.005,fast,30\n"));
    assert!(e.contains("run.csv:3") && e.contains("engine_speed_rpm") && e.contains("`fast`"), "{e}");
    // NaN row.
    let e = error(&format!("{h}0,1000,30\n0.005,1000,NaN\n"));
    assert!(e.contains("rear_left_rad_s") && e.contains("finite"), "{e}");
    // Time going backwards, and a missing sample.
    let e = error(&format!("{h}0,1000,30\n0.005,1000,30\n0.004,1000,30\n"));
    assert!(e.contains("run.csv:4") && e.contains("does not increase"), "{e}");
    let e = error(&format!("{h}0,1000,30\n0.005,1000,30\n0.015,1000,30\n"));
    assert!(e.contains("missing") && e.contains("nothing is interpolated"), "{e}");
    // Unknown wheel, missing column, km/h without a radius.
    let e = error("time_s,engine_speed_rpm,spare_rad_s\n0,1,2\n");
    assert!(e.contains("`spare_rad_s`") && e.contains("rear_left"), "{e}");
    let e = error("time_s,rear_left_rad_s\n0,1\n");
    assert!(e.contains("engine_speed_rpm") && e.contains("missing"), "{e}");
    let e = Log::from_reader("time_s,engine_speed_rpm,rear_left_km_h\n0,1,2\n".as_bytes(), "x.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("km/h") && e.contains("vehicle"), "{e}");
}

#[test]
fn garbage_is_refused_early() {
    // A large file without a newline is not read into memory as one record.
    let garbage = vec![b'x'; 4 * logs::MAX_HEADER_BYTES];
    let e = Log::from_reader(garbage.as_slice(), "junk.bin", None).unwrap_err();
    assert!(matches!(e, Error::NotCsv { .. }), "{e}");
    let binary: Vec<u8> = (0..200_000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8).collect();
    let e = Log::from_reader(binary.as_slice(), "junk.bin", None).unwrap_err();
    assert!(matches!(e, Error::NotCsv { .. } | Error::Column { .. }), "{e}");
}
