//! TensorBoard event files: a small writer of scalar summaries and a reader of what it wrote,
//! with the protobuf encoding done by hand (no `protoc`, no generated code).
//!
//! `hra train` writes them to `RUN_DIR/tb/` with `log.tensorboard` (the run directory:
//! `docs/runs.md`); `tensorboard --logdir runs/` shows every run.
//!
//! # Format
//! A file `events.out.tfevents.{unix_secs}.{hostname}` (`.1`, `.2`, … appended if taken) is a
//! sequence of TFRecords:
//!
//! | bytes | contents |
//! |---|---|
//! | 8 | `length` of the data, u64 little-endian |
//! | 4 | masked CRC-32C of those 8 bytes, u32 little-endian |
//! | `length` | the data: one serialized `Event` |
//! | 4 | masked CRC-32C of the data, u32 little-endian |
//!
//! The masked CRC is `((crc >> 15) | (crc << 17)) + 0xa282ead8` (wrapping), with `crc` the
//! CRC-32C (Castagnoli). The messages and field numbers, as in TensorBoard's `event.proto` and
//! `summary.proto` (other fields are not written, and skipped when read):
//!
//! ```text
//! message Event      { double wall_time = 1; int64 step = 2; string file_version = 3;
//!                      Summary summary = 5; SessionLog session_log = 7; }
//! message Summary    { repeated Value value = 1; }
//! message Value      { string tag = 1; float simple_value = 2; }   // Summary.Value
//! message SessionLog { SessionStatus status = 1; }                 // START = 1
//! ```
//!
//! The first record is an `Event` with `file_version: "brain.Event:2"` and the wall time; each
//! [`EventWriter::scalars`] call writes one `Event` with its step and one `Summary` of all values.
//!
//! `record.rs` frames and checks TFRecords, `event.rs` encodes and decodes the `Event`
//! messages, this file writes them to a file.

mod event;
mod record;
#[cfg(test)]
mod tests;

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

#[allow(unused_imports)] // the reader: tests and other users; `hra train` only writes
pub use self::event::{DecodeError, DecodedEvent, FILE_VERSION, decode_event};
use self::event::{encode_file_version_event, encode_scalars_event, encode_session_start_event};
use self::record::frame_record;
#[allow(unused_imports)] // the reader: tests and other users; `hra train` only writes
pub use self::record::{RecordError, masked_crc32c, read_records};

/// Seconds since the Unix epoch (0 for a clock set before it).
fn unix_time_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |since| since.as_secs_f64())
}

/// This machine's name for event-file names: `/etc/hostname`, else `$HOSTNAME`, else
/// `localhost`, with characters other than `[A-Za-z0-9._-]` replaced by `_`.
fn hostname() -> String {
    let non_empty = |name: String| Some(name.trim().to_owned()).filter(|name| !name.is_empty());
    let name = fs::read_to_string("/etc/hostname")
        .ok()
        .and_then(non_empty)
        .or_else(|| std::env::var("HOSTNAME").ok().and_then(non_empty))
        .unwrap_or_else(|| "localhost".to_owned());
    let safe = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    name.chars()
        .map(|c| if safe(c) { c } else { '_' })
        .collect()
}

/// `error` with `path` in front of its message.
fn with_path(path: &Path, error: io::Error) -> io::Error {
    io::Error::new(error.kind(), format!("{}: {error}", path.display()))
}

/// Appends scalar summaries to a new TensorBoard event file.
///
/// Writes are buffered: call [`flush`](Self::flush) for TensorBoard to see them (dropping the
/// writer flushes too, but ignores errors). IO errors carry the file's path.
#[derive(Debug)]
pub struct EventWriter {
    path: PathBuf,
    file: BufWriter<File>,
    /// A reused record buffer.
    record: Vec<u8>,
}

impl EventWriter {
    /// Creates `dir` (and its parents) if needed and a new file
    /// `events.out.tfevents.{unix_secs}.{hostname}` in it (with `.1`, `.2`, … appended if that
    /// name is taken, so no file is overwritten), and writes the file-version event.
    ///
    /// # Errors
    /// The directory or the file cannot be created or written.
    pub fn create(dir: &Path) -> io::Result<Self> {
        fs::create_dir_all(dir).map_err(|e| with_path(dir, e))?;
        let wall_time = unix_time_now();
        let base = format!("events.out.tfevents.{}.{}", wall_time as u64, hostname());
        let mut attempt = 0u32;
        let (path, file) = loop {
            let name = if attempt == 0 {
                base.clone()
            } else {
                format!("{base}.{attempt}")
            };
            let path = dir.join(name);
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(file) => break (path, file),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && attempt < 1000 => {
                    attempt += 1;
                }
                Err(e) => return Err(with_path(&path, e)),
            }
        };
        let mut writer = Self {
            path,
            file: BufWriter::new(file),
            record: Vec::new(),
        };
        writer.write_event(&encode_file_version_event(wall_time))?;
        Ok(writer)
    }

    /// The event file's path.
    #[allow(dead_code)] // for callers that name the file; `hra train` does not
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one event at `step`, now, holding all `values` as `(tag, value)` scalars.
    /// Values are stored as `f32` (TensorBoard's `simple_value`); NaN and infinities are
    /// written as they are.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn scalars(&mut self, step: i64, values: &[(&str, f64)]) -> io::Result<()> {
        self.write_event(&encode_scalars_event(unix_time_now(), step, values))
    }

    /// Writes a `SessionLog.START` event at `step`: TensorBoard's Python loader
    /// (`EventAccumulator`, `tensorboard --load_fast=false`) then drops the events it read before
    /// with a step `>= step`, also those of earlier files in the directory. Write it when a
    /// resumed run goes back to `step`, before that step's scalars. (Whether the Rust data
    /// server of `--load_fast=true` honours it is not checked here.)
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn restart(&mut self, step: i64) -> io::Result<()> {
        self.write_event(&encode_session_start_event(unix_time_now(), step))
    }

    /// Hands the buffered events to the operating system.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn flush(&mut self) -> io::Result<()> {
        self.file.flush().map_err(|e| with_path(&self.path, e))
    }

    fn write_event(&mut self, event: &[u8]) -> io::Result<()> {
        self.record.clear();
        frame_record(&mut self.record, event);
        self.file
            .write_all(&self.record)
            .map_err(|e| with_path(&self.path, e))
    }
}
