//! The crate's error type.

/// Everything that can go wrong when building or evaluating a movement primitive.
///
/// Every variant carries the data needed to find the offending input; [`MpError::field`]
/// names the configuration field or argument it belongs to, so that front ends (for example
/// the JSON example) can report it without parsing the message.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MpError {
    /// A count that must be at least one is zero (`num_dof`, `num_basis`).
    #[error("`{name}` must be at least 1")]
    ZeroCount {
        /// The configuration field.
        name: &'static str,
    },
    /// More basis functions (learned plus padding) than the allocation-free evaluation supports.
    #[error(
        "{total} basis functions requested (learned plus padding), at most {max} are supported"
    )]
    TooManyBasisFunctions {
        /// Learned plus zero-start plus zero-goal basis functions.
        total: usize,
        /// [`crate::MAX_BASIS`].
        max: usize,
    },
    /// Fewer basis functions than a formulation needs (the NDP DMP spaces its centres by
    /// `k/(N − 1)`, so it needs at least two).
    #[error("`num_basis` = {num_basis} is too small, at least {min} are needed")]
    TooFewBasisFunctions {
        /// The configured number of basis functions.
        num_basis: usize,
        /// The smallest supported number.
        min: usize,
    },
    /// A value that must be finite and strictly positive is not.
    #[error("`{name}` must be finite and positive, got {value}")]
    NonPositive {
        /// The configuration field.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A value that must be finite and non-negative is not.
    #[error("`{name}` must be finite and non-negative, got {value}")]
    Negative {
        /// The configuration field.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A configuration value that must be finite is not.
    #[error("`{name}` must be finite, got {value}")]
    NonFinite {
        /// The configuration field.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The time step does not fit into the duration even once.
    #[error("`dt` = {dt} s gives no time step within `duration` = {duration} s")]
    NoTimeSteps {
        /// Control time step in seconds.
        dt: f64,
        /// Episode duration in seconds.
        duration: f64,
    },
    /// Bounds of a learned phase parameter are empty or out of range.
    #[error("invalid bounds for `{name}`: [{lower}, {upper}]")]
    InvalidBounds {
        /// `tau_bounds` or `delay_bounds`.
        name: &'static str,
        /// Lower bound in seconds.
        lower: f64,
        /// Upper bound in seconds.
        upper: f64,
    },
    /// The ProDMP pre-computation grid would be too fine.
    #[error("ProDMP pre-computation grid of {points} points exceeds {max}; increase `basis_dt`")]
    GridTooLarge {
        /// Requested number of grid points.
        points: usize,
        /// Largest supported number of grid points.
        max: usize,
    },
    /// The ProDMP stiffness is so large that the pre-computed integrals overflow.
    #[error("ProDMP `alpha` = {alpha} overflows the pre-computed integrals; at most {max}")]
    AlphaTooLarge {
        /// The configured stiffness.
        alpha: f64,
        /// Largest supported stiffness.
        max: f64,
    },
    /// A slice argument has the wrong length.
    #[error("`{name}` has length {actual}, expected {expected}")]
    LengthMismatch {
        /// The argument.
        name: &'static str,
        /// The length the call needs.
        expected: usize,
        /// The length passed.
        actual: usize,
    },
    /// A batched argument is not a whole number of rows.
    #[error("`{name}` has length {actual}, not a multiple of the row length {row}")]
    NotWholeRows {
        /// The argument.
        name: &'static str,
        /// The row length (number of parameters).
        row: usize,
        /// The length passed.
        actual: usize,
    },
    /// A numeric argument contains NaN or an infinity.
    #[error("`{name}` contains the non-finite value {value} at index {index}")]
    NonFiniteInput {
        /// The argument.
        name: &'static str,
        /// Flat index into the argument.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// DMP integration needs time points that do not go backwards.
    #[error(
        "`times` must be non-decreasing and not before `init_time` = {init_time}; index {index} is {time}"
    )]
    TimesNotIncreasing {
        /// First offending index into `times`.
        index: usize,
        /// The offending time in seconds.
        time: f64,
        /// The initial time in seconds.
        init_time: f64,
    },
    /// A DMP or ProDMP cannot start with a velocity while it still waits for its delay.
    #[error(
        "non-zero initial velocity at `init_time` = {init_time} s before the movement starts at `delay` = {delay} s"
    )]
    VelocityBeforeDelay {
        /// The initial time in seconds.
        init_time: f64,
        /// The (clipped) delay in seconds.
        delay: f64,
    },
    /// The DMP is not evaluated in closed form, so it has no trajectory distribution here.
    #[error("trajectory distributions are implemented for ProMP and ProDMP, not DMP")]
    DistributionUnsupported,
    /// A covariance matrix is not symmetric positive definite.
    #[error("`{name}` is not positive definite")]
    NotPositiveDefinite {
        /// The matrix.
        name: &'static str,
    },
}

impl MpError {
    /// The configuration field or argument the error belongs to, if it belongs to one.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            MpError::ZeroCount { name }
            | MpError::NonPositive { name, .. }
            | MpError::Negative { name, .. }
            | MpError::NonFinite { name, .. }
            | MpError::InvalidBounds { name, .. }
            | MpError::LengthMismatch { name, .. }
            | MpError::NotWholeRows { name, .. }
            | MpError::NonFiniteInput { name, .. }
            | MpError::NotPositiveDefinite { name } => Some(name),
            MpError::TooManyBasisFunctions { .. } | MpError::TooFewBasisFunctions { .. } => {
                Some("num_basis")
            }
            MpError::NoTimeSteps { .. } => Some("dt"),
            MpError::GridTooLarge { .. } => Some("basis_dt"),
            MpError::AlphaTooLarge { .. } => Some("alpha"),
            MpError::TimesNotIncreasing { .. } => Some("times"),
            MpError::VelocityBeforeDelay { .. } => Some("init_vel"),
            MpError::DistributionUnsupported => None,
        }
    }
}
