//! The bundled engine presets in `data/engines/` are exactly what `engine::samples`
//! generates, each validates, and the geometry matches the thesis's tables.

use engine::{Engine, samples, spec_from_ron_str};
use std::path::PathBuf;

#[test]
fn data_files_equal_the_generator() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/engines");
    for generated in samples::presets() {
        let path = dir.join(format!("{}.ron", generated.name));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let parsed = spec_from_ron_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(parsed, generated, "{} is stale: run `cargo xtask presets`", path.display());
        Engine::new(parsed).unwrap();
    }
}

#[test]
fn geometry_matches_the_thesis_tables() {
    // Displacements as printed (Tables 5.7/6.1: 1968 cm³; 6.2: 1984 cm³), to the printed 1 cm³.
    let d = |s| Engine::new(s).unwrap().displacement_m3() * 1e6;
    assert!((d(samples::a4_2_0_tdi()) - 1968.0).abs() < 1.0);
    assert!((d(samples::a5_2_0_tfsi()) - 1984.0).abs() < 1.0);
    // Table 5.4 gives V_cl, from which ε ≈ 8.55 (MODEL.md §3).
    let gm = Engine::new(samples::gm_family2_si()).unwrap();
    assert!((gm.geometry().compression_ratio() - 8.555).abs() < 1e-3);
    // Every value the thesis does not give is marked assumed, and has a source entry.
    for s in samples::presets() {
        assert!(s.assumed.contains("thermo"), "{}", s.name);
        assert!(s.assumed.iter().all(|k| s.sources.contains_key(k)), "{}", s.name);
    }
    assert!(samples::a4_2_0_tdi().assumed.contains("rod_length_m"));
    assert!(!samples::gm_family2_si().assumed.contains("geometry"));
}
