//! `hra advantages [--input FILE|-]`: hra-core's advantage math as a JSON filter, for non-Rust
//! users and our own oracle tests.
//!
//! The case schema, its parser and the computation are [`hra_core::cases`]; this command reads
//! the text (a file or standard input), prints the output JSON and turns a
//! [`hra_core::cases::CaseError`] (one line naming the field, e.g. `cases[2].values[3][0][1]: …`)
//! into an [`InputError`], exit code 2.

use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use crate::InputError;

/// Arguments of `hra advantages`.
#[derive(clap::Args)]
pub struct Args {
    /// JSON file with one case or {"cases": [...]}; `-` (the default) reads standard input.
    #[arg(long, short, default_value = "-")]
    input: PathBuf,
}

/// Runs the command: read, validate, compute, print.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let text = read_input(&args.input)?;
    let output =
        hra_core::cases::compute_json(&text).map_err(|e| InputError::new(e.to_string()))?;
    println!("{output}");
    Ok(ExitCode::SUCCESS)
}

fn read_input(path: &PathBuf) -> anyhow::Result<String> {
    let mut text = String::new();
    if path.as_os_str() == "-" {
        std::io::stdin()
            .read_to_string(&mut text)
            .context("reading the cases from standard input")?;
    } else {
        text = std::fs::read_to_string(path).map_err(|e| {
            InputError::new(format!("--input {}: cannot read: {e}", path.display()))
        })?;
    }
    Ok(text)
}
