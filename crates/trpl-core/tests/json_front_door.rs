//! The JSON front door (`examples/project_json.rs` over `trpl_core::json`), end to end.

mod common;

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use common::*;
use serde_json::{Value, json};
use trpl_core::{DiagProjection, ProjectionKind};

/// Central-difference step and tolerance for gradients through the front door (the JSON
/// round trip of f64 values is exact, so the library's FD accuracy carries over).
const FD_STEP: f64 = 1e-5;
const FD_TOL: f64 = 1e-6;

fn rows(v: &[f64], d: usize) -> Value {
    Value::Array(v.chunks(d).map(|r| json!(r)).collect())
}

fn mats(v: &[f64], d: usize) -> Value {
    Value::Array(v.chunks(d * d).map(|m| rows(m, d)).collect())
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(x) => vec![x.as_f64().expect("f64")],
        other => panic!("not numeric: {other}"),
    }
}

struct Case {
    kind: ProjectionKind,
    full: bool,
    d: usize,
    mean: Vec<f64>,
    cov: Vec<f64>,
    old_mean: Vec<f64>,
    old_cov: Vec<f64>,
    g_mean: Vec<f64>,
    g_cov: Vec<f64>,
}

impl Case {
    fn random(kind: ProjectionKind, full: bool, seed: u64) -> Self {
        let (n, d) = (2, 3);
        let mut r = rng(seed);
        let old_mean = vectors(&mut r, n, d, 1.0);
        let mean = axpy(&old_mean, 1.0, &vectors(&mut r, n, d, 0.3));
        let (cov, old_cov, g_cov) = if full {
            let old = chols(&mut r, n, d);
            (
                perturb_chols(&mut r, &old, d, 0.3),
                old,
                vectors(&mut r, n, d * d, 1.0),
            )
        } else {
            let old = stds(&mut r, n, d, 0.5, 1.5);
            (
                perturb_stds(&mut r, &old, 0.4),
                old,
                vectors(&mut r, n, d, 1.0),
            )
        };
        Self {
            kind,
            full,
            d,
            mean,
            cov,
            old_mean,
            old_cov,
            g_mean: vectors(&mut r, n, d, 1.0),
            g_cov,
        }
    }

    fn to_json(&self) -> Value {
        let d = self.d;
        let mut v = json!({
            "projection": self.kind.name(),
            "cov": if self.full { "full" } else { "diag" },
            "eps_mean": 0.01,
            "eps_cov": 0.002,
            "mean": rows(&self.mean, d),
            "old_mean": rows(&self.old_mean, d),
            "dloss_dproj_mean": rows(&self.g_mean, d),
        });
        let o = v.as_object_mut().expect("object");
        if self.full {
            o.insert("chol".into(), mats(&self.cov, d));
            o.insert("old_chol".into(), mats(&self.old_cov, d));
            o.insert("dloss_dproj_cov".into(), mats(&self.g_cov, d));
        } else {
            o.insert("std".into(), rows(&self.cov, d));
            o.insert("old_std".into(), rows(&self.old_cov, d));
            o.insert("dloss_dproj_var".into(), rows(&self.g_cov, d));
        }
        v
    }

    /// The scalar loss the front door differentiates, evaluated through the front door.
    fn loss(&self) -> f64 {
        let out = trpl_core::json::run_case(&self.to_json());
        let pm = flat(&out["proj_mean"]);
        let d = self.d;
        let cov_term = if self.full {
            dot(&self.g_cov, &grams(&flat(&out["proj_chol"]), d))
        } else {
            let ps = flat(&out["proj_std"]);
            let var: Vec<f64> = ps.iter().map(|s| s * s).collect();
            dot(&self.g_cov, &var)
        };
        dot(&self.g_mean, &pm) + cov_term
    }
}

#[test]
fn results_match_the_library_and_finite_differences() {
    let mut worst: f64 = 0.0;
    for (k, kind) in ProjectionKind::ALL.into_iter().enumerate() {
        for full in [false, true] {
            let case = Case::random(kind, full, 10 + k as u64);
            let out = trpl_core::json::run_case(&case.to_json());
            assert!(out.get("error").is_none(), "{kind:?} full={full}: {out}");
            let d = case.d;
            if !full {
                let p = DiagProjection::new(
                    &trpl_core::ProjectionConfig::new(kind, 0.01, 0.002),
                    d,
                    &case.mean,
                    &case.cov,
                    &case.old_mean,
                    &case.old_cov,
                )
                .expect("valid");
                assert_eq!(flat(&out["proj_mean"]), p.proj_mean());
                assert_eq!(flat(&out["proj_std"]), p.proj_std());
            }
            for (before, after, eps) in [
                ("mean_part_before", "mean_part_after", 0.01),
                ("cov_part_before", "cov_part_after", 0.002),
            ] {
                for (b, a) in flat(&out[before]).into_iter().zip(flat(&out[after])) {
                    assert!(
                        b > eps,
                        "{kind:?}: the case should be active ({before} = {b})"
                    );
                    assert!(
                        (a / eps - 1.0).abs() < 1e-8,
                        "{kind:?} full={full}: {after} = {a} vs {eps}"
                    );
                }
            }
            // Gradients against central differences of the same loss through the front door.
            let g_mean = flat(&out["dloss_dmean"]);
            let g_cov = flat(&out[if full { "dloss_dchol" } else { "dloss_dstd" }]);
            let mut r = rng(99);
            let v = vectors(&mut r, 2, d, 1.0);
            let shifted = |h: f64| {
                let mut c = Case::random(kind, full, 10 + k as u64);
                c.mean = axpy(&c.mean, h, &v);
                c.loss()
            };
            let fd = (shifted(FD_STEP) - shifted(-FD_STEP)) / (2.0 * FD_STEP);
            worst = worst.max(rel_err(dot(&g_mean, &v), fd, 1e-3));
            let w = if full {
                lower_direction(&mut r, 2, d)
            } else {
                vectors(&mut r, 2, d, 0.5)
            };
            let shifted = |h: f64| {
                let mut c = Case::random(kind, full, 10 + k as u64);
                c.cov = axpy(&c.cov, h, &w);
                c.loss()
            };
            let fd = (shifted(FD_STEP) - shifted(-FD_STEP)) / (2.0 * FD_STEP);
            let e = rel_err(dot(&g_cov, &w), fd, 1e-3);
            assert!(
                e < FD_TOL,
                "{kind:?} full={full}: cov gradient {} vs fd {fd} (rel {e:e})",
                dot(&g_cov, &w)
            );
            worst = worst.max(e);
        }
    }
    assert!(worst < FD_TOL, "largest relative FD error {worst:e}");
}

#[test]
fn malformed_cases_name_the_field_and_the_others_still_run() {
    let good = Case::random(ProjectionKind::Kl, false, 1).to_json();
    let mut missing = good.clone();
    missing.as_object_mut().expect("object").remove("eps_cov");
    let mut ragged = good.clone();
    ragged["mean"] = json!([[0.1, 0.2, 0.3], [0.1, 0.2]]);
    let mut bad_kind = good.clone();
    bad_kind["projection"] = json!("hellinger");
    let mut negative = good.clone();
    negative["std"][1][2] = json!(-1.0);
    let mut full_bad = Case::random(ProjectionKind::W2, true, 2).to_json();
    full_bad["old_chol"][0][0][1] = json!(0.5);
    let input = Value::Array(vec![
        good.clone(),
        missing,
        ragged,
        bad_kind,
        negative,
        full_bad,
        good,
    ]);
    let out: Value =
        serde_json::from_str(&trpl_core::json::run(&input.to_string()).expect("array"))
            .expect("json");
    let out = out.as_array().expect("array");
    assert_eq!(out.len(), 7);
    let fields: Vec<Option<&str>> = out
        .iter()
        .map(|r| r.get("field").and_then(Value::as_str))
        .collect();
    assert_eq!(
        fields,
        [
            None,
            Some("eps_cov"),
            Some("mean"),
            Some("projection"),
            Some("std"),
            Some("old_chol"),
            None
        ]
    );
    assert!(
        out[4]["error"]
            .as_str()
            .expect("message")
            .contains("state 1, component 2")
    );
    assert_eq!(out[0], out[6]);
    assert!(trpl_core::json::run("{\"not\": \"an array\"}").is_err());
}

/// The compiled example, next to this test binary (`target/<profile>/examples/`); built
/// through cargo when missing (e.g. when only this test target was compiled).
fn example_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let dir = exe
        .parent()
        .and_then(|p| p.parent())
        .expect("target/<profile>");
    let bin = dir
        .join("examples")
        .join(format!("project_json{}", std::env::consts::EXE_SUFFIX));
    if !bin.exists() {
        let status = Command::new(env!("CARGO"))
            .args(["build", "-p", "trpl-core", "--example", "project_json"])
            .status()
            .expect("run cargo");
        assert!(status.success(), "building the example failed");
    }
    bin
}

#[test]
fn the_example_binary_runs_end_to_end() {
    let cases = Value::Array(vec![
        Case::random(ProjectionKind::Kl, false, 3).to_json(),
        Case::random(ProjectionKind::Frobenius, true, 4).to_json(),
        json!({"projection": "kl"}),
    ])
    .to_string();
    let mut child = Command::new(example_binary())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the example");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(cases.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("example output");
    assert!(out.status.success(), "exit status {:?}", out.status);
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    assert_eq!(
        stdout.trim_end(),
        trpl_core::json::run(&cases).expect("array")
    );
    let parsed: Value = serde_json::from_str(&stdout).expect("json");
    assert_eq!(parsed.as_array().expect("array").len(), 3);
    assert_eq!(parsed[2]["field"], "eps_mean");
}
