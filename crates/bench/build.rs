//! 1. Gives this crate's doc tests (which rustdoc links in a temporary folder, out of reach
//!    of the workspace's relative rpath) an absolute rpath to the MuJoCo library placed by
//!    `cargo xtask setup`.
//! 2. Records the commit the `bbrl` binary is built from, and whether the sources differed
//!    from it (`BBRL_BUILD_COMMIT`, `BBRL_BUILD_DIRTY`), so that a run's provenance names
//!    the code that actually ran, not whatever the checkout holds when the run starts.

use std::path::Path;
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Re-run when the commit moves or any compiled source changes (cargo compares the
    // modification times of every file below a listed folder).
    for p in [
        ".git/HEAD",
        ".git/refs/heads",
        ".git/packed-refs",
        "crates",
        "Cargo.toml",
        "Cargo.lock",
    ] {
        let path = root.join(p);
        if path.exists() {
            println!("cargo::rerun-if-changed={}", path.display());
        }
    }
    let commit = git(&root, &["rev-parse", "HEAD"]).unwrap_or_default();
    let dirty = match git(
        &root,
        &[
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
            "crates",
            "Cargo.toml",
            "Cargo.lock",
        ],
    ) {
        Some(s) if s.is_empty() => "false",
        Some(_) => "true",
        None => "",
    };
    println!("cargo::rustc-env=BBRL_BUILD_COMMIT={commit}");
    println!("cargo::rustc-env=BBRL_BUILD_DIRTY={dirty}");
}
