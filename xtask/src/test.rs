//! `cargo xtask test`: every test of the project from one command on a fresh machine. It
//! installs what the tests need where it can — headless Chromium for the report's browser
//! check, from Debian's packages when running as root — and then runs `cargo test
//! --workspace`. A machine where Chromium cannot be installed still runs every test; the
//! browser check then says it was skipped. Then the Python package's pytest suite
//! ([`crate::python`]): the wheel built, installed into a fresh venv, tested there. Last the
//! generated-data checks: the bundled presets and the committed thesis reproduction report
//! must be what the code makes (`presets --check`, `reproduce --check`).

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Browser executables the report check looks for (as `crates/cli/tests/report_browser.rs`).
const BROWSERS: [&str; 3] = ["chromium", "chromium-browser", "google-chrome"];

fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?).map(|d| d.join(name)).find(|p| p.is_file())
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Installs Debian's `chromium` if no browser is on the PATH and this is a root shell with
/// apt-get; says what it did or why not.
fn ensure_browser() {
    if BROWSERS.iter().any(|b| on_path(b).is_some()) || std::env::var_os("WHEELSPEED_CHROMIUM").is_some() {
        return;
    }
    if on_path("apt-get").is_none() || !is_root() {
        eprintln!("xtask test: no Chromium and no root apt-get: the report's browser check will be skipped");
        return;
    }
    eprintln!("xtask test: installing chromium (Debian) for the report's browser check");
    let install = || {
        Command::new("apt-get")
            .args(["install", "-y", "-q", "--no-install-recommends", "chromium"])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    };
    // A fresh machine may have no package lists yet.
    let ok =
        install() || (Command::new("apt-get").args(["update", "-q"]).status().is_ok_and(|s| s.success()) && install());
    if !ok {
        eprintln!("xtask test: installing chromium failed: the report's browser check will be skipped");
    }
}

/// Runs the project's tests; `extra` goes to `cargo test`.
pub fn run(root: &Path, extra: &[String]) -> Result<()> {
    ensure_browser();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args(["test", "--workspace"])
        .args(extra)
        .status()
        .context("running cargo test")?;
    if !status.success() {
        bail!("cargo test --workspace failed");
    }
    crate::python::test(root, &crate::python::cli_binary(root)?)?;
    crate::presets::run(root, true)?;
    crate::reproduce::run(root, &[], true, None)
}
