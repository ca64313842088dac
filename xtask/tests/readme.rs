//! Keeps the README's Quick start and CI in step: the README's "Test command" block holds one
//! command, and `.ci/run` runs exactly that line.

use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The lines of the first fenced code block in `text`.
fn first_block(text: &str) -> Vec<String> {
    let mut lines = text.lines().skip_while(|l| !l.starts_with("```")).skip(1);
    lines.by_ref().take_while(|l| !l.starts_with("```")).map(str::to_owned).collect()
}

/// The Quick start's first code block holds the two commands, the main job and then the
/// test command, and `.ci/run` runs exactly that test line.
#[test]
fn ci_runs_the_readme_test_command() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let quick_start = &readme[..readme.find("## What it is").expect("README has its sections")];
    let block = first_block(quick_start);
    assert_eq!(block.len(), 2, "the Quick start's block holds the main job and the test command: {block:?}");
    let test = &block[1];
    assert!(test.starts_with("cargo test"), "the second command is cargo's test command: {test:?}");
    let heading = &quick_start[quick_start.find("### Test command").expect("a Test command heading")..];
    assert_eq!(first_block(heading), std::slice::from_ref(test), "the Test command heading's block is the same line");
    let ci = std::fs::read_to_string(root().join(".ci/run")).unwrap();
    assert!(ci.lines().any(|l| l.trim() == test), ".ci/run does not run {test:?}");
}
