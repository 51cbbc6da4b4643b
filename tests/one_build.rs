//! One build serves every documented command: each package selection that docs/ tells a
//! user to build resolves the same features, for every third-party package, as the
//! workspace build of the binaries. Otherwise the second command compiles burn again
//! (docs/setup.md, "One build for every command").

use bbrl_tests::feature_sets::{FeatureSets, feature_differences, parse_tree};
use bbrl_tests::workspace_root;

/// `cargo tree` arguments for each documented command's package selection; `dev` edges
/// where the command builds tests, examples or benches.
const SELECTIONS: &[(&str, &[&str])] = &[
    (
        "cargo xtask test (cargo test --workspace)",
        &["--workspace", "-e", "normal,build,dev"],
    ),
    (
        "cargo build --release -p bbrl-bench --bin bbrl",
        &["-p", "bbrl-bench", "-e", "normal,build"],
    ),
    (
        "cargo run --release -p trpl-core --example project_json",
        &["-p", "trpl-core", "-e", "normal,build,dev"],
    ),
    (
        "cargo bench -p trpl-core --no-default-features",
        &[
            "-p",
            "trpl-core",
            "--no-default-features",
            "-e",
            "normal,build,dev",
        ],
    ),
    (
        "cargo run -p movprim --example trajectory_json",
        &["-p", "movprim", "-e", "normal,build,dev"],
    ),
    (
        "cargo run -p bbrl-envs --example rollout",
        &["-p", "bbrl-envs", "-e", "normal,build,dev"],
    ),
    (
        "cargo bench -p bbrl-algos --bench iteration",
        &["-p", "bbrl-algos", "-e", "normal,build,dev"],
    ),
];

fn tree(args: &[&str]) -> FeatureSets {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .arg("tree")
        .args(args)
        .args(["-e", "features", "--prefix", "none", "-f", "{p} [{f}]"])
        .arg("--offline")
        .current_dir(workspace_root())
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    parse_tree(&String::from_utf8_lossy(&out.stdout))
}

#[test]
fn every_documented_command_resolves_the_features_of_the_workspace_build() {
    // `cargo build --release`: the default members, without dev-dependencies.
    let reference = tree(&["-e", "normal,build"]);
    // The comparison is only as good as the parse: the heavy packages must be in it.
    for heavy in [
        "burn-ndarray",
        "matrixmultiply",
        "faer",
        "mujoco-rs",
        "num-traits",
    ] {
        assert!(
            reference
                .keys()
                .any(|p| p.starts_with(&format!("{heavy} v"))),
            "`{heavy}` is missing from the parsed workspace build ({} packages)",
            reference.len()
        );
    }
    let mut failures = Vec::new();
    for (command, args) in SELECTIONS {
        let other = tree(args);
        assert!(
            other.len() > 100,
            "{command}: only {} packages parsed",
            other.len()
        );
        let differences = feature_differences(&reference, &other);
        if !differences.is_empty() {
            failures.push(format!(
                "{command} resolves other features than `cargo build --release` for {} \
                 package(s), so it would compile them (and all above them) again:\n  {}",
                differences.len(),
                differences.join("\n  ")
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{}\nRun `cargo hakari generate` (see docs/setup.md) and commit crates/workspace-hack.",
        failures.join("\n")
    );
}

#[test]
fn a_package_built_with_other_features_is_reported() {
    let reference = parse_tree(
        "num-traits v0.2.19 [default,std,libm]\n\
         syn v2.0.1 [full] (*)\n\
         syn v2.0.1 [parsing]\n\
         bbrl-envs v0.1.0 (/w/crates/envs) [default]\n\
         only-here v1.0.0 []\n",
    );
    assert_eq!(reference["num-traits v0.2.19"].len(), 1);
    assert_eq!(
        reference["syn v2.0.1"].len(),
        2,
        "host and target sets are kept"
    );
    assert!(
        !reference.keys().any(|p| p.starts_with("bbrl-envs")),
        "workspace members are left out"
    );
    let same = parse_tree(
        "num-traits v0.2.19 [libm,default,std]\nsyn v2.0.1 [parsing]\nsyn v2.0.1 [full]\n",
    );
    assert!(feature_differences(&reference, &same).is_empty());
    let other = parse_tree(
        "num-traits v0.2.19 [std,libm]\nsyn v2.0.1 [parsing]\nsyn v2.0.1 [full]\n\
         bbrl-envs v0.1.0 (/w/crates/envs) []\n",
    );
    let differences = feature_differences(&reference, &other);
    assert_eq!(differences.len(), 1, "{differences:?}");
    assert!(
        differences[0].starts_with("num-traits v0.2.19: [default,libm,std] against [libm,std]"),
        "{}",
        differences[0]
    );
}
