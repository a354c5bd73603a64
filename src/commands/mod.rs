//! One module per `hra` subcommand.

pub mod advantages;
pub mod bench;
pub mod env;
pub mod env_stats;
pub mod eval;
pub mod plot;
pub mod report;
pub mod report_runs;
pub mod sweep;
pub mod train;
