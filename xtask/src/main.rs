//! `cargo xtask <command>`: project automation (matklad's xtask convention; the alias is in
//! `.cargo/config.toml`). One module per subcommand.

mod bench_scaling;
mod example_log;
mod presets;
mod python;
mod reproduce;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "wheelspeed project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write the bundled presets `data/*.ron` and `data/engines/*.ron` from the `samples` modules.
    Presets {
        /// Do not write: fail if a committed preset differs from what the generator makes.
        #[arg(long)]
        check: bool,
    },
    /// Reproduce every table and study of the thesis (in parallel) and write docs/reproduction.md.
    Reproduce {
        /// Run only these keys (repeatable); the report is then not written.
        #[arg(long)]
        only: Vec<String>,
        /// Do not write the report: fail if docs/reproduction.md differs from what the code computes.
        #[arg(long)]
        check: bool,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Write the README's model-updating example log `data/logs/a4-tdi-quattro-runup-43hz.csv`
    /// (a synthetic run-up with a known truth).
    ExampleLog,
    /// The Python package's tests: build the wheel, install it into a fresh venv, pytest
    /// (`cargo test --workspace` runs this through `xtask/tests/python.rs`).
    PythonTest,
    /// Print the large-model modal benchmarks (`cargo bench -p wheelspeed-modal --bench large`,
    /// run first) as a table by size, with each benchmark's fitted growth exponent.
    BenchScaling {
        /// Criterion's output directory (default: the target directory's `criterion`).
        #[arg(long)]
        criterion_dir: Option<PathBuf>,
    },
}

/// The workspace root (the parent of this crate's folder).
fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace root").to_path_buf()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Presets { check } => presets::run(&workspace_root(), check),
        Command::Reproduce { only, check, threads } => reproduce::run(&workspace_root(), &only, check, threads),
        Command::PythonTest => python::cli_binary(&workspace_root()).and_then(|b| python::test(&workspace_root(), &b)),
        Command::ExampleLog => example_log::run(&workspace_root()),
        Command::BenchScaling { criterion_dir } => bench_scaling::run(&workspace_root(), criterion_dir),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
