//! Shared helpers for the cross-crate tests in this folder.

use serde_json::Value;

pub mod feature_sets;
pub mod modgraph;
pub mod runs;

/// The layer of each library crate, by package name: a crate may depend only on crates
/// of a lower layer. The packages `bbrl-envs`, `bbrl-algos` and `bbrl-bench` hold the
/// libraries `envs`, `algos` and `bench`.
pub const LAYERS: &[(&str, u32)] = &[
    ("trpl-core", 0),
    ("movprim", 0),
    ("bbrl-envs", 1),
    ("bbrl-algos", 2),
    ("bbrl-bench", 3),
];

/// The workspace root (this package lives one folder below it).
pub fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lives one folder below the workspace root")
        .to_path_buf()
}

/// Runs `cargo <args>` in the workspace root with the extra environment `env`, and returns
/// its standard output; panics with cargo's standard error when it fails.
pub fn cargo_stdout(args: &[&str], env: &[(&str, &str)]) -> Vec<u8> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(workspace_root())
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn layer(name: &str) -> Option<u32> {
    LAYERS.iter().find(|(n, _)| *n == name).map(|(_, l)| *l)
}

/// Checks the layering rule on `cargo metadata --no-deps` output.
///
/// Every dependency (normal, build or dev) of a layered crate on another layered crate
/// must point to a strictly lower layer; `xtask` depends on no project crate. Returns one
/// message per violation.
pub fn layering_violations(metadata: &Value) -> Vec<String> {
    let mut violations = Vec::new();
    let packages = metadata["packages"].as_array().cloned().unwrap_or_default();
    for package in &packages {
        let name = package["name"].as_str().unwrap_or_default();
        let deps = package["dependencies"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        for dep in &deps {
            let dep_name = dep["name"].as_str().unwrap_or_default();
            let Some(dep_layer) = layer(dep_name) else {
                continue;
            };
            let kind = dep["kind"].as_str().unwrap_or("normal");
            if name == "xtask" {
                violations.push(format!(
                    "xtask depends on `{dep_name}` ({kind}); xtask must stay free of project crates \
                     so that it builds before MuJoCo is set up"
                ));
                continue;
            }
            let Some(own_layer) = layer(name) else {
                continue;
            };
            // A dev-dependency of a crate on itself only turns on its own test features
            // (`bbrl-algos` with `testing`); it is no edge between two crates.
            let on_itself = dep_name == name && kind == "dev";
            if dep_layer >= own_layer && !on_itself {
                violations.push(format!(
                    "`{name}` (layer {own_layer}) has a {kind} dependency on `{dep_name}` (layer \
                     {dep_layer}); a crate may depend only on crates below it: trpl-core and \
                     movprim (0) < bbrl-envs (1) < bbrl-algos (2) < bbrl-bench (3)"
                ));
            }
        }
    }
    violations
}
