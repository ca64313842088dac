//! Thesis Table 4.3: the natural frequencies below 400 Hz of Rabeih's 14-body 2WD driveline
//! (Table 4.1 parameters, all ratios 1) are 4,03 9,42 12,59 50,856 109,68 139,04 Hz.
//!
//! Tolerance: one unit of the last printed digit. The thesis's printing is not consistent
//! rounding: 50.8565 is printed as 50,856 (truncated) and 12.5846 as 12,59 (12.5846 →
//! 12.585 → 12.59, a double rounding), while 4.0286 → 4,03 is rounded. "Our value, rounded or
//! truncated, or double-rounded" is covered by ±1 unit of the last digit and nothing looser.

use driveline::samples::thesis::TABLE_4_3_HZ;
use driveline::{Driveline, samples};

#[test]
fn table_4_3_natural_frequencies_below_400_hz() {
    let asm = Driveline::new(samples::rabeih_2wd()).unwrap().assemble(None).unwrap();
    let modes = modal::Modes::new(&asm).unwrap();
    let below: Vec<f64> = modes.frequencies_hz().into_iter().filter(|&f| f < 400.0).collect();
    assert_eq!(below.len(), TABLE_4_3_HZ.len(), "Table 4.3 lists six frequencies below 400 Hz: {below:?}");
    for (ours, t) in below.iter().zip(TABLE_4_3_HZ) {
        assert!((ours - t.value).abs() <= t.last_digit, "ours {ours:.5} Hz vs Table 4.3 {} Hz", t.text);
    }
    // MODEL.md §5.1: the next one is ≈ 427 Hz.
    assert!((modes.frequency_hz(6) - 427.0).abs() < 1.0);
}
