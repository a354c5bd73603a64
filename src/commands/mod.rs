//! One module per `hra` subcommand.

pub mod advantages;
pub mod train;
