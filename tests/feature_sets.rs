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

/// Third-party units of one command, from `cargo <command> --unit-graph`: (package id,
/// target, mode) → the (features, profile) pairs it is compiled with. The profile's name
/// (`dev`, `test`) is left out: cargo shares a dependency's artifact between the two when
/// their settings agree.
pub type Units = BTreeMap<String, BTreeSet<String>>;

/// Parses the JSON of `cargo ... --unit-graph` (format version 1).
pub fn parse_unit_graph(json: &serde_json::Value) -> Result<Units, String> {
    let version = json["version"].as_u64();
    if version != Some(1) {
        return Err(format!("unit graph version {version:?}, expected 1"));
    }
    let list = json["units"].as_array().ok_or("no `units` array")?;
    let mut units = Units::new();
    for u in list {
        let id = u["pkg_id"].as_str().ok_or("a unit without `pkg_id`")?;
        if !id.starts_with("registry+") {
            continue;
        }
        let mut profile = u["profile"].clone();
        if let Some(p) = profile.as_object_mut() {
            p.remove("name");
        }
        let key = format!(
            "{} {} {}",
            id.rsplit('#').next().unwrap_or(id),
            u["target"]["name"].as_str().unwrap_or("?"),
            u["mode"].as_str().unwrap_or("?")
        );
        units
            .entry(key)
            .or_default()
            .insert(format!("features {} profile {profile}", u["features"]));
    }
    Ok(units)
}

/// One message per unit of `other` that `reference` also builds, but with other features
/// or other profile settings (so `other` would compile it a second time).
pub fn unit_differences(reference: &Units, other: &Units) -> Vec<String> {
    other
        .iter()
        .filter_map(|(key, variants)| {
            let theirs = reference.get(key)?;
            let new: Vec<&String> = variants.difference(theirs).collect();
            (!new.is_empty()).then(|| format!("{key}: {new:?}, the reference has {theirs:?}"))
        })
        .collect()
}
