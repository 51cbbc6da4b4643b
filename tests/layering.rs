//! The crates form layers (trpl-core, movprim < envs < algos < bench); this test reads the
//! real dependency graph from `cargo metadata` and fails on any upward or sideways edge.

use bbrl_tests::{LAYERS, cargo_stdout, layering_violations};
use serde_json::{Value, json};

fn metadata() -> Value {
    let stdout = cargo_stdout(
        &[
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ],
        &[],
    );
    serde_json::from_slice(&stdout).expect("cargo metadata prints JSON")
}

#[test]
fn workspace_respects_the_crate_layers() {
    let meta = metadata();
    let names: Vec<&str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| p["name"].as_str())
        .collect();
    for (crate_name, _) in LAYERS {
        assert!(
            names.contains(crate_name),
            "crate `{crate_name}` is missing from the workspace"
        );
    }
    let violations = layering_violations(&meta);
    assert!(
        violations.is_empty(),
        "layering violated:\n{}",
        violations.join("\n")
    );
}

#[test]
fn an_upward_dependency_is_reported_by_name() {
    let meta = json!({"packages": [
        {"name": "movprim", "dependencies": [{"name": "bbrl-envs", "kind": null}]},
        {"name": "trpl-core", "dependencies": [{"name": "movprim", "kind": "dev"}]},
        {"name": "bbrl-algos", "dependencies": [{"name": "bbrl-envs", "kind": null}, {"name": "trpl-core", "kind": null}]},
        {"name": "xtask", "dependencies": [{"name": "bbrl-envs", "kind": null}]},
        {"name": "bbrl-envs", "dependencies": [{"name": "bbrl-envs", "kind": "dev"}]},
    ]});
    let violations = layering_violations(&meta);
    assert_eq!(violations.len(), 3, "{violations:#?}");
    assert!(
        violations[0].contains("`movprim` (layer 0)")
            && violations[0].contains("`bbrl-envs` (layer 1)")
    );
    assert!(violations[1].contains("dev dependency on `movprim`"));
    assert!(violations[2].starts_with("xtask depends on `bbrl-envs`"));
}
