//! Keeps ARCHITECTURE.md honest (rust-analyzer's habit): every crate in `crates/` is in the
//! code map, and every crate root opens with a `//!` guided tour.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn every_crate_is_in_the_code_map_and_documented() {
    let map = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut count = 0;
    for entry in std::fs::read_dir(root().join("crates")).unwrap() {
        let dir = entry.unwrap().path();
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        assert!(map.contains(&format!("`crates/{name}`")), "crates/{name} is missing from ARCHITECTURE.md");
        let lib = dir.join("src/lib.rs");
        let main = dir.join("src/main.rs");
        let root_file = if lib.exists() { lib } else { main };
        let text = std::fs::read_to_string(&root_file).unwrap();
        assert!(text.starts_with("//!"), "{} has no //! crate documentation", root_file.display());
        count += 1;
    }
    assert!(count >= 5);
}
