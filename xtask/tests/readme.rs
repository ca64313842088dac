//! Keeps the README's Quick start and CI in step: the README's "Test command" block holds one
//! command, and `.ci/run` runs exactly that line.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The lines of the first fenced code block after `label` in `text`.
fn block_after(text: &str, label: &str) -> Vec<String> {
    let after = &text[text.find(label).unwrap_or_else(|| panic!("README has no {label:?}"))..];
    let mut lines = after.lines().skip_while(|l| !l.starts_with("```")).skip(1);
    lines.by_ref().take_while(|l| !l.starts_with("```")).map(str::to_owned).collect()
}

#[test]
fn ci_runs_the_readme_test_command() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let quick_start = &readme[..readme.find("## What it is").expect("README has its sections")];
    let test = block_after(quick_start, "### Test command");
    assert_eq!(test.len(), 1, "the test command block holds one command: {test:?}");
    assert!(!block_after(quick_start, "### Main job").is_empty(), "the main job's block");
    let ci = std::fs::read_to_string(root().join(".ci/run")).unwrap();
    assert!(ci.lines().any(|l| l.trim() == test[0]), ".ci/run does not run {:?}", test[0]);
}
