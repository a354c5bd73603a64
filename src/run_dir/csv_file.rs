//! The run directory's CSV files (`metrics.csv`, `eval.csv`): written one row type at a time
//! ([`CsvFile`]), read by column name ([`Table`]), and trimmed back to a checkpoint on resume
//! ([`keep_rows`]). A line without its newline is a row a killed run was writing: every reader
//! here leaves it out.

use std::fs::{self, File};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::write_atomic;
use crate::InputError;
use crate::flat_record::{self, FlatRecord};

/// A CSV file written one `#[derive(Serialize)]` row at a time ([`flat_record`]), flushed
/// after every row; appended to if it exists (a resumed run), with the header written once.
pub struct CsvFile {
    writer: csv::Writer<File>,
    columns: Option<Vec<String>>,
    name: String,
}

impl CsvFile {
    /// Opens `path` for appending, creating it if needed; an existing header fixes the columns.
    pub fn open(path: &Path) -> Result<Self> {
        let existing = fs::read_to_string(path).ok();
        let columns = existing
            .as_deref()
            .and_then(|t| t.lines().next())
            .map(|h| h.split(',').map(String::from).collect::<Vec<_>>());
        let file = fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self {
            writer: csv::Writer::from_writer(file),
            columns,
            name: path.display().to_string(),
        })
    }

    /// Writes `row` and returns its flattened cells (for TensorBoard).
    pub fn write<T: serde::Serialize>(&mut self, row: &T) -> Result<FlatRecord> {
        let row = flat_record::flatten(row).with_context(|| self.name.clone())?;
        match &self.columns {
            None => {
                self.writer.write_record(&row.names)?;
                self.columns = Some(row.names.clone());
            }
            Some(columns) => anyhow::ensure!(
                *columns == row.names,
                "{}: the columns differ from the file's header",
                self.name
            ),
        }
        self.writer.write_record(&row.cells)?;
        self.writer
            .flush()
            .with_context(|| format!("flushing {}", self.name))?;
        Ok(row)
    }
}

/// Rewrites the CSV at `path` (if it exists) keeping the header and the complete rows whose
/// first column, the update, satisfies `keep`.
pub fn keep_rows(path: &Path, keep: impl Fn(usize) -> bool) -> Result<()> {
    let Ok(text) = fs::read_to_string(path) else {
        return Ok(());
    };
    let mut out = String::with_capacity(text.len());
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let complete = line.ends_with('\n');
        let update = line.split(',').next().and_then(|u| u.parse::<usize>().ok());
        if complete && (i == 0 || update.is_some_and(&keep)) {
            out.push_str(line);
        }
    }
    write_atomic(path, out.as_bytes())
}

/// A CSV file's header and complete rows, for reading columns by name.
pub struct Table {
    /// The file.
    pub path: PathBuf,
    /// Column names (empty for an empty file).
    pub header: Vec<String>,
    /// The complete data rows.
    pub rows: Vec<Row>,
}

/// One data row and its line number in the file (for messages).
pub struct Row {
    /// 1-based line number in the file.
    pub line: u64,
    /// The row's cells.
    pub cells: Vec<String>,
}

impl Table {
    /// Reads `path`; `unreadable` words the error when the file cannot be read.
    pub fn read(
        path: &Path,
        unreadable: impl FnOnce(std::io::Error) -> anyhow::Error,
    ) -> Result<Self> {
        let text = fs::read_to_string(path).map_err(unreadable)?;
        Self::parse(path, text)
    }

    /// Parses `text`, the contents of `path`. An incomplete last line (a run killed while
    /// writing it) is left out, as `hra train --resume` does; an empty file (a run before its
    /// first row) has no header and no rows.
    pub fn parse(path: &Path, mut text: String) -> Result<Self> {
        text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(text.as_bytes());
        let mut records = reader.records();
        let header = match records.next() {
            None => Vec::new(),
            Some(record) => record
                .map_err(|e| csv_error(path, e))?
                .iter()
                .map(String::from)
                .collect(),
        };
        let mut rows = Vec::new();
        for record in records {
            let record = record.map_err(|e| csv_error(path, e))?;
            rows.push(Row {
                line: record.position().map_or(0, |p| p.line()),
                cells: record.iter().map(String::from).collect(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Whether the file holds no header (nothing written yet).
    pub fn is_empty(&self) -> bool {
        self.header.is_empty()
    }

    /// The position of column `name`, if the file has it.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// The position of column `name`; its absence is an [`InputError`].
    pub fn column(&self, name: &str) -> Result<usize> {
        self.position(name).ok_or_else(|| {
            InputError::new(format!(
                "{}: no {name} column; this file was not written by this hra train (docs/runs.md lists the columns; train the run again)",
                self.path.display()
            ))
        })
    }

    /// The number in `row`'s column `col` (named `name`): `None` for an empty cell, an
    /// [`InputError`] for anything but a finite number.
    pub fn number(&self, row: &Row, col: usize, name: &str) -> Result<Option<f64>> {
        let cell = row.cells[col].trim();
        if cell.is_empty() {
            return Ok(None);
        }
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            _ => Err(InputError::new(format!(
                "{} line {}: {name} = {cell:?} is not a finite number; the file is damaged (restore it or train the run again)",
                self.path.display(),
                row.line
            ))),
        }
    }

    /// Like [`Table::number`], but an empty cell is an error too.
    pub fn required_number(&self, row: &Row, col: usize, name: &str) -> Result<f64> {
        self.number(row, col, name)?.ok_or_else(|| {
            InputError::new(format!(
                "{} line {}: {name} is empty; the file is damaged (restore it or train the run again)",
                self.path.display(),
                row.line
            ))
        })
    }
}

/// A malformed CSV (e.g. a row with the wrong number of cells) as an [`InputError`].
fn csv_error(path: &Path, e: csv::Error) -> anyhow::Error {
    InputError::new(format!(
        "{}: {e}; the file is damaged (restore it or train the run again)",
        path.display()
    ))
}
