//! TensorBoard event files beside `metrics.jsonl`, so `tensorboard --logdir results/`
//! shows running experiments.
//!
//! An event file is a sequence of TFRecords (length, masked CRC-32C of the length, the
//! data, masked CRC-32C of the data), each holding one `tensorflow.Event` protobuf
//! message: first one with the file version, then one per iteration with a `Summary` of
//! scalar values (one per metric, tag = the metric's name, e.g. `charts/success_rate`).
//! The messages are the subset of `tensorflow/core/util/event.proto` and
//! `tensorflow/core/framework/summary.proto` that scalars need, encoded with `prost`;
//! the checksums come from `crc32c`.
//!
//! The step of an iteration's event is its `charts/env_steps` (environment interactions,
//! as CleanRL logs `global_step`), or the iteration number where that metric is absent.
//!
//! Resuming: the run directory holds one event file. When a run (re)starts, the event
//! files are removed and a new one is written holding exactly the records kept in
//! `metrics.jsonl` (those up to the checkpoint), then the new iterations are appended.
//! So events written after the last checkpoint by an interrupted invocation disappear
//! with their metric records, and TensorBoard never sees a step twice; the rewritten
//! events carry the wall time of the restart, not of their first writing.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use prost::Message;

use crate::BenchError;
use crate::report::INTERACTIONS_KEY;
use crate::rundir::MetricRecord;

/// Prefix TensorBoard recognises event files by.
pub const EVENT_FILE_PREFIX: &str = "events.out.tfevents.";
/// The event-file format version written in the first record.
pub const FILE_VERSION: &str = "brain.Event:2";

/// `tensorflow.Event` (the fields scalars use).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    /// Seconds since the Unix epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    /// Global step.
    #[prost(int64, tag = "2")]
    pub step: i64,
    /// Content.
    #[prost(oneof = "What", tags = "3, 5")]
    pub what: Option<What>,
}

/// The content of an [`Event`].
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum What {
    /// The file's format version (first event of a file).
    #[prost(string, tag = "3")]
    FileVersion(String),
    /// Summary values.
    #[prost(message, tag = "5")]
    Summary(Summary),
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    /// Values.
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a scalar.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryValue {
    /// Tag (the metric's name).
    #[prost(string, tag = "1")]
    pub tag: String,
    /// The value.
    #[prost(oneof = "Value", tags = "2")]
    pub value: Option<Value>,
}

/// The value of a [`SummaryValue`].
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum Value {
    /// A scalar.
    #[prost(float, tag = "2")]
    SimpleValue(f32),
}

fn masked_crc(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    (crc.rotate_right(15)).wrapping_add(0xa282_ead8)
}

/// One TFRecord around `data`.
pub fn tfrecord(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

/// Splits TFRecords, checking both checksums of each; a record cut short at the end (a
/// write interrupted by a kill) ends the list.
pub fn read_tfrecords(path: &Path, bytes: &[u8]) -> Result<Vec<Vec<u8>>, BenchError> {
    let corrupt = |at: usize, what: &str| BenchError::Corrupt {
        path: path.to_path_buf(),
        message: format!("record at byte {at}: {what}"),
    };
    let mut out = Vec::new();
    let mut at = 0;
    while at + 12 <= bytes.len() {
        let len_bytes = &bytes[at..at + 8];
        let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().expect("4 bytes"));
        if crc != masked_crc(len_bytes) {
            return Err(corrupt(at, "length checksum mismatch"));
        }
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes")) as usize;
        let start = at + 12;
        let Some(end) = start.checked_add(len).filter(|e| e + 4 <= bytes.len()) else {
            break;
        };
        let data = &bytes[start..end];
        let crc = u32::from_le_bytes(bytes[end..end + 4].try_into().expect("4 bytes"));
        if crc != masked_crc(data) {
            return Err(corrupt(at, "data checksum mismatch"));
        }
        out.push(data.to_vec());
        at = end + 4;
    }
    Ok(out)
}

/// The event files in `dir`, sorted by name.
pub fn event_files(dir: &Path) -> Result<Vec<PathBuf>, BenchError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(BenchError::Io {
                path: dir.to_path_buf(),
                source,
            });
        }
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(EVENT_FILE_PREFIX))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// Reads the events of one event file.
pub fn read_events(path: &Path) -> Result<Vec<Event>, BenchError> {
    let bytes = std::fs::read(path).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_tfrecords(path, &bytes)?
        .iter()
        .map(|r| {
            Event::decode(r.as_slice()).map_err(|e| BenchError::Corrupt {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        })
        .collect()
}

/// The step an iteration's record is logged at.
pub fn step_of(record: &MetricRecord) -> i64 {
    record
        .values
        .get(INTERACTIONS_KEY)
        .map_or(record.iteration as i64, |v| v.round() as i64)
}

/// The summary event of one record.
pub fn event_of(record: &MetricRecord, wall_time: f64) -> Event {
    Event {
        wall_time,
        step: step_of(record),
        what: Some(What::Summary(Summary {
            value: record
                .values
                .iter()
                .map(|(tag, v)| SummaryValue {
                    tag: tag.clone(),
                    value: Some(Value::SimpleValue(*v as f32)),
                })
                .collect(),
        })),
    }
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Appends events to a run directory's event file.
#[derive(Debug)]
pub struct EventWriter {
    path: PathBuf,
    file: BufWriter<File>,
}

impl EventWriter {
    /// Starts the run directory's event file: removes existing event files, writes a new
    /// one with the file version and one event per record of `kept` (the metric records
    /// the run resumes with), flushed.
    pub fn start(dir: &Path, kept: &[MetricRecord]) -> Result<Self, BenchError> {
        for old in event_files(dir)? {
            std::fs::remove_file(&old).map_err(|source| BenchError::Io { path: old, source })?;
        }
        let wall_time = now();
        let path = dir.join(format!(
            "{EVENT_FILE_PREFIX}{}.bbrl.{}",
            wall_time as u64,
            std::process::id()
        ));
        let file = File::create(&path).map_err(|source| BenchError::Io {
            path: path.clone(),
            source,
        })?;
        let mut writer = EventWriter {
            path,
            file: BufWriter::new(file),
        };
        writer.write_event(&Event {
            wall_time,
            step: 0,
            what: Some(What::FileVersion(FILE_VERSION.into())),
        })?;
        for r in kept {
            writer.write_event(&event_of(r, wall_time))?;
        }
        writer.flush()?;
        Ok(writer)
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write_event(&mut self, event: &Event) -> Result<(), BenchError> {
        let bytes = tfrecord(&event.encode_to_vec());
        self.file
            .write_all(&bytes)
            .map_err(|source| BenchError::Io {
                path: self.path.clone(),
                source,
            })
    }

    fn flush(&mut self) -> Result<(), BenchError> {
        self.file.flush().map_err(|source| BenchError::Io {
            path: self.path.clone(),
            source,
        })
    }

    /// Appends one iteration's record and flushes, so TensorBoard sees it at once.
    pub fn record(&mut self, record: &MetricRecord) -> Result<(), BenchError> {
        self.write_event(&event_of(record, now()))?;
        self.flush()
    }
}

/// One event's step and its scalars, tag → value.
pub type StepScalars = (i64, std::collections::BTreeMap<String, f32>);

/// The scalars of all event files in `dir`: per step (in file order) the tag → value map.
pub fn read_scalars(dir: &Path) -> Result<Vec<StepScalars>, BenchError> {
    let mut out = Vec::new();
    for file in event_files(dir)? {
        for event in read_events(&file)? {
            if let Some(What::Summary(s)) = event.what {
                let values = s
                    .value
                    .into_iter()
                    .filter_map(|v| match v.value {
                        Some(Value::SimpleValue(x)) => Some((v.tag, x)),
                        None => None,
                    })
                    .collect();
                out.push((event.step, values));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_and_masking_match_known_values() {
        // CRC-32C check value (RFC 3720 B.4): "123456789" → 0xE3069283.
        assert_eq!(crc32c::crc32c(b"123456789"), 0xE306_9283);
        // The mask: rotate right by 15, add 0xa282ead8 (TFRecord's definition).
        let crc = 0xE306_9283u32;
        // Written with shifts on purpose, independently of the code's `rotate_right`.
        #[allow(clippy::manual_rotate)]
        let expected = ((crc >> 15) | (crc << 17)).wrapping_add(0xa282_ead8);
        assert_eq!(masked_crc(b"123456789"), expected);
    }

    #[test]
    fn records_round_trip_and_corruption_is_detected() {
        let p = Path::new("events");
        let mut bytes = tfrecord(b"hello");
        bytes.extend(tfrecord(b""));
        bytes.extend(tfrecord(&[7u8; 300]));
        assert_eq!(bytes.len(), (5 + 16) + 16 + (300 + 16));
        let recs = read_tfrecords(p, &bytes).unwrap();
        assert_eq!(recs, vec![b"hello".to_vec(), Vec::new(), vec![7u8; 300]]);
        // Cut short: the complete records remain.
        assert_eq!(
            read_tfrecords(p, &bytes[..bytes.len() - 3]).unwrap().len(),
            2
        );
        let mut bad = bytes.clone();
        bad[14] ^= 1;
        assert!(matches!(
            read_tfrecords(p, &bad),
            Err(BenchError::Corrupt { .. })
        ));
        let mut bad = bytes;
        bad[3] ^= 1;
        assert!(
            read_tfrecords(p, &bad)
                .unwrap_err()
                .to_string()
                .contains("length checksum")
        );
    }

    #[test]
    fn a_zero_scalar_is_encoded_explicitly() {
        // proto3 drops default-valued plain fields; simple_value sits in a oneof, so a
        // success rate of 0 must still be on the wire.
        let r = MetricRecord {
            iteration: 1,
            values: [("charts/success_rate".to_string(), 0.0)]
                .into_iter()
                .collect(),
        };
        let e = event_of(&r, 1.0);
        let decoded = Event::decode(e.encode_to_vec().as_slice()).unwrap();
        assert_eq!(decoded, e);
        let Some(What::Summary(s)) = decoded.what else {
            panic!("a summary")
        };
        assert_eq!(s.value[0].value, Some(Value::SimpleValue(0.0)));
        // Without interactions the step is the iteration.
        assert_eq!(decoded.step, 1);
    }
}
