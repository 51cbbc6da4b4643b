//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// A buffer or vector had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Shape {
        /// Which buffer.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A non-finite number where a finite one is required.
    #[error("{what}: non-finite value at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Offending index.
        index: usize,
    },
    /// No task of this name is registered.
    #[error("unknown task `{0}`")]
    UnknownTask(String),
    /// The task exists, but not in the requested form (step-based vs. black-box).
    #[error("task `{name}` is {actual}, not {requested}")]
    WrongTaskKind {
        /// The requested task.
        name: String,
        /// The form the caller asked for.
        requested: &'static str,
        /// The form the task has.
        actual: &'static str,
    },
    /// Neither the compile-time nor the run-time `BBRL_ASSETS_DIR` names an asset folder.
    #[error(
        "no task-model folder configured: BBRL_ASSETS_DIR was not set at build time nor at \
         run time; run `cargo xtask setup` or set BBRL_ASSETS_DIR"
    )]
    AssetsDirUnset,
    /// The asset folder does not exist.
    #[error(
        "task-model folder `{path}` does not exist; run `cargo xtask setup` (or point \
         BBRL_ASSETS_DIR at an existing folder)",
        path = .path.display()
    )]
    AssetsDirMissing {
        /// The folder that was looked for.
        path: PathBuf,
    },
    /// A model file (or a file it includes) is missing.
    #[error(
        "task-model file `{path}` does not exist; run `cargo xtask setup` (or point \
         BBRL_ASSETS_DIR at a folder that holds it)",
        path = .path.display()
    )]
    ModelFileMissing {
        /// The file that was looked for.
        path: PathBuf,
    },
    /// The MuJoCo shared library is not where the build expects it.
    #[error(
        "MuJoCo library `{path}` does not exist; run `cargo xtask setup` (or set \
         BBRL_MUJOCO_DIR to an existing MuJoCo 3.17.0 `lib/` folder)",
        path = .path.display()
    )]
    MujocoLibraryMissing {
        /// The library file that was looked for.
        path: PathBuf,
    },
    /// MuJoCo rejected a model file.
    #[error("MuJoCo could not load `{path}`: {message}", path = .path.display())]
    ModelLoad {
        /// The model file.
        path: PathBuf,
        /// MuJoCo's message.
        message: String,
    },
    /// Reading a file (for its digest) failed.
    #[error("cannot read `{path}`: {message}", path = .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// A named element the task relies on is missing from its model.
    #[error("model `{model}` has no {kind} named `{name}`")]
    MissingElement {
        /// Model file name.
        model: String,
        /// Element kind (body, site, joint, geom).
        kind: &'static str,
        /// The name looked for.
        name: String,
    },
    /// The model's sizes differ from what the task was written for.
    #[error("model `{model}`: expected {what} = {expected}, found {got}")]
    ModelMismatch {
        /// Model file name.
        model: String,
        /// Which size.
        what: &'static str,
        /// What the task needs.
        expected: usize,
        /// What the model has.
        got: usize,
    },
    /// The inverse kinematics of a reset failed.
    #[error("inverse kinematics: {reason}")]
    InverseKinematics {
        /// What went wrong.
        reason: &'static str,
    },
    /// A configuration value is out of its valid range.
    #[error("invalid configuration: {what}")]
    InvalidConfig {
        /// What is wrong, in words.
        what: String,
    },
    /// `step` was called with no episode running (before the first reset, or after the
    /// episode ended).
    #[error("step called with no episode running: reset first")]
    NoEpisode,
    /// The movement primitive failed to build or evaluate.
    #[error("movement primitive: {0}")]
    MovementPrimitive(#[from] movprim::MpError),
    /// A worker of the parallel executor could not be created (the first one, built with
    /// the environment, succeeded with the same configuration).
    #[error("rollout worker: {0}")]
    Worker(String),
    /// A rollout description (JSON) could not be read or written.
    #[error("rollout description: {0}")]
    Rollout(String),
}
