//! The JSON front door behind `examples/project_json.rs`, for cross-checking against
//! other implementations.
//!
//! Input: a JSON array of cases. A diagonal case is
//!
//! ```json
//! {"projection": "kl", "cov": "diag", "eps_mean": 0.005, "eps_cov": 0.0005,
//!  "mean": [[...]], "std": [[...]], "old_mean": [[...]], "old_std": [[...]],
//!  "dloss_dproj_mean": [[...]], "dloss_dproj_var": [[...]]}
//! ```
//!
//! (`projection` ∈ `kl`, `w2`, `w2_prec`, `frob`; rows are states). A full case has
//! `"cov": "full"`, lower-triangular Cholesky factors `chol`, `old_chol` (`[[[...]]]`) instead
//! of the stds and `dloss_dproj_cov` instead of `dloss_dproj_var`. Unknown keys are ignored.
//!
//! Output: an array with one object per case, in order:
//! `proj_mean`, `proj_std` (or `proj_chol`), `dloss_dmean`, `dloss_dstd` (or `dloss_dchol`),
//! and per row `mean_part_before`, `cov_part_before`, `mean_part_after`, `cov_part_after`
//! (the projection's own divergence from the old Gaussian). The gradients are those of
//! `Σ dloss_dproj_mean · proj_mean + Σ dloss_dproj_var · proj_std²` (resp.
//! `Σ dloss_dproj_cov · proj_chol proj_cholᵀ`) w.r.t. the unprojected mean and std (resp.
//! Cholesky factor). A malformed case yields `{"error": "...", "field": "..."}` and the
//! other cases still run.

use serde_json::{Map, Value, json};

use crate::full::CovGrad;
use crate::loss::{divergence_parts_diag, divergence_parts_full};
use crate::{DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, TrplError};

/// Runs every case of a JSON array and returns the JSON array of results.
///
/// # Errors
/// A message if the input is not valid JSON or not an array (individual malformed cases
/// are reported inside the output instead).
pub fn run(input: &str) -> Result<String, String> {
    let value: Value =
        serde_json::from_str(input).map_err(|e| format!("input is not valid JSON: {e}"))?;
    let Value::Array(cases) = value else {
        return Err("input must be a JSON array of cases".into());
    };
    let results: Vec<Value> = cases.iter().map(run_case).collect();
    serde_json::to_string(&Value::Array(results))
        .map_err(|e| format!("cannot serialise the results: {e}"))
}

/// Runs one case; errors become `{"error", "field"}` objects.
pub fn run_case(case: &Value) -> Value {
    match try_case(case) {
        Ok(v) => v,
        Err(e) => json!({ "error": e.to_string(), "field": field_of(&e) }),
    }
}

fn field_of(e: &TrplError) -> String {
    match e {
        TrplError::NonFinite { field, .. }
        | TrplError::NonPositiveStd { field, .. }
        | TrplError::NonPositiveCholeskyDiagonal { field, .. }
        | TrplError::NotLowerTriangular { field, .. }
        | TrplError::NotPositiveDefinite { field, .. }
        | TrplError::ShapeMismatch { field, .. }
        | TrplError::UnsupportedTensor { field, .. } => (*field).to_string(),
        TrplError::InvalidBound { name, .. } => (*name).to_string(),
        TrplError::InvalidField { field, .. } => field.clone(),
    }
}

fn invalid(field: &str, reason: impl Into<String>) -> TrplError {
    TrplError::InvalidField {
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn get<'a>(obj: &'a Map<String, Value>, field: &str) -> Result<&'a Value, TrplError> {
    obj.get(field).ok_or_else(|| invalid(field, "missing"))
}

fn number(obj: &Map<String, Value>, field: &str) -> Result<f64, TrplError> {
    get(obj, field)?
        .as_f64()
        .ok_or_else(|| invalid(field, "expected a number"))
}

fn row(field: &str, v: &Value, expect: Option<usize>) -> Result<Vec<f64>, TrplError> {
    let arr = v
        .as_array()
        .ok_or_else(|| invalid(field, "expected an array of numbers"))?;
    if let Some(n) = expect
        && arr.len() != n
    {
        return Err(invalid(
            field,
            format!(
                "ragged array: a row has {} entries, expected {n}",
                arr.len()
            ),
        ));
    }
    arr.iter()
        .map(|x| x.as_f64().ok_or_else(|| invalid(field, "expected numbers")))
        .collect()
}

/// A `[rows][cols]` array, flattened row-major.
fn matrix(obj: &Map<String, Value>, field: &str) -> Result<(Vec<f64>, usize, usize), TrplError> {
    let rows = get(obj, field)?
        .as_array()
        .ok_or_else(|| invalid(field, "expected an array of rows"))?;
    if rows.is_empty() {
        return Err(invalid(field, "empty"));
    }
    let mut out = Vec::new();
    let mut cols = None;
    for r in rows {
        let v = row(field, r, cols)?;
        cols = Some(v.len());
        out.extend(v);
    }
    let cols = cols.unwrap_or(0);
    if cols == 0 {
        return Err(invalid(field, "rows are empty"));
    }
    Ok((out, rows.len(), cols))
}

/// A `[rows][d][d]` array, flattened.
fn tensor3(obj: &Map<String, Value>, field: &str) -> Result<(Vec<f64>, usize, usize), TrplError> {
    let mats = get(obj, field)?
        .as_array()
        .ok_or_else(|| invalid(field, "expected an array of matrices"))?;
    if mats.is_empty() {
        return Err(invalid(field, "empty"));
    }
    let mut out = Vec::new();
    let mut d = None;
    for m in mats {
        let rows = m
            .as_array()
            .ok_or_else(|| invalid(field, "expected an array of matrices"))?;
        if let Some(d) = d
            && rows.len() != d
        {
            return Err(invalid(field, "matrices of different sizes"));
        }
        for r in rows {
            out.extend(row(field, r, Some(rows.len()))?);
        }
        d = Some(rows.len());
    }
    let d = d.unwrap_or(0);
    if d == 0 {
        return Err(invalid(field, "matrices are empty"));
    }
    Ok((out, mats.len(), d))
}

fn same_shape(field: &str, got: (usize, usize), want: (usize, usize)) -> Result<(), TrplError> {
    if got == want {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!(
                "shape [{}, {}], expected [{}, {}]",
                got.0, got.1, want.0, want.1
            ),
        ))
    }
}

fn rows_json(values: &[f64], cols: usize) -> Value {
    Value::Array(values.chunks(cols).map(|r| json!(r)).collect())
}

fn mats_json(values: &[f64], d: usize) -> Value {
    Value::Array(values.chunks(d * d).map(|m| rows_json(m, d)).collect())
}

fn try_case(case: &Value) -> Result<Value, TrplError> {
    let obj = case
        .as_object()
        .ok_or_else(|| invalid("case", "expected an object"))?;
    let kind: ProjectionKind =
        serde_json::from_value(get(obj, "projection")?.clone()).map_err(|_| {
            invalid(
                "projection",
                "expected one of \"kl\", \"w2\", \"w2_prec\", \"frob\"",
            )
        })?;
    let cfg = ProjectionConfig::new(kind, number(obj, "eps_mean")?, number(obj, "eps_cov")?);
    cfg.validate()?;
    let cov = get(obj, "cov")?
        .as_str()
        .ok_or_else(|| invalid("cov", "expected \"diag\" or \"full\""))?;
    let (mean, n, d) = matrix(obj, "mean")?;
    let (old_mean, on, od) = matrix(obj, "old_mean")?;
    same_shape("old_mean", (on, od), (n, d))?;
    let (g_mean, gn, gd) = matrix(obj, "dloss_dproj_mean")?;
    same_shape("dloss_dproj_mean", (gn, gd), (n, d))?;
    match cov {
        "diag" => {
            // Row counts (n or 1) are checked by the projection itself.
            let (std, _, sd) = matrix(obj, "std")?;
            let (old_std, _, osd) = matrix(obj, "old_std")?;
            if sd != d {
                return Err(invalid("std", format!("{sd} columns, expected {d}")));
            }
            if osd != d {
                return Err(invalid("old_std", format!("{osd} columns, expected {d}")));
            }
            let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std)?;
            let (g_var, vn, vd) = matrix(obj, "dloss_dproj_var")?;
            same_shape("dloss_dproj_var", (vn, vd), (p.cov_rows(), d))?;
            // ∂L/∂σ̃ = 2 σ̃ ∂L/∂σ̃².
            let g_std: Vec<f64> = g_var
                .iter()
                .zip(p.proj_std())
                .map(|(g, s)| 2.0 * s * g)
                .collect();
            let before = divergence_parts_diag(kind, d, &mean, &std, &old_mean, &old_std)?;
            let after =
                divergence_parts_diag(kind, d, p.proj_mean(), p.proj_std(), &old_mean, &old_std)?;
            Ok(json!({
                "proj_mean": rows_json(p.proj_mean(), d),
                "proj_std": rows_json(p.proj_std(), d),
                "dloss_dmean": rows_json(&p.backward_mean(&g_mean)?, d),
                "dloss_dstd": rows_json(&p.backward_std(&g_std)?, d),
                "mean_part_before": before.mean,
                "cov_part_before": before.cov,
                "mean_part_after": after.mean,
                "cov_part_after": after.cov,
            }))
        }
        "full" => {
            let (chol, _, cd) = tensor3(obj, "chol")?;
            let (old_chol, _, ocd) = tensor3(obj, "old_chol")?;
            if cd != d {
                return Err(invalid(
                    "chol",
                    format!("{cd} × {cd} factors, expected {d} × {d}"),
                ));
            }
            if ocd != d {
                return Err(invalid(
                    "old_chol",
                    format!("{ocd} × {ocd} factors, expected {d} × {d}"),
                ));
            }
            let p = FullProjection::new(&cfg, d, &mean, &chol, &old_mean, &old_chol)?;
            let (g_cov, gcn, gcd) = tensor3(obj, "dloss_dproj_cov")?;
            if gcn != p.cov_rows() || gcd != d {
                return Err(invalid(
                    "dloss_dproj_cov",
                    format!(
                        "shape [{gcn}, {gcd}, {gcd}], expected [{}, {d}, {d}]",
                        p.cov_rows()
                    ),
                ));
            }
            let before = divergence_parts_full(kind, d, &mean, &chol, &old_mean, &old_chol)?;
            let after =
                divergence_parts_full(kind, d, p.proj_mean(), p.proj_chol(), &old_mean, &old_chol)?;
            Ok(json!({
                "proj_mean": rows_json(p.proj_mean(), d),
                "proj_chol": mats_json(p.proj_chol(), d),
                "dloss_dmean": rows_json(&p.backward_mean(&g_mean)?, d),
                "dloss_dchol": mats_json(&p.backward_cov(CovGrad::Cov(&g_cov))?, d),
                "mean_part_before": before.mean,
                "cov_part_before": before.cov,
                "mean_part_after": after.mean,
                "cov_part_after": after.cov,
            }))
        }
        _ => Err(invalid("cov", "expected \"diag\" or \"full\"")),
    }
}
