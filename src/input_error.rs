//! The error kind for bad user input, which maps to exit code 2.

use std::fmt;

/// Bad user input: a malformed config, file, argument or trace. `main` exits with code 2 for it.
///
/// The message names the offending field and, where possible, the fix.
#[derive(Debug)]
pub struct InputError(pub String);

impl InputError {
    /// Wraps a message into an `anyhow::Error` that exits with code 2.
    #[allow(clippy::new_ret_no_self)] // returns the anyhow wrapper every command propagates
    pub fn new(message: impl Into<String>) -> anyhow::Error {
        anyhow::Error::new(InputError(message.into()))
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Training stopped itself (a non-finite loss, gradient norm or parameter): `main` exits with
/// code 3. The message names the update and the term.
#[derive(Debug)]
pub struct TrainingStopped(pub String);

impl fmt::Display for TrainingStopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TrainingStopped {}
