//! Checkpoint files: one file per checkpoint, `RUN_DIR/checkpoints/update-NNNNNN.ckpt`
//! (docs/runs.md).
//!
//! Layout (integers little-endian): the magic `HRACKPT1`; a `u64` length and that many bytes of
//! JSON ([`hra_ppo::TrainerState`]); a `u64` length and the network's burnpack bytes; a `u64`
//! length and the optimizer's burnpack bytes; a `u32` CRC-32 of everything before it.
//!
//! Writing is crash-safe: a temporary file in the same directory is written and synced, renamed
//! over the final name, and the directory is synced, so at any instant the previous checkpoints
//! are intact and a new one is either complete or absent. Reading checks the magic, every length
//! and the CRC, so a truncated or corrupt file is an error naming the file, never garbage.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hra_ppo::{Checkpoint, TrainerState};

use crate::InputError;

const MAGIC: &[u8; 8] = b"HRACKPT1";

/// The checkpoint directory of a run directory.
pub fn dir_of(run_dir: &Path) -> PathBuf {
    run_dir.join("checkpoints")
}

/// The file name of the checkpoint taken after `update` updates.
pub fn file_name(update: usize) -> String {
    format!("update-{update:06}.ckpt")
}

/// Checkpoint files of a run directory, newest first (by update number in the name).
pub fn list(run_dir: &Path) -> Result<Vec<(usize, PathBuf)>> {
    let dir = dir_of(run_dir);
    let Ok(entries) = fs::read_dir(&dir) else {
        return Ok(Vec::new());
    };
    let mut found = Vec::new();
    for entry in entries {
        let path = entry
            .with_context(|| format!("listing {}", dir.display()))?
            .path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if let Some(update) = name
            .strip_prefix("update-")
            .and_then(|n| n.strip_suffix(".ckpt"))
            .and_then(|n| n.parse::<usize>().ok())
        {
            found.push((update, path));
        }
    }
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    Ok(found)
}

/// Writes `checkpoint` crash-safely into the run's checkpoint directory; returns its path.
pub fn write(run_dir: &Path, checkpoint: &Checkpoint) -> Result<PathBuf> {
    let dir = dir_of(run_dir);
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let json = serde_json::to_vec(&checkpoint.state).context("serialising the trainer state")?;
    let mut bytes = Vec::with_capacity(
        8 + 24 + 4 + json.len() + checkpoint.model.len() + checkpoint.optim.len(),
    );
    bytes.extend_from_slice(MAGIC);
    for part in [&json[..], &checkpoint.model, &checkpoint.optim] {
        bytes.extend_from_slice(&(part.len() as u64).to_le_bytes());
        bytes.extend_from_slice(part);
    }
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());

    let path = dir.join(file_name(checkpoint.state.update));
    let tmp = dir.join(format!(".{}.tmp", file_name(checkpoint.state.update)));
    let mut file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    file.write_all(&bytes)
        .and_then(|()| file.sync_all())
        .with_context(|| format!("writing {}", tmp.display()))?;
    drop(file);
    fs::rename(&tmp, &path).with_context(|| format!("renaming {}", tmp.display()))?;
    File::open(&dir)
        .and_then(|d| d.sync_all())
        .with_context(|| format!("syncing {}", dir.display()))?;
    Ok(path)
}

/// Reads and checks a checkpoint file.
///
/// # Errors
/// An [`InputError`] naming the file: unreadable, not a checkpoint, truncated, corrupt (CRC), or
/// a state that does not parse.
pub fn read(path: &Path) -> Result<Checkpoint> {
    let shown = path.display();
    let bytes = fs::read(path)
        .map_err(|e| InputError::new(format!("checkpoint {shown}: cannot read it: {e}")))?;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(InputError::new(format!(
            "checkpoint {shown}: not an hra checkpoint (no HRACKPT1 header)"
        )));
    }
    let truncated = || {
        InputError::new(format!(
            "checkpoint {shown}: truncated ({} bytes); use an earlier checkpoint",
            bytes.len()
        ))
    };
    let mut at = MAGIC.len();
    let mut parts = Vec::with_capacity(3);
    for _ in 0..3 {
        let len_bytes: [u8; 8] = bytes
            .get(at..at + 8)
            .and_then(|b| b.try_into().ok())
            .ok_or_else(truncated)?;
        let len = usize::try_from(u64::from_le_bytes(len_bytes)).map_err(|_| truncated())?;
        at += 8;
        let end = at.checked_add(len).ok_or_else(truncated)?;
        parts.push(bytes.get(at..end).ok_or_else(truncated)?);
        at = end;
    }
    let crc_bytes: [u8; 4] = bytes
        .get(at..at + 4)
        .and_then(|b| b.try_into().ok())
        .ok_or_else(truncated)?;
    if at + 4 != bytes.len() {
        return Err(InputError::new(format!(
            "checkpoint {shown}: {} bytes after the end; the file is corrupt",
            bytes.len() - at - 4
        )));
    }
    if crc32fast::hash(&bytes[..at]) != u32::from_le_bytes(crc_bytes) {
        return Err(InputError::new(format!(
            "checkpoint {shown}: CRC mismatch, the file is corrupt; use an earlier checkpoint"
        )));
    }
    let state: TrainerState = serde_json::from_slice(parts[0])
        .map_err(|e| InputError::new(format!("checkpoint {shown}: bad trainer state: {e}")))?;
    Ok(Checkpoint {
        state,
        model: parts[1].to_vec(),
        optim: parts[2].to_vec(),
    })
}

/// The newest checkpoint of `run_dir` that reads back, with its path (a damaged one is reported
/// on stderr and skipped); `None` if there is none.
pub fn latest_good(run_dir: &Path) -> Result<Option<(Checkpoint, PathBuf)>> {
    for (_, path) in list(run_dir)? {
        match read(&path) {
            Ok(c) => return Ok(Some((c, path))),
            Err(e) => eprintln!("skipping {}: {e:#}", path.display()),
        }
    }
    Ok(None)
}

/// Deletes all but the newest `keep` checkpoints (`keep = 0` keeps all).
pub fn prune(run_dir: &Path, keep: usize) -> Result<()> {
    if keep == 0 {
        return Ok(());
    }
    for (_, path) in list(run_dir)?.into_iter().skip(keep) {
        fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            state: TrainerState {
                update: 7,
                global_step: 700,
                episodes: 3,
                rng_word_pos: 12,
                scaler: None,
                recent: Vec::new(),
                achievement_tally: None,
                envs: hra_envs::VecEnvState { envs: Vec::new() },
            },
            model: vec![1, 2, 3, 4],
            optim: vec![9; 10],
        }
    }

    #[test]
    fn round_trip_and_every_damage_is_a_named_error() {
        let run = std::env::temp_dir().join(format!("hra-ckpt-{}", std::process::id()));
        let path = write(&run, &sample()).expect("written");
        assert_eq!(read(&path).expect("reads back"), sample());
        assert_eq!(list(&run).expect("list")[0].0, 7);
        let good = fs::read(&path).expect("bytes");
        let damaged = run.join("damaged.ckpt");
        for (bytes, needle) in [
            (good[..good.len() - 3].to_vec(), "truncated"),
            (good[..20].to_vec(), "truncated"),
            (b"garbage".to_vec(), "not an hra checkpoint"),
            (
                {
                    let mut b = good.clone();
                    b[30] ^= 1;
                    b
                },
                "CRC mismatch",
            ),
        ] {
            fs::write(&damaged, bytes).expect("write");
            let e = read(&damaged).expect_err("damaged").to_string();
            assert!(e.contains(needle) && e.contains("damaged.ckpt"), "{e}");
        }
        let _ = fs::remove_dir_all(&run);
    }
}
