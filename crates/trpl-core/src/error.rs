//! The crate's error type.

/// Everything that can go wrong when projecting or evaluating Gaussians.
///
/// Every variant names the offending input field and, where it applies, the state (row of
/// the batch) and the component inside that state, so a caller can point at the bad value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrplError {
    /// A value is NaN or infinite.
    #[error("{field}: state {state}, component {index} is not finite ({value})")]
    NonFinite {
        /// Input field (`"mean"`, `"std"`, `"old_chol"`, ...).
        field: &'static str,
        /// State (row) index.
        state: usize,
        /// Component index inside the state (row-major `i * d + j` for matrices).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A standard deviation is zero or negative.
    #[error(
        "{field}: state {state}, component {index} is not a positive standard deviation ({value})"
    )]
    NonPositiveStd {
        /// Input field.
        field: &'static str,
        /// State (row) index.
        state: usize,
        /// Component index inside the state.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A Cholesky factor has a zero or negative diagonal entry (its covariance is not SPD,
    /// or the factor does not follow the positive-diagonal convention).
    #[error("{field}: state {state}, Cholesky diagonal entry {row} is not positive ({value})")]
    NonPositiveCholeskyDiagonal {
        /// Input field.
        field: &'static str,
        /// State (row) index.
        state: usize,
        /// Diagonal position.
        row: usize,
        /// The offending value.
        value: f64,
    },
    /// A Cholesky factor has a non-zero entry above its diagonal.
    #[error(
        "{field}: state {state}, entry ({row}, {col}) above the diagonal is not zero ({value})"
    )]
    NotLowerTriangular {
        /// Input field.
        field: &'static str,
        /// State (row) index.
        state: usize,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A symmetric matrix is not positive definite (Cholesky failed at `pivot`).
    #[error("{field}: state {state} is not symmetric positive definite (pivot {pivot})")]
    NotPositiveDefinite {
        /// Input field.
        field: &'static str,
        /// State (row) index.
        state: usize,
        /// Pivot at which the factorisation failed.
        pivot: usize,
    },
    /// Two inputs do not have compatible shapes.
    #[error("{field}: expected shape {expected}, got {got}")]
    ShapeMismatch {
        /// Input field whose shape is wrong.
        field: &'static str,
        /// What was expected, e.g. `"[64, 7]"` or `"[64 or 1, 7]"`.
        expected: String,
        /// What was given.
        got: String,
    },
    /// A trust-region bound is not a positive finite number.
    #[error("bound {name} must be positive and finite, got {value}")]
    InvalidBound {
        /// `"eps_mean"` or `"eps_cov"`.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A tensor lives on a backend or has a dtype the burn integration does not handle.
    #[error("unsupported tensor for {field}: {reason}")]
    UnsupportedTensor {
        /// Input field.
        field: &'static str,
        /// What is unsupported.
        reason: String,
    },
    /// A field of a JSON case is missing or malformed.
    #[error("field {field}: {reason}")]
    InvalidField {
        /// Name of the JSON field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}
