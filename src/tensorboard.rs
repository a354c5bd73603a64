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

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The `file_version` of the first event of every file.
pub const FILE_VERSION: &str = "brain.Event:2";

/// Length and length-CRC bytes in front of a record's data.
const HEADER_LEN: usize = 12;
/// Data-CRC bytes behind a record's data.
const FOOTER_LEN: usize = 4;

/// The CRC-32C of `bytes`, masked as TFRecord stores it.
pub fn masked_crc32c(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// Appends `data` to `out` as one TFRecord.
fn frame_record(out: &mut Vec<u8>, data: &[u8]) {
    let length = (data.len() as u64).to_le_bytes();
    out.extend_from_slice(&length);
    out.extend_from_slice(&masked_crc32c(&length).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc32c(data).to_le_bytes());
}

/// A truncated or corrupt TFRecord; `offset` is where the record starts in the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordError {
    /// The file ends inside the record.
    #[error("truncated record at byte {offset}: {needed} bytes needed, {available} left")]
    Truncated {
        offset: usize,
        needed: u64,
        available: usize,
    },
    /// The length bytes do not match their CRC.
    #[error("corrupt record at byte {offset}: the length does not match its CRC")]
    LengthCrc { offset: usize },
    /// The data bytes do not match their CRC.
    #[error("corrupt record at byte {offset}: the data do not match their CRC")]
    DataCrc { offset: usize },
}

/// Splits a whole event file into the data of its records, checking the framing and both CRCs.
///
/// # Errors
/// A [`RecordError`] naming the first record that is truncated or fails a CRC check.
#[allow(dead_code)] // the reader: tests and other users; `hra train` only writes
pub fn read_records(bytes: &[u8]) -> Result<Vec<Vec<u8>>, RecordError> {
    let mut records = Vec::new();
    let mut offset = 0;
    while offset < bytes.len() {
        let rest = &bytes[offset..];
        let truncated = |needed| RecordError::Truncated {
            offset,
            needed,
            available: rest.len(),
        };
        let (length, rest) = split_array::<8>(rest).ok_or(truncated(HEADER_LEN as u64))?;
        let (length_crc, rest) = split_array::<4>(rest).ok_or(truncated(HEADER_LEN as u64))?;
        if masked_crc32c(&length) != u32::from_le_bytes(length_crc) {
            return Err(RecordError::LengthCrc { offset });
        }
        let length = u64::from_le_bytes(length);
        let needed = length.saturating_add((HEADER_LEN + FOOTER_LEN) as u64);
        let data_len = usize::try_from(length)
            .ok()
            .filter(|&n| n <= rest.len())
            .ok_or(truncated(needed))?;
        let (data, rest) = rest.split_at(data_len);
        let (data_crc, _) = split_array::<4>(rest).ok_or(truncated(needed))?;
        if masked_crc32c(data) != u32::from_le_bytes(data_crc) {
            return Err(RecordError::DataCrc { offset });
        }
        records.push(data.to_vec());
        offset += HEADER_LEN + data_len + FOOTER_LEN;
    }
    Ok(records)
}

/// The first `N` bytes of `bytes` and the rest, or `None` if there are fewer.
fn split_array<const N: usize>(bytes: &[u8]) -> Option<([u8; N], &[u8])> {
    let (head, rest) = bytes.split_first_chunk::<N>()?;
    Some((*head, rest))
}

/// Protobuf wire types.
const VARINT: u8 = 0;
const FIXED64: u8 = 1;
const LENGTH_DELIMITED: u8 = 2;
const FIXED32: u8 = 5;

fn put_varint(out: &mut Vec<u8>, mut value: u64) {
    while value >= 0x80 {
        out.push((value as u8) | 0x80);
        value >>= 7;
    }
    out.push(value as u8);
}

fn put_key(out: &mut Vec<u8>, field: u32, wire_type: u8) {
    put_varint(out, (u64::from(field) << 3) | u64::from(wire_type));
}

fn put_bytes(out: &mut Vec<u8>, field: u32, bytes: &[u8]) {
    put_key(out, field, LENGTH_DELIMITED);
    put_varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// `Event { wall_time, step }`, the start of every event but the file-version one.
fn event_head(wall_time: f64, step: i64) -> Vec<u8> {
    let mut event = Vec::new();
    put_key(&mut event, 1, FIXED64);
    event.extend_from_slice(&wall_time.to_le_bytes());
    put_key(&mut event, 2, VARINT);
    put_varint(&mut event, step as u64); // int64: two's complement, 10 bytes when negative
    event
}

/// `Event { wall_time, file_version: "brain.Event:2" }`.
fn encode_file_version_event(wall_time: f64) -> Vec<u8> {
    let mut event = Vec::new();
    put_key(&mut event, 1, FIXED64);
    event.extend_from_slice(&wall_time.to_le_bytes());
    put_bytes(&mut event, 3, FILE_VERSION.as_bytes());
    event
}

/// `Event { wall_time, step, summary: Summary { value: [Value { tag, simple_value }, …] } }`.
fn encode_scalars_event(wall_time: f64, step: i64, values: &[(&str, f64)]) -> Vec<u8> {
    let mut summary = Vec::new();
    for &(tag, value) in values {
        let mut summary_value = Vec::new();
        put_bytes(&mut summary_value, 1, tag.as_bytes());
        put_key(&mut summary_value, 2, FIXED32);
        summary_value.extend_from_slice(&(value as f32).to_le_bytes());
        put_bytes(&mut summary, 1, &summary_value);
    }
    let mut event = event_head(wall_time, step);
    put_bytes(&mut event, 5, &summary);
    event
}

/// `Event { wall_time, step, session_log: SessionLog { status: START } }`.
fn encode_session_start_event(wall_time: f64, step: i64) -> Vec<u8> {
    let mut session_log = Vec::new();
    put_key(&mut session_log, 1, VARINT);
    put_varint(&mut session_log, 1);
    let mut event = event_head(wall_time, step);
    put_bytes(&mut event, 7, &session_log);
    event
}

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

/// An `Event` as [`decode_event`] reads it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DecodedEvent {
    /// Seconds since the Unix epoch.
    pub wall_time: f64,
    /// The step (0 when absent).
    pub step: i64,
    /// The file version, for the first event of a file.
    pub file_version: Option<String>,
    /// The summary's `(tag, simple_value)` pairs, in order; values of other kinds (tensors,
    /// histograms, images) are skipped.
    pub scalars: Vec<(String, f32)>,
    /// Whether this is a `SessionLog.START` event ([`EventWriter::restart`]).
    pub session_start: bool,
}

/// A serialized `Event` that is not valid protobuf.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("malformed Event at byte {offset}: {reason}")]
pub struct DecodeError {
    /// Where the bad field starts in the event's bytes.
    pub offset: usize,
    /// What is wrong with it.
    pub reason: &'static str,
}

/// A protobuf field's payload.
enum FieldValue<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Fixed32([u8; 4]),
    /// Length-delimited bytes and where they start in the outermost message.
    Bytes(&'a [u8], usize),
}

/// The `(field number, payload)` pairs of one message; `base` is its offset in the outermost.
fn parse_fields(bytes: &[u8], base: usize) -> Result<Vec<(u64, FieldValue<'_>)>, DecodeError> {
    fn varint(bytes: &[u8], at: &mut usize) -> Option<u64> {
        let mut value = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = *bytes.get(*at)?;
            *at += 1;
            value |= u64::from(byte & 0x7f) << shift;
            if byte < 0x80 {
                return Some(value);
            }
        }
        None
    }
    fn take<'a>(bytes: &'a [u8], at: &mut usize, len: u64) -> Option<&'a [u8]> {
        let len = usize::try_from(len).ok()?;
        let taken = bytes.get(*at..at.checked_add(len)?)?;
        *at += len;
        Some(taken)
    }
    let mut fields = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let start = at;
        let malformed = |reason| DecodeError {
            offset: base + start,
            reason,
        };
        let key = varint(bytes, &mut at).ok_or(malformed("bad field key"))?;
        let value = match (key & 7) as u8 {
            VARINT => varint(bytes, &mut at).map(FieldValue::Varint),
            FIXED64 => take(bytes, &mut at, 8)
                .and_then(|b| b.try_into().ok())
                .map(FieldValue::Fixed64),
            FIXED32 => take(bytes, &mut at, 4)
                .and_then(|b| b.try_into().ok())
                .map(FieldValue::Fixed32),
            LENGTH_DELIMITED => varint(bytes, &mut at).and_then(|len| {
                let offset = base + at;
                take(bytes, &mut at, len).map(|b| FieldValue::Bytes(b, offset))
            }),
            _ => return Err(malformed("unsupported wire type")),
        };
        fields.push((key >> 3, value.ok_or(malformed("field runs past the end"))?));
    }
    Ok(fields)
}

/// Decodes an `Event` as [`EventWriter`] writes it; other fields are skipped.
///
/// # Errors
/// A [`DecodeError`] for bytes that are not protobuf, or a string that is not UTF-8.
#[allow(dead_code)] // the reader: tests and other users; `hra train` only writes
pub fn decode_event(bytes: &[u8]) -> Result<DecodedEvent, DecodeError> {
    let utf8 = |bytes: &[u8], offset| {
        let reason = "string is not UTF-8";
        String::from_utf8(bytes.to_vec()).map_err(|_| DecodeError { offset, reason })
    };
    let mut event = DecodedEvent::default();
    for field in parse_fields(bytes, 0)? {
        match field {
            (1, FieldValue::Fixed64(b)) => event.wall_time = f64::from_le_bytes(b),
            (2, FieldValue::Varint(v)) => event.step = v as i64,
            (3, FieldValue::Bytes(b, at)) => event.file_version = Some(utf8(b, at)?),
            (5, FieldValue::Bytes(summary, at)) => {
                for summary_field in parse_fields(summary, at)? {
                    let (1, FieldValue::Bytes(value, at)) = summary_field else {
                        continue;
                    };
                    let (mut tag, mut simple_value, mut other_kind) = (String::new(), 0.0, false);
                    for value_field in parse_fields(value, at)? {
                        match value_field {
                            (1, FieldValue::Bytes(b, at)) => tag = utf8(b, at)?,
                            (2, FieldValue::Fixed32(b)) => simple_value = f32::from_le_bytes(b),
                            (3..=6 | 8, _) => other_kind = true, // histogram, image, tensor…
                            _ => {}
                        }
                    }
                    if !other_kind {
                        event.scalars.push((tag, simple_value)); // proto3 omits 0.0
                    }
                }
            }
            (7, FieldValue::Bytes(session_log, at)) => {
                for log_field in parse_fields(session_log, at)? {
                    if let (1, FieldValue::Varint(status)) = log_field {
                        event.session_start = status == 1;
                    }
                }
            }
            _ => {}
        }
    }
    Ok(event)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system's temp dir.
    fn temp_dir(name: &str) -> PathBuf {
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        std::env::temp_dir().join(format!(
            "hra-tensorboard-{name}-{}-{nanos}",
            std::process::id()
        ))
    }

    /// Writes `steps` (step, values) through an [`EventWriter`]; returns the file's bytes.
    fn write_file(dir: &Path, steps: &[(i64, Vec<(&str, f64)>)]) -> (PathBuf, Vec<u8>) {
        let mut writer = EventWriter::create(dir).unwrap();
        for (step, values) in steps {
            writer.scalars(*step, values).unwrap();
        }
        writer.flush().unwrap();
        let path = writer.path().to_owned();
        let bytes = fs::read(&path).unwrap();
        (path, bytes)
    }

    fn sample_steps() -> Vec<(i64, Vec<(&'static str, f64)>)> {
        vec![
            (0, vec![("loss/policy", 0.25), ("loss/value", 1.5)]),
            (
                128,
                vec![
                    ("loss/policy", -0.125),
                    ("loss/value", f64::NAN),
                    ("sps", 4096.0),
                ],
            ),
            (-1, vec![]),
            (1 << 40, vec![("return", f64::INFINITY)]),
        ]
    }

    #[test]
    fn masked_crc_of_the_check_vector() {
        assert_eq!(crc32c::crc32c(b"123456789"), 0xE306_9283);
        // rotr(0xE3069283, 15) = 0x2507C60D; + 0xA282EAD8 (wrapping) = 0xC78AB0E5.
        assert_eq!(masked_crc32c(b"123456789"), 0xC78A_B0E5);
    }

    #[test]
    fn golden_bytes_of_a_small_event() {
        let event = encode_scalars_event(1.0, 3, &[("a", 1.5)]);
        #[rustfmt::skip]
        let expected = [
            0x09, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f, // wall_time = 1.0 (field 1, fixed64)
            0x10, 0x03,                         // step = 3 (field 2, varint)
            0x2a, 0x0a,                         // summary (field 5), 10 bytes
            0x0a, 0x08,                         //   value (field 1), 8 bytes
            0x0a, 0x01, b'a',                   //     tag = "a" (field 1)
            0x15, 0, 0, 0xc0, 0x3f,             //     simple_value = 1.5 (field 2, fixed32)
        ];
        assert_eq!(event, expected);
        let mut record = Vec::new();
        frame_record(&mut record, &event);
        assert_eq!(record.len(), HEADER_LEN + expected.len() + FOOTER_LEN);
        assert_eq!(record[..8], (expected.len() as u64).to_le_bytes());
        assert_eq!(read_records(&record), Ok(vec![expected.to_vec()]));
    }

    #[test]
    fn scalar_events_round_trip_after_the_file_version_event() {
        let dir = temp_dir("round-trip");
        let steps = sample_steps();
        let (path, bytes) = write_file(&dir, &steps);
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(name.starts_with("events.out.tfevents."), "{name}");
        let events: Vec<DecodedEvent> = read_records(&bytes)
            .unwrap()
            .iter()
            .map(|r| decode_event(r).unwrap())
            .collect();
        assert_eq!(events.len(), 1 + steps.len());
        let first = &events[0];
        assert_eq!(first.file_version.as_deref(), Some(FILE_VERSION));
        assert!(first.scalars.is_empty() && first.step == 0);
        assert!(first.wall_time > 1.5e9, "{}", first.wall_time);
        assert!(
            name.contains(&format!(".{}.", first.wall_time as u64)),
            "{name}"
        );
        for (event, (step, values)) in events[1..].iter().zip(&steps) {
            assert_eq!((event.step, event.file_version.as_deref()), (*step, None));
            assert!(event.wall_time >= first.wall_time);
            let expected: Vec<(String, u32)> = values
                .iter()
                .map(|&(t, v)| (t.to_owned(), (v as f32).to_bits()))
                .collect();
            let decoded: Vec<(String, u32)> = event
                .scalars
                .iter()
                .map(|(t, v)| (t.clone(), v.to_bits()))
                .collect();
            assert_eq!(decoded, expected); // bits: NaN compares equal to itself
        }
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_second_writer_in_the_same_second_gets_a_new_file() {
        let dir = temp_dir("two-writers");
        let first = EventWriter::create(&dir).unwrap();
        let second = EventWriter::create(&dir).unwrap();
        assert_ne!(first.path(), second.path());
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn restart_events_decode_as_session_start() {
        let event = decode_event(&encode_session_start_event(2.0, 7)).unwrap();
        assert_eq!(
            (event.step, event.session_start, event.scalars.len()),
            (7, true, 0)
        );
    }

    #[test]
    fn corrupt_and_truncated_files_are_errors() {
        let dir = temp_dir("corrupt");
        let (_, bytes) = write_file(&dir, &sample_steps());
        let _ = fs::remove_dir_all(&dir);
        let records = read_records(&bytes).unwrap();
        let second = HEADER_LEN + records[0].len() + FOOTER_LEN; // where record 1 starts

        let mut flipped_data = bytes.clone();
        flipped_data[second + HEADER_LEN + 3] ^= 0x01;
        let error = read_records(&flipped_data).unwrap_err();
        assert_eq!(error, RecordError::DataCrc { offset: second });
        assert!(
            error.to_string().contains(&format!("byte {second}")),
            "{error}"
        );

        let mut flipped_length = bytes.clone();
        flipped_length[second] ^= 0x01;
        assert_eq!(
            read_records(&flipped_length),
            Err(RecordError::LengthCrc { offset: second })
        );

        let mut flipped_crc = bytes.clone();
        *flipped_crc.last_mut().unwrap() ^= 0x80;
        assert!(matches!(
            read_records(&flipped_crc),
            Err(RecordError::DataCrc { .. })
        ));

        let last = bytes.len() - (HEADER_LEN + records[records.len() - 1].len() + FOOTER_LEN);
        // Inside the length, inside the data, inside the data's CRC.
        for (cut, record) in [
            (second + 5, second),
            (second + 14, second),
            (bytes.len() - 1, last),
        ] {
            let error = read_records(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(error, RecordError::Truncated { offset, .. } if offset == record),
                "cut at {cut}: {error}"
            );
        }
        assert_eq!(read_records(&bytes[..second]).unwrap().len(), 1);
        assert_eq!(read_records(&[]), Ok(vec![]));
        assert!(decode_event(&[0x2a, 0x05, 0x0a]).is_err()); // a field past the end
    }

    /// TensorBoard's own loader reads the file back. Needs a Python with `tensorboard`:
    /// `HRA_TEST_PYTHON` (the test fails if that one lacks it), else `python3` (skips if absent).
    #[test]
    fn tensorboard_python_reads_the_file() {
        use std::process::Command;
        let configured = std::env::var("HRA_TEST_PYTHON").ok();
        let python = configured.clone().unwrap_or_else(|| "python3".to_owned());
        let has_tensorboard = Command::new(&python)
            .args(["-c", "import tensorboard"])
            .output()
            .is_ok_and(|out| out.status.success());
        if !has_tensorboard {
            assert!(
                configured.is_none(),
                "HRA_TEST_PYTHON={python} cannot import tensorboard"
            );
            println!(
                "skipping: Python's tensorboard package is not installed \
                 (set HRA_TEST_PYTHON to a python that has it)"
            );
            return;
        }
        // A run that wrote steps 0 to 128, then resumed from a checkpoint of step 127 into a
        // second file of the same directory.
        let dir = temp_dir("python");
        let mut first_run = EventWriter::create(&dir).unwrap();
        first_run
            .scalars(0, &[("loss/policy", 0.25), ("loss/value", 1.5)])
            .unwrap();
        first_run
            .scalars(64, &[("loss/value", f64::NAN), ("return", f64::INFINITY)])
            .unwrap();
        first_run.scalars(128, &[("sps", 4096.0)]).unwrap();
        first_run.flush().unwrap();
        drop(first_run);
        let mut resumed = EventWriter::create(&dir).unwrap();
        resumed.restart(128).unwrap(); // drops the events of steps >= 128 read so far
        resumed.scalars(128, &[("sps", 2048.0)]).unwrap();
        resumed.flush().unwrap();
        let script = r#"
import os, sys
from tensorboard.backend.event_processing import event_accumulator, event_file_loader
for name in sorted(os.listdir(sys.argv[1])):
    loader = event_file_loader.LegacyEventFileLoader(os.path.join(sys.argv[1], name))
    print("file_version", next(iter(loader.Load())).file_version, sep="\t")
accumulator = event_accumulator.EventAccumulator(sys.argv[1])
accumulator.Reload()
for tag in sorted(accumulator.Tags()["scalars"]):
    for scalar in accumulator.Scalars(tag):
        print(tag, scalar.step, repr(scalar.value), sep="\t")
"#;
        let output = Command::new(&python)
            .arg("-c")
            .arg(script)
            .arg(&dir)
            .output();
        let output = output.unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{stdout}\n{stderr}");
        let read: Vec<Vec<&str>> = stdout.lines().map(|l| l.split('\t').collect()).collect();
        assert_eq!(read[..2], [["file_version", FILE_VERSION]; 2], "{stdout}");
        // Bits of the f32 value, one NaN for all (Python prints every NaN as `nan`).
        let bits = |v: f64| {
            if v.is_nan() {
                f32::NAN.to_bits()
            } else {
                (v as f32).to_bits()
            }
        };
        let scalars: Vec<(&str, i64, u32)> = read[2..]
            .iter()
            .map(|cells| {
                (
                    cells[0],
                    cells[1].parse().unwrap(),
                    bits(cells[2].parse().unwrap()),
                )
            })
            .collect();
        let expected = [
            ("loss/policy", 0, bits(0.25)),
            ("loss/value", 0, bits(1.5)),
            ("loss/value", 64, bits(f64::NAN)),
            ("return", 64, bits(f64::INFINITY)),
            ("sps", 128, bits(2048.0)),
        ];
        assert_eq!(scalars, expected, "{stdout}\n{stderr}");
        let _ = fs::remove_dir_all(&dir);
    }
}
