//! Validation helpers that turn bad numbers into typed errors. Uses only the error type.

use crate::error::MpError;

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MpError::NonPositive { name, value })
    }
}

pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(MpError::Negative { name, value })
    }
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MpError::NonFinite { name, value })
    }
}

pub(crate) fn check_finite(name: &'static str, values: &[f64]) -> Result<(), MpError> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    let (index, &value) = values
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .expect("a non-finite value exists");
    Err(MpError::NonFiniteInput { name, index, value })
}

pub(crate) fn check_len(
    name: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), MpError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(MpError::LengthMismatch {
            name,
            expected,
            actual: values.len(),
        })
    }
}

pub(crate) fn check_bounds(
    name: &'static str,
    (lower, upper): (f64, f64),
    min_lower: f64,
    strict: bool,
) -> Result<(), MpError> {
    let lower_ok = if strict {
        lower > min_lower
    } else {
        lower >= min_lower
    };
    if lower.is_finite() && upper.is_finite() && lower_ok && lower <= upper {
        Ok(())
    } else {
        Err(MpError::InvalidBounds { name, lower, upper })
    }
}
