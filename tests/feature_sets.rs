//! Feature sets of the third-party packages, as `cargo tree -e features` resolves them.
//!
//! Cargo compiles a dependency once per feature set (and profile). When two commands
//! resolve different features for a package, the second command compiles that package
//! again, and everything above it: a different `num-traits` feature set alone rebuilds
//! ndarray and burn. The workspace-hack package (`crates/workspace-hack`, kept by `cargo
//! hakari generate`) turns on the union for every member, so every package selection
//! resolves the same features; `tests/one_build.rs` checks that on the real graph.

use std::collections::{BTreeMap, BTreeSet};

/// Package (`name vX.Y.Z`) → the feature sets it is built with under one selection
/// (two sets when it is built for the host and the target with different features).
pub type FeatureSets = BTreeMap<String, BTreeSet<String>>;

/// Parses the output of `cargo tree --prefix none -e features -f "{p} [{f}]"`.
///
/// Workspace members (printed with their path) are left out: their own features are
/// chosen by the command line, and cargo builds them per selection anyway.
pub fn parse_tree(text: &str) -> FeatureSets {
    let mut sets = FeatureSets::new();
    for line in text.lines() {
        let line = line.trim().trim_end_matches(" (*)");
        let Some((package, features)) = line.rsplit_once(" [") else {
            continue;
        };
        let Some(features) = features.strip_suffix(']') else {
            continue;
        };
        let package = package.trim_end_matches(" (proc-macro)");
        if package.contains(" (") {
            continue;
        }
        let mut names: Vec<&str> = features.split(',').filter(|f| !f.is_empty()).collect();
        names.sort_unstable();
        sets.entry(package.to_string())
            .or_default()
            .insert(names.join(","));
    }
    sets
}

/// One message per package that both selections build, with different feature sets.
pub fn feature_differences(reference: &FeatureSets, other: &FeatureSets) -> Vec<String> {
    reference
        .iter()
        .filter_map(|(package, features)| {
            let theirs = other.get(package)?;
            (theirs != features)
                .then(|| format!("{package}: [{}] against [{}]", join(features), join(theirs)))
        })
        .collect()
}

fn join(sets: &BTreeSet<String>) -> String {
    sets.iter().cloned().collect::<Vec<_>>().join("] [")
}
