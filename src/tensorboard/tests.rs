//! The writer against the reader, and the reader against damaged files.

use super::record::{FOOTER_LEN, HEADER_LEN};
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
