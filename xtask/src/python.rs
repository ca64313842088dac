//! The Python package's tests (`crates/python`): build the wheel with maturin, install it
//! into a fresh virtual environment beside its test dependencies, and run pytest there with
//! the CLI binary whose JSON the results must equal.
//!
//! Everything lives under the cargo target directory (`python/`): the tool venv with maturin
//! is kept between runs, the test venv is made fresh every run, so each run shows that the
//! built wheel installs into a clean environment.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// What the build and the tests need from PyPI, pinned to versions tested together (a
/// newer release may be tried by editing this list).
const BUILD_REQUIREMENTS: &[&str] = &["maturin==1.16.0"];
const TEST_REQUIREMENTS: &[&str] =
    &["pytest==9.2.0", "numpy==2.4.6", "pandas==3.1.2", "dask==2026.11.0", "distributed==2026.11.0"];

/// The interpreter the venvs are made from: `$WHEELSPEED_PYTHON`, else `python3`.
fn python() -> String {
    std::env::var("WHEELSPEED_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

fn run(command: &mut Command, what: &str) -> Result<()> {
    let status = command.status().with_context(|| format!("{what}: could not start {:?}", command.get_program()))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// A venv at `dir` (made if missing, or always when `fresh`) with `requirements` installed.
fn venv(dir: &Path, fresh: bool, requirements: &[&str]) -> Result<PathBuf> {
    if fresh && dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    let bin = dir.join("bin");
    if !bin.join("python").exists() {
        run(
            Command::new(python()).args(["-m", "venv"]).arg(dir),
            &format!(
                "making a virtual environment at {} (needs Python ≥ 3.9 with venv; set WHEELSPEED_PYTHON)",
                dir.display()
            ),
        )?;
    }
    run(
        Command::new(bin.join("python"))
            .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
            .args(requirements),
        &format!("pip install {}", requirements.join(" ")),
    )?;
    Ok(bin)
}

/// Builds the wheel (dev profile: it shares the build scripts and proc macros of the test
/// build — measured: a separate unoptimised profile rebuilt them all and made CI 1 min
/// slower), installs it into a fresh venv and runs the pytest suite; `wheelspeed_bin` is the
/// CLI for the JSON comparisons.
pub fn test(root: &Path, wheelspeed_bin: &Path) -> Result<()> {
    let base = target_dir(root).join("python");
    let tools = venv(&base.join("build-venv"), false, BUILD_REQUIREMENTS)?;
    let wheels = base.join("wheels");
    if wheels.exists() {
        std::fs::remove_dir_all(&wheels).with_context(|| format!("removing {}", wheels.display()))?;
    }
    eprintln!("xtask python-test: building the Python wheel");
    run(
        Command::new(tools.join("maturin"))
            .current_dir(root)
            .args(["build", "--quiet", "-m", "crates/python/Cargo.toml", "--out"])
            .arg(&wheels),
        "maturin build",
    )?;
    let wheel = std::fs::read_dir(&wheels)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .context("maturin wrote no wheel")?;
    eprintln!("xtask python-test: installing {} into a fresh venv", wheel.display());
    let bin = venv(&base.join("test-venv"), true, TEST_REQUIREMENTS)?;
    run(
        Command::new(bin.join("python"))
            .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
            .arg(&wheel),
        "pip install of the built wheel",
    )?;
    run(
        Command::new(bin.join("python"))
            .current_dir(root)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "crates/python/tests"])
            .env("WHEELSPEED_BIN", wheelspeed_bin),
        "pytest crates/python/tests",
    )
}

/// The CLI binary of the dev profile, built if needed.
pub fn cli_binary(root: &Path) -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    run(
        Command::new(cargo).current_dir(root).args(["build", "--quiet", "-p", "wheelspeed-cli", "--bin", "wheelspeed"]),
        "cargo build of the CLI",
    )?;
    Ok(target_dir(root).join("debug").join("wheelspeed"))
}
