//! The Python package's pytest suite, so that `cargo test --workspace` runs every test of the
//! project: `cargo xtask python-test` builds the wheel with maturin, installs it into a fresh
//! venv under the target directory with its pinned test dependencies from PyPI, and runs
//! pytest there against the CLI's JSON (`xtask/src/python.rs`). It needs Python ≥ 3.9 with
//! `venv` (`$WHEELSPEED_PYTHON` names another interpreter) and PyPI; without them it fails
//! saying which step could not run.

use std::process::Command;

#[test]
fn the_python_package_passes_its_pytest_suite() {
    // Output is not captured: the wheel build and pytest report as they go.
    let status =
        Command::new(env!("CARGO_BIN_EXE_xtask")).arg("python-test").status().expect("running the xtask binary");
    assert!(status.success(), "`cargo xtask python-test` failed ({status}); its output is above");
}
