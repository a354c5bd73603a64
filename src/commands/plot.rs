//! `hra plot RUN_DIR... [--out FILE.png|FILE.svg]`: learning curves of one or more runs.
//!
//! Reads each run directory with [`run_dir::read_curves`] (`config.json` for the legend label
//! and the grouping, `metrics.csv` and `eval.csv`; docs/runs.md), groups seeds of one
//! experiment with [`run_dir::group_runs`] and draws them with [`crate::plot`]. The trainer
//! draws the same plot of one run into `RUN_DIR/curves.png` ([`run_dir::write_run_curves`]).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use crate::plot::{self, ImageFormat};
use crate::run_dir;

/// Arguments of `hra plot`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run directories written by `hra train`; seeds of one config are drawn as mean ± std.
    #[arg(required = true, value_name = "RUN_DIR")]
    pub runs: Vec<PathBuf>,
    /// Output image, .png or .svg (default: RUN_DIR/curves.png for one run, ./curves.png for
    /// several).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Runs `hra plot`.
pub fn run(args: Args) -> Result<ExitCode> {
    let out = match (&args.out, args.runs.as_slice()) {
        (Some(out), _) => out.clone(),
        (None, [one]) => run_dir::curves_png(one),
        (None, _) => PathBuf::from("curves.png"),
    };
    // A wrong extension is reported before any file is read.
    ImageFormat::from_path(&out)?;
    let runs = args
        .runs
        .iter()
        .map(|dir| run_dir::read_curves(dir))
        .collect::<Result<Vec<_>>>()?;
    let groups = run_dir::group_runs(runs);
    plot::learning_curves(&groups, &out)?;
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}
