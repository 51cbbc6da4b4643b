//! JSON front door for cross-checking against other implementations.
//!
//! ```text
//! cargo run --release -p movprim --example trajectory_json < cases.json
//! ```
//!
//! Input: a JSON array of cases. Each case is an object with the generator configuration
//! (`"kind": "promp" | "dmp" | "prodmp"` plus any fields of the matching config struct;
//! left-out fields take the crate's documented defaults) and the data of a batch:
//!
//! - `"params"`: `[[f64]]`, one row of `num_params` per trajectory (required);
//! - `"init_time"`: `[f64]`, one per row (default 0);
//! - `"init_pos"`, `"init_vel"`: `[[f64]]`, one row of `num_dof` per trajectory (default 0).
//!
//! Output: a JSON array with one result per case, in order:
//! `{"times": [[f64]], "pos": [[[f64]]], "vel": [[[f64]]]}` with shapes `[batch][time]` and
//! `[batch][time][dof]`, evaluated at dt, 2dt, …, duration after each row's `init_time`;
//! or `{"error": {"field": "<name>" | null, "message": "..."}}` for a malformed case, naming
//! the offending field. Fields that do not belong to the case's kind (e.g. `alpha` for a
//! ProMP) are errors, so a typo never silently falls back to a default.

use std::io::Read;
use std::process::ExitCode;

use movprim::{MovementPrimitive, MpConfig, MpError};
use serde_json::{Map, Value, json};

/// Fields of a case that are data, not configuration.
const DATA_FIELDS: [&str; 4] = ["params", "init_time", "init_pos", "init_vel"];

/// A malformed case: which field, and what is wrong with it.
struct CaseError {
    field: Option<String>,
    message: String,
}

impl CaseError {
    fn new(field: &str, message: impl Into<String>) -> Self {
        Self {
            field: Some(field.to_owned()),
            message: message.into(),
        }
    }

    fn from_mp(e: &MpError, context: &str) -> Self {
        Self {
            field: e.field().map(str::to_owned),
            message: format!("{context}{e}"),
        }
    }

    fn to_json(&self) -> Value {
        json!({"error": {"field": self.field, "message": self.message}})
    }
}

fn main() -> ExitCode {
    let mut input = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut input) {
        eprintln!("cannot read stdin: {e}");
        return ExitCode::FAILURE;
    }
    match run(&input) {
        Ok(out) => {
            println!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// Evaluates every case of `input`; only input that is not a JSON array is an error of the
/// whole run, a bad case becomes an error object in its slot.
fn run(input: &str) -> Result<String, String> {
    let value: Value =
        serde_json::from_str(input).map_err(|e| format!("input is not JSON: {e}"))?;
    let Value::Array(cases) = value else {
        return Err("input must be a JSON array of cases".to_owned());
    };
    let results: Vec<Value> = cases
        .iter()
        .map(|case| evaluate(case).unwrap_or_else(|e| e.to_json()))
        .collect();
    serde_json::to_string(&Value::Array(results)).map_err(|e| e.to_string())
}

fn evaluate(case: &Value) -> Result<Value, CaseError> {
    let Some(obj) = case.as_object() else {
        return Err(CaseError {
            field: None,
            message: "a case must be a JSON object".to_owned(),
        });
    };
    let (mut config, mut data) = (Map::new(), Map::new());
    for (k, v) in obj {
        if DATA_FIELDS.contains(&k.as_str()) {
            data.insert(k.clone(), v.clone());
        } else {
            config.insert(k.clone(), v.clone());
        }
    }
    let mp = parse_config(&config)?
        .build()
        .map_err(|e| CaseError::from_mp(&e, "invalid configuration: "))?;
    let (d, np) = (mp.num_dof(), mp.num_params());

    let params: Vec<Vec<f64>> = match data.get("params") {
        Some(v) => parse(v, "params")?,
        None => return Err(CaseError::new("params", "missing field `params`")),
    };
    let batch = params.len();
    let init_time: Vec<f64> = optional(&data, "init_time")?.unwrap_or_else(|| vec![0.0; batch]);
    let init_pos: Vec<Vec<f64>> =
        optional(&data, "init_pos")?.unwrap_or_else(|| vec![vec![0.0; d]; batch]);
    let init_vel: Vec<Vec<f64>> =
        optional(&data, "init_vel")?.unwrap_or_else(|| vec![vec![0.0; d]; batch]);
    check_rows("params", &params, batch, np)?;
    if init_time.len() != batch {
        return Err(CaseError::new(
            "init_time",
            format!(
                "expected {batch} entries (one per params row), got {}",
                init_time.len()
            ),
        ));
    }
    check_rows("init_pos", &init_pos, batch, d)?;
    check_rows("init_vel", &init_vel, batch, d)?;

    let (mut all_times, mut all_pos, mut all_vel) = (Vec::new(), Vec::new(), Vec::new());
    for b in 0..batch {
        let (times, pos, vel) =
            trajectory(&mp, &params[b], init_time[b], &init_pos[b], &init_vel[b])
                .map_err(|e| CaseError::from_mp(&e, &format!("row {b}: ")))?;
        all_times.push(times);
        all_pos.push(pos);
        all_vel.push(vel);
    }
    Ok(json!({"times": all_times, "pos": all_pos, "vel": all_vel}))
}

type Rows = Vec<Vec<f64>>;

/// One row: times after `init_time` and `[time][dof]` positions and velocities.
fn trajectory(
    mp: &MovementPrimitive,
    params: &[f64],
    init_time: f64,
    init_pos: &[f64],
    init_vel: &[f64],
) -> Result<(Vec<f64>, Rows, Rows), MpError> {
    let t = mp.trajectory(params, init_time, init_pos, init_vel)?;
    let d = t.num_dof;
    let rows = |flat: &[f64]| flat.chunks(d).map(<[f64]>::to_vec).collect::<Rows>();
    Ok((t.times.clone(), rows(&t.pos), rows(&t.vel)))
}

/// Parses the configuration so that an error names the field it comes from: the kind
/// alone first, then each field together with the kind, then everything.
fn parse_config(config: &Map<String, Value>) -> Result<MpConfig, CaseError> {
    let Some(kind) = config.get("kind") else {
        return Err(CaseError::new(
            "kind",
            "missing field `kind` (\"promp\", \"dmp\" or \"prodmp\")",
        ));
    };
    serde_json::from_value::<MpConfig>(json!({"kind": kind}))
        .map_err(|e| CaseError::new("kind", e.to_string()))?;
    for (k, v) in config {
        if k == "kind" {
            continue;
        }
        let mut single = Map::new();
        single.insert("kind".to_owned(), kind.clone());
        single.insert(k.clone(), v.clone());
        serde_json::from_value::<MpConfig>(Value::Object(single))
            .map_err(|e| CaseError::new(k, e.to_string()))?;
    }
    serde_json::from_value(Value::Object(config.clone())).map_err(|e| CaseError {
        field: None,
        message: e.to_string(),
    })
}

fn parse<T: serde::de::DeserializeOwned>(v: &Value, field: &str) -> Result<T, CaseError> {
    serde_json::from_value(v.clone()).map_err(|e| CaseError::new(field, e.to_string()))
}

fn optional<T: serde::de::DeserializeOwned>(
    data: &Map<String, Value>,
    field: &str,
) -> Result<Option<T>, CaseError> {
    data.get(field).map(|v| parse(v, field)).transpose()
}

fn check_rows(field: &str, rows: &[Vec<f64>], batch: usize, len: usize) -> Result<(), CaseError> {
    if rows.len() != batch {
        return Err(CaseError::new(
            field,
            format!(
                "expected {batch} rows (one per params row), got {}",
                rows.len()
            ),
        ));
    }
    if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != len) {
        return Err(CaseError::new(
            field,
            format!("row {i} has {} entries, expected {len}", r.len()),
        ));
    }
    Ok(())
}
