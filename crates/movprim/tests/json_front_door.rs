//! Drives the `trajectory_json` example end to end: JSON on stdin, results on stdout,
//! compared with the library, and malformed cases answered by error objects that name
//! the offending field.

mod common;

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use movprim::{MpCommon, MpConfig, ProMpConfig};
use serde_json::{Value, json};

/// Agreement of the printed numbers with the library (JSON round-trips f64 exactly).
const EXACT_TOL: f64 = 1e-15;

/// The example binary of this profile. `cargo test --workspace` (and `cargo test -p
/// movprim`) already build it into `target/<profile>/examples/` next to this test's
/// `deps/`, with the feature selection of that run, so it is used as it is. Only when it is
/// missing (a run that selected this test target alone) or older than the crate's sources
/// is it built, once per test run, with `-p movprim` — the selection of such a run — so the
/// test never triggers a build of the dependencies under a different feature set.
fn example_binary() -> &'static PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let exe = std::env::current_exe().expect("test executable path");
        let profile_dir = exe
            .parent()
            .and_then(|deps| deps.parent())
            .expect("target/<profile>/deps/<test>");
        let bin = profile_dir
            .join("examples")
            .join(format!("trajectory_json{}", std::env::consts::EXE_SUFFIX));
        if !bin.exists() || older_than_sources(&bin) {
            let profile = profile_dir
                .file_name()
                .and_then(|p| p.to_str())
                .expect("profile name");
            let mut cmd = Command::new(env!("CARGO"));
            cmd.args([
                "build",
                "--quiet",
                "-p",
                "movprim",
                "--example",
                "trajectory_json",
            ]);
            if profile == "release" {
                cmd.arg("--release");
            }
            let status = cmd
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .status()
                .expect("cargo runs");
            assert!(status.success(), "building the example failed");
        }
        assert!(bin.exists(), "example binary at {}", bin.display());
        bin
    })
}

/// Whether any source of the example (the crate's `src/`, the example, the manifest) was
/// modified after `bin` was written.
fn older_than_sources(bin: &std::path::Path) -> bool {
    fn newest(path: &std::path::Path) -> Option<std::time::SystemTime> {
        let meta = std::fs::metadata(path).ok()?;
        if meta.is_dir() {
            std::fs::read_dir(path)
                .ok()?
                .filter_map(|e| newest(&e.ok()?.path()))
                .max()
        } else {
            meta.modified().ok()
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let built = std::fs::metadata(bin).and_then(|m| m.modified()).ok();
    let sources = [
        root.join("src"),
        root.join("examples").join("trajectory_json.rs"),
        root.join("Cargo.toml"),
    ]
    .iter()
    .filter_map(|p| newest(p))
    .max();
    match (built, sources) {
        (Some(b), Some(s)) => s > b,
        _ => true,
    }
}

/// Runs the example with `input` on stdin; returns success and stdout.
fn run_example(input: &str) -> (bool, String) {
    let mut child = Command::new(example_binary())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("example starts");
    child
        .stdin
        .take()
        .expect("stdin piped")
        .write_all(input.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("example finishes");
    (
        out.status.success(),
        String::from_utf8(out.stdout).expect("utf-8 output"),
    )
}

fn results(input: &Value) -> Vec<Value> {
    let (ok, stdout) = run_example(&input.to_string());
    assert!(ok, "example failed on {input}");
    let v: Value = serde_json::from_str(&stdout).expect("output is JSON");
    v.as_array().expect("output is an array").clone()
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("f64")],
        other => panic!("not a number array: {other}"),
    }
}

/// A ProMP batch of two rows (the second replanned from t = 0.5) matches the library, with
/// shapes [batch][time][dof]; DMP and ProDMP cases with all defaults evaluate too.
#[test]
fn evaluates_cases_like_the_library() {
    let config = ProMpConfig {
        common: MpCommon {
            num_dof: 3,
            basis_bandwidth_factor: 2.0,
            learn_tau: true,
            duration: 1.0,
            dt: 0.05,
            ..MpCommon::promp()
        },
    };
    let mp = MpConfig::Promp(config).build().expect("valid");
    let np = mp.num_params();
    let params: Vec<Vec<f64>> = (0..2)
        .map(|b| {
            (0..np)
                .map(|i| {
                    if i == 0 {
                        0.7
                    } else {
                        0.1 * (i as f64) - 0.3 * b as f64
                    }
                })
                .collect()
        })
        .collect();
    let init_pos = vec![vec![0.1, -0.2, 0.3], vec![0.0, 0.5, -0.5]];
    let input = json!([
        {
            "kind": "promp", "num_dof": 3, "basis_bandwidth_factor": 2.0, "learn_tau": true,
            "duration": 1.0, "dt": 0.05,
            "params": params, "init_time": [0.0, 0.5], "init_pos": init_pos
        },
        {"kind": "dmp", "params": [vec![0.5; 6]]},
        {"kind": "prodmp", "params": [vec![0.5; 6]], "init_vel": [[0.2]]}
    ]);
    let out = results(&input);
    assert_eq!(out.len(), 3);
    let r = &out[0];
    let times = r["times"].as_array().expect("times");
    assert_eq!(times.len(), 2);
    let mut worst: f64 = 0.0;
    for b in 0..2 {
        let init_time = [0.0, 0.5][b];
        let t = mp
            .trajectory(&params[b], init_time, &init_pos[b], &[0.0; 3])
            .expect("valid row");
        let rt = floats(&times[b]);
        assert_eq!(rt.len(), 20);
        assert!(
            (rt[0] - (init_time + 0.05)).abs() < 1e-12
                && (rt[19] - (init_time + 1.0)).abs() < 1e-12
        );
        let pos_rows = r["pos"][b].as_array().expect("pos rows");
        assert_eq!(pos_rows.len(), 20);
        assert_eq!(pos_rows[0].as_array().expect("dof row").len(), 3);
        worst = worst.max(common::max_abs_diff(&floats(&r["pos"][b]), &t.pos));
        worst = worst.max(common::max_abs_diff(&floats(&r["vel"][b]), &t.vel));
        worst = worst.max(common::max_abs_diff(&rt, &t.times));
    }
    assert!(
        worst < EXACT_TOL,
        "largest deviation from the library: {worst}"
    );
    for r in &out[1..] {
        assert!(r.get("error").is_none(), "unexpected error {r}");
        assert_eq!(
            floats(&r["pos"]).len(),
            100,
            "defaults: 1 DoF, 2 s at 0.02 s"
        );
    }
}

/// Malformed cases become error objects naming the field; the other cases still run.
#[test]
fn malformed_cases_name_the_field() {
    let ok = json!({"kind": "promp", "params": [vec![0.0; 5]]});
    let cases = [
        (
            json!({"kind": "promp", "num_basiss": 3, "params": [[0.0]]}),
            json!("num_basiss"),
        ),
        (
            json!({"kind": "promp", "alpha": 3, "params": [[0.0]]}),
            json!("alpha"),
        ),
        (
            json!({"kind": "promp", "num_basis": "five", "params": [[0.0]]}),
            json!("num_basis"),
        ),
        (json!({"kind": "spline", "params": [[0.0]]}), json!("kind")),
        (json!({"params": [[0.0]]}), json!("kind")),
        (json!({"kind": "promp"}), json!("params")),
        (
            json!({"kind": "promp", "params": [[0.0, 1.0]]}),
            json!("params"),
        ),
        (json!({"kind": "promp", "params": "x"}), json!("params")),
        (
            json!({"kind": "promp", "tau": -1.0, "params": [vec![0.0; 5]]}),
            json!("tau"),
        ),
        (
            json!({"kind": "promp", "num_basis": 0, "params": [[]]}),
            json!("num_basis"),
        ),
        (
            json!({"kind": "promp", "params": [vec![0.0; 5]], "init_pos": [[0.0], [1.0]]}),
            json!("init_pos"),
        ),
        (
            json!({"kind": "promp", "params": [vec![0.0; 5]], "init_time": [0.0, 1.0]}),
            json!("init_time"),
        ),
        (
            json!({"kind": "dmp", "delay": 0.5, "params": [vec![0.0; 6]], "init_vel": [[1.0]]}),
            json!("init_vel"),
        ),
        (json!(42), Value::Null),
    ];
    let mut input: Vec<Value> = cases.iter().map(|(c, _)| c.clone()).collect();
    input.push(ok);
    let out = results(&Value::Array(input));
    assert_eq!(out.len(), cases.len() + 1);
    for ((case, field), r) in cases.iter().zip(&out) {
        let err = r
            .get("error")
            .unwrap_or_else(|| panic!("no error for {case}: {r}"));
        assert_eq!(&err["field"], field, "case {case}: {err}");
        assert!(err["message"].as_str().is_some_and(|m| !m.is_empty()));
    }
    assert!(
        out.last().expect("last").get("pos").is_some(),
        "the valid case still runs"
    );
    // Input that is not an array of cases fails the whole run.
    assert!(!run_example("{\"kind\": \"promp\"}").0);
    assert!(!run_example("not json").0);
}

/// Random finite f64 bit patterns: both signs, subnormals, and normal numbers with binary
/// exponents in ±`max_exp` (so that trajectories stay finite), full random mantissas.
fn random_bits_f64(seed: &mut u64, max_exp: i64) -> f64 {
    let mut next = || {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        *seed >> 11
    };
    let mantissa = next() & ((1 << 52) - 1);
    let sign = (next() & 1) << 63;
    let exp = if next() % 8 == 0 {
        0 // subnormal (or zero)
    } else {
        (1023 - max_exp + (next() as i64 % (2 * max_exp + 1))) as u64
    };
    f64::from_bits(sign | (exp << 52) | mantissa)
}

/// The front door reads every printed f64 back exactly (serde_json's `float_roundtrip`):
/// parameters and initial positions given as the shortest decimal text of random bit
/// patterns (subnormals and extremes included) give trajectories bit-identical to the
/// library's on the original values, and the printed results read back bit-identical too.
#[test]
fn printed_f64_read_back_bit_identical() {
    let config = ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            duration: 1.0,
            dt: 0.1,
            ..MpCommon::promp()
        },
    };
    let mp = MpConfig::Promp(config).build().expect("valid");
    let np = mp.num_params();
    let mut seed = 23;
    let rows = 8;
    let params: Vec<Vec<f64>> = (0..rows)
        .map(|_| (0..np).map(|_| random_bits_f64(&mut seed, 600)).collect())
        .collect();
    let init_pos: Vec<Vec<f64>> = (0..rows)
        .map(|_| (0..2).map(|_| random_bits_f64(&mut seed, 600)).collect())
        .collect();
    // The decimal text as Rust prints it (`{:?}`: shortest round-trip), not serde's writer.
    let text = |rows: &[Vec<f64>]| {
        let r: Vec<String> = rows
            .iter()
            .map(|r| {
                let v: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
                format!("[{}]", v.join(","))
            })
            .collect();
        format!("[{}]", r.join(","))
    };
    let input = format!(
        r#"[{{"kind": "promp", "num_dof": 2, "duration": 1.0, "dt": 0.1, "params": {}, "init_pos": {}}}]"#,
        text(&params),
        text(&init_pos)
    );
    let (ok, stdout) = run_example(&input);
    assert!(ok, "example failed");
    let out: Value = serde_json::from_str(&stdout).expect("output is JSON");
    let r = &out[0];
    assert!(r.get("error").is_none(), "unexpected error {r}");
    let mut checked = 0;
    for b in 0..rows {
        let t = mp
            .trajectory(&params[b], 0.0, &init_pos[b], &[0.0; 2])
            .expect("valid row");
        for (got, want) in [(&r["pos"][b], &t.pos), (&r["vel"][b], &t.vel)] {
            let got = floats(got);
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(want.iter()) {
                assert!(w.is_finite());
                assert_eq!(g.to_bits(), w.to_bits(), "row {b}: {g:e} vs {w:e}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, rows * 2 * 10 * 2);
}
