//! One build serves every documented command: each package selection that docs/ tells a
//! user to build resolves the same features, for every third-party package, as the
//! workspace build of the binaries. Otherwise the second command compiles burn again
//! (docs/setup.md, "One build for every command").

use bbrl_tests::cargo_stdout;
use bbrl_tests::feature_sets::{
    FeatureSets, Units, feature_differences, parse_tree, parse_unit_graph, unit_differences,
};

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
    let format = ["-e", "features", "--prefix", "none", "-f", "{p} [{f}]"];
    let args: Vec<&str> = ["tree"]
        .iter()
        .chain(args)
        .chain(&format)
        .copied()
        .collect();
    parse_tree(&String::from_utf8_lossy(&cargo_stdout(&args, &[])))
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

/// The dev-profile commands of docs/ whose dependencies must come from the test build.
const DEV_COMMANDS: &[&[&str]] = &[
    &["build", "-p", "trpl-core", "--example", "project_json"],
    &[
        "build",
        "-p",
        "trpl-core",
        "--no-default-features",
        "--example",
        "bound_fuzz",
    ],
    &["build", "-p", "movprim", "--example", "trajectory_json"],
    &["build", "-p", "bbrl-envs", "--example", "rollout"],
    &["build", "--workspace", "--bins"],
];

/// `cargo <args> --unit-graph`: the units cargo would compile, without compiling. The
/// flag is unstable; `RUSTC_BOOTSTRAP=1` lets the stable cargo print it.
fn unit_graph(args: &[&str]) -> Units {
    let flags = ["--unit-graph", "-Z", "unstable-options"];
    let full: Vec<&str> = args.iter().chain(&flags).copied().collect();
    let stdout = cargo_stdout(&full, &[("RUSTC_BOOTSTRAP", "1")]);
    let json: serde_json::Value =
        serde_json::from_slice(&stdout).expect("--unit-graph prints JSON");
    parse_unit_graph(&json).unwrap_or_else(|e| panic!("cargo {args:?} --unit-graph: {e}"))
}

/// Features are not all: cargo also compiles a dependency again when its profile
/// settings differ, as the debug info of host-only crates did before the manifest set it
/// (docs/setup.md). After `cargo test --workspace` (CI's build), every documented dev
/// command must find each third-party unit it shares with that build already compiled.
#[test]
fn dev_commands_reuse_the_test_build() {
    let reference = unit_graph(&["test", "--workspace", "--no-run"]);
    assert!(
        reference.keys().any(|k| k.starts_with("burn-ndarray@")),
        "burn-ndarray is missing from the parsed unit graph ({} units)",
        reference.len()
    );
    let mut failures = Vec::new();
    for args in DEV_COMMANDS {
        let other = unit_graph(args);
        let differences = unit_differences(&reference, &other);
        if !differences.is_empty() {
            failures.push(format!(
                "cargo {} would compile {} third-party unit(s) again:\n  {}",
                args.join(" "),
                differences.len(),
                differences.join("\n  ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_unit_built_with_other_settings_is_reported() {
    let graph = |units: serde_json::Value| {
        parse_unit_graph(&serde_json::json!({"version": 1, "units": units})).unwrap()
    };
    let unit = |debuginfo: serde_json::Value, name: &str| {
        serde_json::json!({
            "pkg_id": "registry+https://github.com/rust-lang/crates.io-index#fnv@1.0.7",
            "target": {"name": "fnv"}, "mode": "build", "features": ["default", "std"],
            "profile": {"name": name, "opt_level": "3", "debuginfo": debuginfo},
        })
    };
    let member = serde_json::json!({
        "pkg_id": "path+file:///w/crates/envs#bbrl-envs@0.1.0",
        "target": {"name": "envs"}, "mode": "build", "features": [], "profile": {},
    });
    let reference = graph(serde_json::json!([
        unit("line-tables-only".into(), "test"),
        member
    ]));
    assert_eq!(
        reference.len(),
        1,
        "workspace members are left out: {reference:?}"
    );
    let same = graph(serde_json::json!([unit("line-tables-only".into(), "dev")]));
    assert!(
        unit_differences(&reference, &same).is_empty(),
        "the profile name does not count"
    );
    let other = graph(serde_json::json!([unit(0.into(), "dev")]));
    let differences = unit_differences(&reference, &other);
    assert_eq!(differences.len(), 1, "{differences:?}");
    assert!(
        differences[0].starts_with("fnv@1.0.7 fnv build"),
        "{}",
        differences[0]
    );
    assert!(
        parse_unit_graph(&serde_json::json!({"version": 2, "units": []})).is_err(),
        "an unknown format version is refused"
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
