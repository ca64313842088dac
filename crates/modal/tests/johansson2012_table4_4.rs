//! Thesis Table 4.4: natural frequencies below 400 Hz of the 19-body 4WD driveline,
//! 4,37 8,92 9,42 9,42 15,04 46,34 74,05 111,21 212,84 Hz.
//!
//! MODEL.md §5.2: the table is reproduced within 0.1 % with x = 0.28 and the inertia rule
//! J15 = J10/x, J16 = J11/x (the "table's rule"), while the text's rule J15 = J10·x gives
//! 4.40, 8.93, 9.42, 9.42, 15.23, 48.08, 79.06, 111.29, 221.4 Hz. The first set is checked to
//! one unit of the table's last printed digit (tighter than the 0.1 % MODEL.md states); the second to ±1 unit of its last printed digit (MODEL.md
//! prints it rounded, and 48.0754 sits on the rounding boundary of 48.08).

use driveline::Driveline;
use driveline::samples::thesis::TABLE_4_4_HZ;
use driveline::samples::{self, InertiaRule, THESIS_LENGTH_RATIO};
const TEXT_RULE: [(f64, f64); 9] = [
    (4.40, 0.01),
    (8.93, 0.01),
    (9.42, 0.01),
    (9.42, 0.01),
    (15.23, 0.01),
    (48.08, 0.01),
    (79.06, 0.01),
    (111.29, 0.01),
    (221.4, 0.1),
];

fn below_400(rule: InertiaRule) -> Vec<f64> {
    let asm = Driveline::new(samples::rabeih_4wd(THESIS_LENGTH_RATIO, rule)).unwrap().assemble(None).unwrap();
    modal::Modes::new(&asm).unwrap().frequencies_hz().into_iter().filter(|&f| f < 400.0).collect()
}

#[test]
fn table_4_4_with_the_tables_inertia_rule_to_its_printed_precision() {
    let ours = below_400(InertiaRule::Table);
    assert_eq!(ours.len(), TABLE_4_4_HZ.len(), "{ours:?}");
    for (o, t) in ours.iter().zip(TABLE_4_4_HZ) {
        assert!((o - t.value).abs() <= t.last_digit, "ours {o:.4} Hz vs Table 4.4 {} Hz", t.text);
        assert!(((o - t.value) / t.value).abs() <= 1e-3, "MODEL.md's 0.1 %");
    }
}

#[test]
fn the_texts_inertia_rule_gives_the_other_set() {
    let ours = below_400(InertiaRule::Text);
    assert_eq!(ours.len(), TEXT_RULE.len(), "{ours:?}");
    for (o, (t, unit)) in ours.iter().zip(TEXT_RULE) {
        assert!((o - t).abs() <= unit, "ours {o:.4} Hz vs MODEL.md §5.2 {t} Hz");
    }
    // And it does *not* reproduce Table 4.4: the 6th mode misses 46.34 Hz by more than 3 %.
    let t = TABLE_4_4_HZ[5].value;
    assert!(((ours[5] - t) / t).abs() > 0.03);
}
