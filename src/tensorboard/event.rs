//! The protobuf encoding of the `Event` messages hra writes, and a decoder of what it wrote
//! (field numbers in the module above), by hand: no `protoc`, no generated code.

/// The `file_version` of the first event of every file.
pub const FILE_VERSION: &str = "brain.Event:2";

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
pub(super) fn encode_file_version_event(wall_time: f64) -> Vec<u8> {
    let mut event = Vec::new();
    put_key(&mut event, 1, FIXED64);
    event.extend_from_slice(&wall_time.to_le_bytes());
    put_bytes(&mut event, 3, FILE_VERSION.as_bytes());
    event
}

/// `Event { wall_time, step, summary: Summary { value: [Value { tag, simple_value }, …] } }`.
pub(super) fn encode_scalars_event(wall_time: f64, step: i64, values: &[(&str, f64)]) -> Vec<u8> {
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
pub(super) fn encode_session_start_event(wall_time: f64, step: i64) -> Vec<u8> {
    let mut session_log = Vec::new();
    put_key(&mut session_log, 1, VARINT);
    put_varint(&mut session_log, 1);
    let mut event = event_head(wall_time, step);
    put_bytes(&mut event, 7, &session_log);
    event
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
    /// Whether this is a `SessionLog.START` event ([`EventWriter::restart`](super::EventWriter::restart)).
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

/// Decodes an `Event` as [`EventWriter`](super::EventWriter) writes it; other fields are skipped.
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
