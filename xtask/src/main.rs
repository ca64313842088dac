//! `cargo xtask <command>`: project automation (matklad's xtask convention; the alias is in
//! `.cargo/config.toml`). One module per subcommand.

mod presets;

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
}

/// The workspace root (the parent of this crate's folder).
fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace root").to_path_buf()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Presets { check } => presets::run(&workspace_root(), check),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
