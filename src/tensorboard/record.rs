//! TFRecord framing: a record is its length (u64 LE), the length's masked CRC-32C, the data and
//! the data's masked CRC-32C (the format table in the module above).

/// Length and length-CRC bytes in front of a record's data.
pub(super) const HEADER_LEN: usize = 12;
/// Data-CRC bytes behind a record's data.
pub(super) const FOOTER_LEN: usize = 4;

/// The CRC-32C of `bytes`, masked as TFRecord stores it.
pub fn masked_crc32c(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// Appends `data` to `out` as one TFRecord.
pub(super) fn frame_record(out: &mut Vec<u8>, data: &[u8]) {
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
