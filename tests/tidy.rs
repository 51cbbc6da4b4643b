//! Repository-wide checks that no placeholder or disabled test slips in.

use bbrl_tests::workspace_root;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_ignored_tests_or_placeholders() {
    let root = workspace_root();
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "tests"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(
        files.len() > 5,
        "found only {} Rust files under {}",
        files.len(),
        root.display()
    );
    // Spelled in pieces so that this file does not match itself.
    let banned = [
        format!("#[{}", "ignore"),
        format!("{}!(", "todo"),
        format!("{}!(", "unimplemented"),
    ];
    let mut hits = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        for (line_no, line) in text.lines().enumerate() {
            for pattern in &banned {
                if line.contains(pattern.as_str()) {
                    hits.push(format!(
                        "{}:{}: {}",
                        file.display(),
                        line_no + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(
        hits.is_empty(),
        "placeholders or ignored tests:\n{}",
        hits.join("\n")
    );
}

/// The source files of each library crate import each other in no circle (see
/// `bbrl_tests::modgraph` for what counts as an import).
#[test]
fn no_source_files_import_each_other() {
    let root = workspace_root();
    let mut found = Vec::new();
    let mut crates = 0;
    for entry in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        for main in ["src/lib.rs", "src/main.rs"] {
            let file = entry.path().join(main);
            if !file.is_file() {
                continue;
            }
            crates += 1;
            let edges = bbrl_tests::modgraph::file_edges(&file, &root).unwrap();
            for circle in bbrl_tests::modgraph::circles(&edges) {
                let inside: Vec<String> = edges
                    .iter()
                    .filter(|(a, b)| circle.contains(a) && circle.contains(b))
                    .map(|(a, b)| format!("  {a} -> {b}"))
                    .collect();
                found.push(format!("{}\n{}", circle.join(" <-> "), inside.join("\n")));
            }
        }
    }
    assert!(crates >= 5, "found {crates} crate roots");
    assert!(
        found.is_empty(),
        "files importing each other:\n{}",
        found.join("\n")
    );
}

/// Writes a small crate to a temporary folder and returns its lib.rs.
fn scratch_crate(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("modgraph-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (path, text) in files {
        let p = dir.join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    dir.join("lib.rs")
}

#[test]
fn a_circle_through_a_reexport_is_found_and_a_facade_is_not_one() {
    // env.rs names blackbox's type through lib.rs's re-export, blackbox.rs names env's
    // function by path: a circle. lib.rs only re-exports: no edge back to it.
    let lib = scratch_crate(
        "circle",
        &[
            (
                "lib.rs",
                "mod env; pub mod blackbox; mod leaf; pub use blackbox::Config; pub use env::step;",
            ),
            ("env.rs", "use crate::Config; pub fn step(_: &Config) {}"),
            (
                "blackbox.rs",
                "pub struct Config; pub fn run() { crate::env::step(&Config); crate::leaf::f(); }",
            ),
            (
                "leaf.rs",
                "pub fn f() {} #[cfg(test)] mod tests { use super::*; }",
            ),
        ],
    );
    let base = lib.parent().unwrap().to_path_buf();
    let edges = bbrl_tests::modgraph::file_edges(&lib, &base).unwrap();
    let has = |a: &str, b: &str| edges.contains(&(a.to_string(), b.to_string()));
    assert!(has("env.rs", "blackbox.rs"), "{edges:?}");
    assert!(has("blackbox.rs", "env.rs"), "{edges:?}");
    assert!(has("blackbox.rs", "leaf.rs"), "{edges:?}");
    assert!(!edges.iter().any(|(_, b)| b == "lib.rs"), "{edges:?}");
    let circles = bbrl_tests::modgraph::circles(&edges);
    assert_eq!(
        circles,
        vec![vec!["blackbox.rs".to_string(), "env.rs".to_string()]]
    );
}

#[test]
fn a_circle_through_super_and_a_child_module_is_found() {
    // mod.rs calls its child by name, the child reaches back with `super::`.
    let lib = scratch_crate(
        "super",
        &[
            ("lib.rs", "pub mod tasks;"),
            (
                "tasks/mod.rs",
                "mod data; pub struct State; pub fn go() { data::spec(); }",
            ),
            (
                "tasks/data.rs",
                "pub fn spec() -> super::State { super::State }",
            ),
        ],
    );
    let base = lib.parent().unwrap().to_path_buf();
    let edges = bbrl_tests::modgraph::file_edges(&lib, &base).unwrap();
    let circles = bbrl_tests::modgraph::circles(&edges);
    assert_eq!(
        circles,
        vec![vec![
            "tasks/data.rs".to_string(),
            "tasks/mod.rs".to_string()
        ]],
        "{edges:?}"
    );
}
