//! The checkpoint format: one versioned file per run, written atomically.
//!
//! Layout (little-endian):
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `BBRLCKPT` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 8 | length `m` of the metadata |
//! | m | metadata, JSON ([`Meta`]): algorithm, resolved configuration, task, seed, iteration, counters, integer state, index of the arrays |
//! | 8 | length `p` of the payload |
//! | p | the arrays' raw values (f32 network tensors and Adam moments, f64 normaliser statistics), in index order |
//! | 8 | FNV-1a 64 checksum of every byte before it |
//!
//! Floating-point state lives only in the binary payload, so a round trip is exact and
//! a resumed run continues bit for bit. Random generators need no state: every draw is
//! keyed by (seed, iteration, index) (the crate's internal `rng` module).
//!
//! ## Writing, and what a kill leaves behind
//!
//! [`write_atomic`] writes `checkpoint.bbrl.tmp` and flushes it to disk, keeps the
//! current `checkpoint.bbrl` as `checkpoint.prev.bbrl` if it reads back sound (a hard
//! link, or a copy where links are not supported), then renames the temporary file over
//! `checkpoint.bbrl`.
//! At every moment `checkpoint.bbrl` is a complete checkpoint (once the first one has
//! been written); a kill leaves at most a stale or torn `.tmp`, which is ignored and
//! overwritten by the next write.
//!
//! [`read`] loads `checkpoint.bbrl`; when that file is damaged (checksum, layout or
//! format version) and `checkpoint.prev.bbrl` is sound, it warns and resumes from the
//! previous checkpoint instead (the caller redoes the iterations in between). When both
//! are unusable the error names `checkpoint.bbrl` and what is wrong with it.
//!
//! ## Test hook
//!
//! With `BBRL_CHECKPOINT_PAUSE=<n>:<stage>` in the environment, the `n`-th checkpoint
//! write of the process (from 1) stops at `stage` — `partial` (half of the temporary
//! file written and flushed), `written` (temporary file complete, nothing renamed) or
//! `linked` (previous checkpoint kept, temporary file not yet renamed) —, creates
//! `checkpoint.bbrl.paused` beside it and sleeps until killed (at most ten minutes,
//! then it carries on). The end-to-end kill tests use it to kill a run inside the write
//! window deterministically; without the variable it does nothing.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

use crate::error::{AlgoError, Result};
use crate::nn::Parameters;
use crate::optim::{Adam, Moments};
use crate::tensor::{infer_device, leaf, tensor2_real, to_real_vec};

/// Version of the layout above; bump on any incompatible change.
pub const FORMAT_VERSION: u32 = 1;
/// File name of the latest checkpoint inside a run's checkpoint directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bbrl";
/// File name of the checkpoint before the latest one (the fallback of [`read`]).
pub const PREVIOUS_FILE: &str = "checkpoint.prev.bbrl";
/// File name of a checkpoint being written.
pub const TEMP_FILE: &str = "checkpoint.bbrl.tmp";
/// Marker created by the test hook while a write is paused (see the module docs).
pub const PAUSED_MARKER: &str = "checkpoint.bbrl.paused";
/// Environment variable of the test hook (see the module docs).
pub const PAUSE_ENV: &str = "BBRL_CHECKPOINT_PAUSE";
const MAGIC: &[u8; 8] = b"BBRLCKPT";

/// Values of one stored array.
#[derive(Clone, Debug, PartialEq)]
pub enum ArrayData {
    /// Network tensors and optimiser moments.
    F32(Vec<f32>),
    /// Host-side statistics (normalisers).
    F64(Vec<f64>),
}

impl ArrayData {
    fn len(&self) -> usize {
        match self {
            ArrayData::F32(v) => v.len(),
            ArrayData::F64(v) => v.len(),
        }
    }
    fn dtype(&self) -> &'static str {
        match self {
            ArrayData::F32(_) => "f32",
            ArrayData::F64(_) => "f64",
        }
    }
}

/// A named array with its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Unique name, e.g. `policy.mean.0.weight` or `adam.policy.policy.cov.m`.
    pub name: String,
    /// Shape (row-major).
    pub shape: Vec<usize>,
    /// Values.
    pub data: ArrayData,
}

/// Everything an algorithm saves: arrays and named integers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct State {
    /// Floating-point arrays.
    pub arrays: Vec<Array>,
    /// Integer state (counters, Adam step counts), by name.
    pub ints: Vec<(String, u64)>,
}

impl State {
    /// Adds an f32 array.
    pub fn push_f32(&mut self, name: impl Into<String>, shape: Vec<usize>, data: Vec<f32>) {
        self.arrays.push(Array {
            name: name.into(),
            shape,
            data: ArrayData::F32(data),
        });
    }
    /// Adds an f64 array.
    pub fn push_f64(&mut self, name: impl Into<String>, data: Vec<f64>) {
        let shape = vec![data.len()];
        self.arrays.push(Array {
            name: name.into(),
            shape,
            data: ArrayData::F64(data),
        });
    }
    /// Adds an integer.
    pub fn push_int(&mut self, name: impl Into<String>, v: u64) {
        self.ints.push((name.into(), v));
    }

    /// Adds every parameter of `model` under its own name.
    pub fn push_params(&mut self, model: &impl Parameters) {
        model.visit(&mut |name, t| {
            self.push_f32(name, t.dims().to_vec(), to_real_vec(t));
        });
    }

    /// Adds an optimiser's state, its arrays named `{prefix}.{param}.m|v`.
    pub fn push_adam(&mut self, prefix: &str, adam: &Adam, model: &impl Parameters) {
        let mut names = Vec::new();
        model.visit(&mut |name, _| names.push(name.to_string()));
        for (name, slot) in names.iter().zip(&adam.moments) {
            if let Some(Moments { t, m, v }) = slot {
                self.push_int(format!("{prefix}.{name}.t"), *t);
                self.push_f32(
                    format!("{prefix}.{name}.m"),
                    m.dims().to_vec(),
                    to_real_vec(m),
                );
                self.push_f32(
                    format!("{prefix}.{name}.v"),
                    v.dims().to_vec(),
                    to_real_vec(v),
                );
            }
        }
    }
}

/// Reads named entries out of a loaded [`State`], with errors that say what is wrong.
pub struct StateReader<'a> {
    path: &'a Path,
    state: &'a State,
}

impl<'a> StateReader<'a> {
    /// A reader over `state`, loaded from `path` (for error messages).
    pub fn new(path: &'a Path, state: &'a State) -> Self {
        Self { path, state }
    }

    fn corrupt(&self, reason: String) -> AlgoError {
        AlgoError::CheckpointCorrupt {
            path: self.path.to_path_buf(),
            reason,
        }
    }

    fn mismatch(&self, field: String, expected: String, found: String) -> AlgoError {
        AlgoError::CheckpointMismatch {
            path: self.path.to_path_buf(),
            field,
            expected,
            found,
        }
    }

    fn find(&self, name: &str) -> Option<&'a Array> {
        self.state.arrays.iter().find(|a| a.name == name)
    }

    /// An integer that must be present.
    pub fn int(&self, name: &str) -> Result<u64> {
        self.int_opt(name)
            .ok_or_else(|| self.corrupt(format!("integer `{name}` missing")))
    }

    /// An integer that may be absent.
    pub fn int_opt(&self, name: &str) -> Option<u64> {
        self.state
            .ints
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }

    /// An f32 array of exactly `shape`.
    pub fn f32(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>> {
        let a = self
            .find(name)
            .ok_or_else(|| self.corrupt(format!("array `{name}` missing")))?;
        if a.shape != shape {
            return Err(self.mismatch(
                format!("shape of `{name}`"),
                format!("{shape:?}"),
                format!("{:?}", a.shape),
            ));
        }
        match &a.data {
            ArrayData::F32(v) => Ok(v.clone()),
            ArrayData::F64(_) => Err(self.corrupt(format!("array `{name}` is f64, expected f32"))),
        }
    }

    /// An f64 array of exactly `len` values.
    pub fn f64(&self, name: &str, len: usize) -> Result<Vec<f64>> {
        let a = self
            .find(name)
            .ok_or_else(|| self.corrupt(format!("array `{name}` missing")))?;
        if a.shape != [len] {
            return Err(self.mismatch(
                format!("shape of `{name}`"),
                format!("[{len}]"),
                format!("{:?}", a.shape),
            ));
        }
        match &a.data {
            ArrayData::F64(v) => Ok(v.clone()),
            ArrayData::F32(_) => Err(self.corrupt(format!("array `{name}` is f32, expected f64"))),
        }
    }

    /// Replaces every parameter of `model` by the stored tensor of the same name and shape.
    pub fn load_params(&self, model: &mut impl Parameters) -> Result<()> {
        let device = crate::tensor::train_device();
        let mut err = None;
        model.visit_mut(&mut |name, t| {
            if err.is_some() {
                return;
            }
            let dims = t.dims();
            match self.f32(name, &dims) {
                Ok(v) => *t = leaf(tensor2_real(v, dims[0], dims[1], &device)),
                Err(e) => err = Some(e),
            }
        });
        err.map_or(Ok(()), Err)
    }

    /// Restores an optimiser's state saved by [`State::push_adam`] under `prefix`.
    pub fn load_adam(&self, prefix: &str, adam: &mut Adam, model: &impl Parameters) -> Result<()> {
        let device = infer_device();
        let mut entries = Vec::new();
        model.visit(&mut |name, t| entries.push((name.to_string(), t.dims())));
        if entries.len() != adam.moments.len() {
            return Err(self.mismatch(
                format!("{prefix} parameter count"),
                entries.len().to_string(),
                adam.moments.len().to_string(),
            ));
        }
        for ((name, dims), slot) in entries.iter().zip(adam.moments.iter_mut()) {
            *slot = match self.int_opt(&format!("{prefix}.{name}.t")) {
                None => None,
                Some(t) => {
                    let m = self.f32(&format!("{prefix}.{name}.m"), dims)?;
                    let v = self.f32(&format!("{prefix}.{name}.v"), dims)?;
                    let to =
                        |x: Vec<f32>| -> Tensor<2> { tensor2_real(x, dims[0], dims[1], &device) };
                    Some(Moments {
                        t,
                        m: to(m),
                        v: to(v),
                    })
                }
            };
        }
        Ok(())
    }
}

/// Run-level facts a checkpoint must agree with before it is loaded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    /// `ppo`, `bbrl_ppo` or `bbrl_trpl`.
    pub algorithm: String,
    /// The resolved configuration, as JSON.
    pub config: serde_json::Value,
    /// Registry name of the task.
    pub task: String,
    /// Task dimensions (observation/action or context/parameter sizes).
    pub dims: Vec<usize>,
    /// Run seed.
    pub seed: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArrayEntry {
    name: String,
    dtype: String,
    shape: Vec<usize>,
    len: usize,
}

/// The metadata block of a checkpoint file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// Which run wrote it.
    pub identity: Identity,
    /// Completed iterations.
    pub iteration: u64,
    ints: Vec<(String, u64)>,
    arrays: Vec<ArrayEntry>,
}

/// FNV-1a, 64 bit: cheap and enough to detect truncation and bit rot.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Serialises a checkpoint to bytes.
pub fn encode(identity: &Identity, iteration: u64, state: &State) -> Vec<u8> {
    let mut payload = Vec::new();
    let mut entries = Vec::with_capacity(state.arrays.len());
    for a in &state.arrays {
        entries.push(ArrayEntry {
            name: a.name.clone(),
            dtype: a.data.dtype().to_string(),
            shape: a.shape.clone(),
            len: a.data.len(),
        });
        match &a.data {
            ArrayData::F32(v) => v
                .iter()
                .for_each(|x| payload.extend_from_slice(&x.to_le_bytes())),
            ArrayData::F64(v) => v
                .iter()
                .for_each(|x| payload.extend_from_slice(&x.to_le_bytes())),
        }
    }
    let meta = Meta {
        identity: identity.clone(),
        iteration,
        ints: state.ints.clone(),
        arrays: entries,
    };
    let meta = serde_json::to_vec(&meta).expect("checkpoint metadata serialises");
    let mut out = Vec::with_capacity(36 + meta.len() + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(meta.len() as u64).to_le_bytes());
    out.extend_from_slice(&meta);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Parses checkpoint bytes read from `path`.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<(Meta, State)> {
    let corrupt = |reason: &str| AlgoError::CheckpointCorrupt {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    if bytes.len() < 8 + 4 + 8 + 8 + 8 || &bytes[..8] != MAGIC {
        return Err(corrupt("not a checkpoint file (bad magic or too short)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(AlgoError::CheckpointVersion {
            path: path.to_path_buf(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let stored = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(body) != stored {
        return Err(corrupt("checksum mismatch (file truncated or damaged)"));
    }
    let read_u64 = |at: usize| -> Result<u64> {
        body.get(at..at + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .ok_or_else(|| corrupt("truncated header"))
    };
    let meta_len =
        usize::try_from(read_u64(12)?).map_err(|_| corrupt("metadata length overflows"))?;
    let meta_end = 20usize
        .checked_add(meta_len)
        .filter(|&e| e <= body.len())
        .ok_or_else(|| corrupt("metadata length out of range"))?;
    let meta: Meta = serde_json::from_slice(&body[20..meta_end])
        .map_err(|e| corrupt(&format!("metadata does not parse: {e}")))?;
    let payload_len =
        usize::try_from(read_u64(meta_end)?).map_err(|_| corrupt("payload length overflows"))?;
    let payload = body
        .get(meta_end + 8..)
        .ok_or_else(|| corrupt("truncated payload"))?;
    if payload.len() != payload_len {
        return Err(corrupt("payload length does not match the header"));
    }
    let mut state = State {
        arrays: Vec::with_capacity(meta.arrays.len()),
        ints: meta.ints.clone(),
    };
    let mut at = 0usize;
    for e in &meta.arrays {
        if e.shape.iter().product::<usize>() != e.len {
            return Err(corrupt(&format!(
                "array `{}`: shape {:?} does not hold {} values",
                e.name, e.shape, e.len
            )));
        }
        let width = match e.dtype.as_str() {
            "f32" => 4,
            "f64" => 8,
            other => {
                return Err(corrupt(&format!(
                    "array `{}`: unknown dtype `{other}`",
                    e.name
                )));
            }
        };
        let end = e
            .len
            .checked_mul(width)
            .and_then(|n| n.checked_add(at))
            .filter(|&n| n <= payload.len());
        let end =
            end.ok_or_else(|| corrupt(&format!("array `{}` runs past the payload", e.name)))?;
        let raw = &payload[at..end];
        let data = if width == 4 {
            ArrayData::F32(
                raw.chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                    .collect(),
            )
        } else {
            ArrayData::F64(
                raw.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect(),
            )
        };
        state.arrays.push(Array {
            name: e.name.clone(),
            shape: e.shape.clone(),
            data,
        });
        at = end;
    }
    if at != payload.len() {
        return Err(corrupt("payload has trailing bytes"));
    }
    Ok((meta, state))
}

/// Checkpoint writes made by this process, for the test hook.
static WRITES: AtomicU64 = AtomicU64::new(0);

/// Stages of a write at which the test hook can pause.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Partial,
    Written,
    Linked,
}

/// The stage at which write number `write` pauses, from the hook's variable.
fn pause_stage(write: u64) -> Option<Stage> {
    let spec = std::env::var(PAUSE_ENV).ok()?;
    let (n, stage) = spec.split_once(':')?;
    if n.trim().parse::<u64>().ok()? != write {
        return None;
    }
    match stage.trim() {
        "partial" => Some(Stage::Partial),
        "written" => Some(Stage::Written),
        "linked" => Some(Stage::Linked),
        _ => None,
    }
}

/// The test hook: announces the pause with a marker file and sleeps.
fn pause(dir: &Path, stage: Stage) {
    let _ = fs::write(dir.join(PAUSED_MARKER), format!("{stage:?}"));
    let until = Instant::now() + Duration::from_secs(600);
    while Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Writes `bytes` to `dir/CHECKPOINT_FILE` atomically, keeping the checkpoint it
/// replaces as `dir/PREVIOUS_FILE` (see the module docs for the order of the steps).
pub fn write_atomic(dir: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let path = dir.join(CHECKPOINT_FILE);
    let tmp = dir.join(TEMP_FILE);
    let prev = dir.join(PREVIOUS_FILE);
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| AlgoError::CheckpointIo { path: p, source }
    };
    let hook = pause_stage(WRITES.fetch_add(1, Ordering::SeqCst) + 1);
    fs::create_dir_all(dir).map_err(io(dir))?;
    {
        let mut f = File::create(&tmp).map_err(io(&tmp))?;
        if hook == Some(Stage::Partial) {
            f.write_all(&bytes[..bytes.len() / 2]).map_err(io(&tmp))?;
            f.sync_all().map_err(io(&tmp))?;
            pause(dir, Stage::Partial);
            f.write_all(&bytes[bytes.len() / 2..]).map_err(io(&tmp))?;
        } else {
            f.write_all(bytes).map_err(io(&tmp))?;
        }
        f.sync_all().map_err(io(&tmp))?;
    }
    if hook == Some(Stage::Written) {
        pause(dir, Stage::Written);
    }
    // A damaged latest checkpoint (the one a resume fell back from) must not replace a
    // sound previous one.
    if path.exists() && read_file(&path).is_ok() {
        keep_previous(&path, &prev)?;
    }
    if hook == Some(Stage::Linked) {
        pause(dir, Stage::Linked);
    }
    fs::rename(&tmp, &path).map_err(io(&path))?;
    // Persist the renames themselves where the platform allows opening directories.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(path)
}

/// Makes `prev` a copy of the complete checkpoint `path`. `path` stays in place
/// throughout, so a kill here leaves the current checkpoint untouched.
fn keep_previous(path: &Path, prev: &Path) -> Result<()> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| AlgoError::CheckpointIo { path: p, source }
    };
    match fs::remove_file(prev) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io(prev)(e)),
    }
    if fs::hard_link(path, prev).is_err() {
        let staged = prev.with_extension("bbrl.tmp");
        fs::copy(path, &staged).map_err(io(&staged))?;
        File::open(&staged)
            .and_then(|f| f.sync_all())
            .map_err(io(&staged))?;
        fs::rename(&staged, prev).map_err(io(prev))?;
    }
    Ok(())
}

/// Reads and parses one checkpoint file.
pub fn read_file(path: &Path) -> Result<(Meta, State)> {
    let bytes = fs::read(path).map_err(|source| AlgoError::CheckpointIo {
        path: path.to_path_buf(),
        source,
    })?;
    decode(path, &bytes)
}

/// Reads and parses `dir/CHECKPOINT_FILE`, falling back to `dir/PREVIOUS_FILE` when the
/// former is damaged or absent (with a warning); [`AlgoError::NoCheckpoint`] if neither
/// exists. The path returned is the file actually loaded.
pub fn read(dir: &Path) -> Result<(PathBuf, Meta, State)> {
    let path = dir.join(CHECKPOINT_FILE);
    let prev = dir.join(PREVIOUS_FILE);
    let (current, previous) = (path.exists(), prev.exists());
    if !current && !previous {
        return Err(AlgoError::NoCheckpoint {
            dir: dir.to_path_buf(),
        });
    }
    let first = if current {
        match read_file(&path) {
            Ok((meta, state)) => return Ok((path, meta, state)),
            Err(e) => e,
        }
    } else {
        AlgoError::CheckpointCorrupt {
            path: path.clone(),
            reason: "missing (only the previous checkpoint is present)".to_string(),
        }
    };
    let recoverable = matches!(
        first,
        AlgoError::CheckpointCorrupt { .. } | AlgoError::CheckpointVersion { .. }
    );
    if !(recoverable && previous) {
        return Err(first);
    }
    match read_file(&prev) {
        Ok((meta, state)) => {
            tracing::warn!(
                "{first}; resuming from the previous checkpoint {} (iteration {})",
                prev.display(),
                meta.iteration
            );
            Ok((prev, meta, state))
        }
        // The latest checkpoint's problem is the one to report.
        Err(_) => Err(first),
    }
}

/// Whether `dir` holds a checkpoint (the latest or the previous one).
pub fn exists(dir: &Path) -> bool {
    dir.join(CHECKPOINT_FILE).exists() || dir.join(PREVIOUS_FILE).exists()
}

/// Checks that a checkpoint's identity matches this run's; the first difference is the
/// error.
pub fn check_identity(path: &Path, expected: &Identity, found: &Identity) -> Result<()> {
    let mismatch = |field: &str, e: String, f: String| {
        Err(AlgoError::CheckpointMismatch {
            path: path.to_path_buf(),
            field: field.to_string(),
            expected: e,
            found: f,
        })
    };
    if expected.algorithm != found.algorithm {
        return mismatch(
            "algorithm",
            expected.algorithm.clone(),
            found.algorithm.clone(),
        );
    }
    if expected.task != found.task {
        return mismatch("task", expected.task.clone(), found.task.clone());
    }
    if expected.dims != found.dims {
        return mismatch(
            "task dimensions",
            format!("{:?}", expected.dims),
            format!("{:?}", found.dims),
        );
    }
    if expected.seed != found.seed {
        return mismatch("seed", expected.seed.to_string(), found.seed.to_string());
    }
    // Both sides go through the same JSON text → value path, so equal configurations
    // compare equal whatever the float formatting.
    let canon = |v: &serde_json::Value| -> serde_json::Value {
        serde_json::from_str(&v.to_string()).expect("a JSON value re-parses")
    };
    let (e, f) = (canon(&expected.config), canon(&found.config));
    if e != f {
        let field = first_difference(&e, &f, String::from("config"));
        return mismatch(&field, value_at(&e, &field), value_at(&f, &field));
    }
    Ok(())
}

fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: String) -> String {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) if u == v => continue,
                    (Some(u), Some(v)) => return first_difference(u, v, format!("{at}.{k}")),
                    _ => return format!("{at}.{k}"),
                }
            }
            at
        }
        _ => at,
    }
}

fn value_at(v: &serde_json::Value, path: &str) -> String {
    let mut cur = v;
    for key in path.split('.').skip(1) {
        match cur.get(key) {
            Some(x) => cur = x,
            None => return "(absent)".to_string(),
        }
    }
    cur.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_state() -> State {
        let mut s = State::default();
        s.push_f32(
            "a",
            vec![2, 3],
            vec![1.0, -2.5, f32::MIN_POSITIVE, 3.0e-38, 7.0, 0.1],
        );
        s.push_f64("b", vec![0.1, 1.0 / 3.0, -1e300]);
        s.push_int("c", u64::MAX);
        s
    }

    fn identity() -> Identity {
        Identity {
            algorithm: "bbrl_trpl".into(),
            config: serde_json::json!({"learning_rate": 0.1, "layers": [3, 4]}),
            task: "bandit".into(),
            dims: vec![2, 3],
            seed: 9,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let bytes = encode(&identity(), 4, &sample_state());
        let (meta, state) = decode(Path::new("x"), &bytes).unwrap();
        assert_eq!(meta.iteration, 4);
        assert_eq!(meta.identity, identity());
        assert_eq!(state, sample_state());
    }

    #[test]
    fn every_single_byte_flip_is_detected() {
        let bytes = encode(&identity(), 4, &sample_state());
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            assert!(
                decode(Path::new("x"), &b).is_err(),
                "flip at byte {i} went unnoticed"
            );
        }
        for cut in [0, 7, 20, bytes.len() / 2, bytes.len() - 1] {
            assert!(
                decode(Path::new("x"), &bytes[..cut]).is_err(),
                "truncation at {cut} went unnoticed"
            );
        }
    }

    /// A fresh, empty scratch folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("algos-checkpoint-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Writes the checkpoints of iterations 1 and 2 into `dir`.
    fn two_checkpoints(dir: &Path) {
        write_atomic(dir, &encode(&identity(), 1, &sample_state())).unwrap();
        write_atomic(dir, &encode(&identity(), 2, &sample_state())).unwrap();
    }

    #[test]
    fn a_write_keeps_the_previous_checkpoint_and_ignores_a_stale_temp_file() {
        let dir = scratch("previous");
        assert!(matches!(read(&dir), Err(AlgoError::NoCheckpoint { .. })));
        assert!(!exists(&dir));
        // A torn temporary file left by a kill during the first write: no checkpoint.
        fs::write(dir.join(TEMP_FILE), b"BBRLCK").unwrap();
        assert!(!exists(&dir));
        two_checkpoints(&dir);
        assert!(!dir.join(TEMP_FILE).exists());
        let (path, meta, _) = read(&dir).unwrap();
        assert_eq!((path, meta.iteration), (dir.join(CHECKPOINT_FILE), 2));
        let (meta, _) = read_file(&dir.join(PREVIOUS_FILE)).unwrap();
        assert_eq!(meta.iteration, 1);
        // A stale temporary file beside complete checkpoints changes nothing.
        fs::write(dir.join(TEMP_FILE), b"garbage").unwrap();
        assert_eq!(read(&dir).unwrap().1.iteration, 2);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_damaged_latest_checkpoint_falls_back_to_the_previous_one() {
        let dir = scratch("fallback");
        two_checkpoints(&dir);
        let latest = dir.join(CHECKPOINT_FILE);
        let good = fs::read(&latest).unwrap();
        // Truncated, a flipped byte, a damaged version field, absent: each loads the
        // previous checkpoint (iteration 1) and says so by the path it returns.
        let mut flipped = good.clone();
        flipped[good.len() / 2] ^= 0x01;
        let mut version = good.clone();
        version[8] ^= 0x40;
        for damaged in [&good[..good.len() - 3], &flipped[..], &version[..]] {
            fs::write(&latest, damaged).unwrap();
            let (path, meta, state) = read(&dir).unwrap();
            assert_eq!(path, dir.join(PREVIOUS_FILE));
            assert_eq!(meta.iteration, 1);
            assert_eq!(state, sample_state());
        }
        // The next write after a fallback keeps the sound previous checkpoint, not the
        // damaged latest one.
        fs::write(&latest, &flipped).unwrap();
        write_atomic(&dir, &encode(&identity(), 2, &sample_state())).unwrap();
        assert_eq!(read_file(&dir.join(PREVIOUS_FILE)).unwrap().0.iteration, 1);
        assert_eq!(read(&dir).unwrap().1.iteration, 2);
        fs::remove_file(&latest).unwrap();
        assert!(exists(&dir));
        assert_eq!(read(&dir).unwrap().1.iteration, 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unusable_checkpoints_are_errors_naming_the_latest_file() {
        let dir = scratch("unusable");
        let latest = dir.join(CHECKPOINT_FILE);
        // A single truncated checkpoint: nothing to fall back to.
        write_atomic(&dir, &encode(&identity(), 1, &sample_state())).unwrap();
        let good = fs::read(&latest).unwrap();
        fs::write(&latest, &good[..good.len() / 2]).unwrap();
        match read(&dir) {
            Err(e @ AlgoError::CheckpointCorrupt { .. }) => {
                let text = e.to_string();
                assert!(text.contains(&latest.display().to_string()), "{text}");
                assert!(text.contains("truncated or damaged"), "{text}");
            }
            other => panic!("expected a corrupt checkpoint, got {other:?}"),
        }
        // Both damaged: the latest file's problem is reported.
        two_checkpoints(&dir);
        fs::write(dir.join(PREVIOUS_FILE), b"BBRLCKPT").unwrap();
        fs::write(&latest, b"not a checkpoint at all, just some text").unwrap();
        assert!(matches!(
            read(&dir),
            Err(AlgoError::CheckpointCorrupt { path, .. }) if path == latest
        ));
        // Written by another format version (checksum intact): a version error.
        let mut old = encode(&identity(), 1, &sample_state());
        old[8..12].copy_from_slice(&0u32.to_le_bytes());
        let body = old.len() - 8;
        let sum = fnv1a(&old[..body]);
        old[body..].copy_from_slice(&sum.to_le_bytes());
        fs::remove_file(dir.join(PREVIOUS_FILE)).unwrap();
        fs::write(&latest, &old).unwrap();
        match read(&dir) {
            Err(AlgoError::CheckpointVersion {
                path,
                found,
                supported,
            }) => assert_eq!(
                (path, found, supported),
                (latest.clone(), 0, FORMAT_VERSION)
            ),
            other => panic!("expected a version error, got {other:?}"),
        }
        // An unreadable path (a folder where the file should be) is an I/O error.
        fs::remove_file(&latest).unwrap();
        fs::create_dir(&latest).unwrap();
        assert!(matches!(
            read(&dir),
            Err(AlgoError::CheckpointIo { path, .. }) if path == latest
        ));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn identity_mismatch_names_the_field() {
        let mut other = identity();
        other.config = serde_json::json!({"learning_rate": 0.2, "layers": [3, 4]});
        let err = check_identity(Path::new("x"), &identity(), &other).unwrap_err();
        match err {
            AlgoError::CheckpointMismatch {
                field,
                expected,
                found,
                ..
            } => {
                assert_eq!(field, "config.learning_rate");
                assert_eq!(expected, "0.1");
                assert_eq!(found, "0.2");
            }
            e => panic!("unexpected error {e}"),
        }
        let mut other = identity();
        other.seed = 10;
        assert!(matches!(
            check_identity(Path::new("x"), &identity(), &other),
            Err(AlgoError::CheckpointMismatch { field, .. }) if field == "seed"
        ));
    }
}
