//! What the repository commits as generated data is what the code makes now: the bundled
//! presets (`data/*.ron`, `data/engines/*.ron`) and the thesis reproduction report
//! (`docs/reproduction.md`). Each test runs the xtask's own `--check`, which fails naming the
//! file that differs and the command that rewrites it.

use std::process::Command;

/// Runs `cargo xtask <args>` (the binary this package builds) and fails with its output.
fn xtask(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask")).args(args).output().expect("running the xtask binary");
    assert!(
        out.status.success(),
        "`cargo xtask {}` failed:\n{}\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_bundled_presets_are_what_the_generators_make() {
    xtask(&["presets", "--check"]);
}

#[test]
fn the_committed_reproduction_report_is_what_the_model_computes() {
    xtask(&["reproduce", "--check"]);
}
