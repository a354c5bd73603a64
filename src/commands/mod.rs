//! One module per `hra` subcommand.

pub mod advantages;
