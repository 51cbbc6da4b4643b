//! Finding the project checkout that `cargo xtask` runs in.
//!
//! The root is the workspace that contains the current directory, not the folder the
//! xtask binary was compiled from (`CARGO_MANIFEST_DIR`): two checkouts that share one
//! target dir share one xtask binary, and a root baked in at compile time would make
//! `cargo xtask test` in the second checkout test the first one.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

/// Why no project root was found.
#[derive(Debug)]
pub enum RootError {
    /// The current directory could not be read.
    CurrentDir(io::Error),
    /// No folder from `start` up to the filesystem root holds a `Cargo.toml` with a
    /// `[workspace]` table next to an `xtask/` folder.
    NotFound {
        /// Where the search started.
        start: PathBuf,
    },
    /// A `Cargo.toml` on the way up could not be read.
    Read {
        /// The manifest.
        path: PathBuf,
        /// The read error.
        source: io::Error,
    },
}

impl fmt::Display for RootError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RootError::CurrentDir(err) => write!(f, "cannot read the current directory: {err}"),
            RootError::NotFound { start } => write!(
                f,
                "`cargo xtask` must run inside the project checkout: neither {} nor any \
                 folder above it holds a Cargo.toml with a [workspace] table next to an \
                 xtask/ folder",
                start.display()
            ),
            RootError::Read { path, source } => {
                write!(f, "cannot read {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for RootError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RootError::CurrentDir(err) | RootError::Read { source: err, .. } => Some(err),
            RootError::NotFound { .. } => None,
        }
    }
}

/// The project root for the current directory (see [`find_root`]).
pub fn project_root() -> Result<PathBuf, RootError> {
    let cwd = std::env::current_dir().map_err(RootError::CurrentDir)?;
    find_root(&cwd)
}

/// The nearest folder at or above `start` whose `Cargo.toml` has a `[workspace]` table
/// and which holds an `xtask/` folder with its own `Cargo.toml`.
///
/// Member manifests (which have no `[workspace]` table) are passed over, so the search
/// works from any folder of the checkout, including nested packages such as
/// `tests/downstream/*`.
pub fn find_root(start: &Path) -> Result<PathBuf, RootError> {
    for dir in start.ancestors() {
        let manifest = dir.join("Cargo.toml");
        if !manifest.is_file() {
            continue;
        }
        let text = std::fs::read_to_string(&manifest).map_err(|source| RootError::Read {
            path: manifest.clone(),
            source,
        })?;
        if has_workspace_table(&text) && dir.join("xtask/Cargo.toml").is_file() {
            return Ok(dir.to_path_buf());
        }
    }
    Err(RootError::NotFound {
        start: start.to_path_buf(),
    })
}

/// Whether a manifest declares the `[workspace]` table (a line `[workspace]`, possibly
/// followed by a comment; `[workspace.package]` and the like alone do not count).
fn has_workspace_table(manifest: &str) -> bool {
    manifest.lines().any(|line| {
        let line = line.split('#').next().unwrap_or("").trim();
        line == "[workspace]"
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> TempDir {
            let dir = std::env::temp_dir().join(format!(
                "xtask-root-{name}-{}-{:?}",
                std::process::id(),
                std::thread::current().id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn write(path: &Path, text: &str) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }

    /// A checkout: the workspace manifest, xtask, one crate, one nested package that is
    /// a member but has a manifest of its own.
    fn checkout(root: &Path) {
        write(
            &root.join("Cargo.toml"),
            "[workspace]  # the project\nmembers = [\"crates/*\", \"xtask\"]\n\n\
             [workspace.package]\nversion = \"0.1.0\"\n",
        );
        write(
            &root.join("xtask/Cargo.toml"),
            "[package]\nname = \"xtask\"\n",
        );
        write(
            &root.join("crates/a/Cargo.toml"),
            "[package]\nname = \"a\"\n",
        );
        write(
            &root.join("tests/downstream/user/Cargo.toml"),
            "[package]\nname = \"user\"\n[workspace.lints]\n",
        );
        std::fs::create_dir_all(root.join("crates/a/src/deep")).unwrap();
    }

    #[test]
    fn finds_the_root_from_the_root_and_from_sub_folders() {
        let tmp = TempDir::new("sub");
        let root = tmp.0.join("checkout");
        checkout(&root);
        for start in [
            root.clone(),
            root.join("xtask"),
            root.join("crates/a"),
            root.join("crates/a/src/deep"),
            root.join("tests/downstream/user"),
        ] {
            assert_eq!(find_root(&start).unwrap(), root, "from {}", start.display());
        }
    }

    #[test]
    fn two_checkouts_each_find_their_own_root() {
        let tmp = TempDir::new("two");
        let (a, b) = (tmp.0.join("a"), tmp.0.join("b"));
        checkout(&a);
        checkout(&b);
        assert_eq!(find_root(&a.join("crates/a")).unwrap(), a);
        assert_eq!(find_root(&b.join("crates/a")).unwrap(), b);
    }

    #[test]
    fn a_workspace_without_xtask_is_not_the_project() {
        let tmp = TempDir::new("noxtask");
        let outer = tmp.0.join("outer");
        checkout(&outer);
        // Another workspace inside the checkout, without an xtask folder: passed over.
        let inner = outer.join("vendor/other");
        write(&inner.join("Cargo.toml"), "[workspace]\nmembers = []\n");
        assert_eq!(find_root(&inner).unwrap(), outer);
    }

    #[test]
    fn outside_any_workspace_is_a_typed_error() {
        let tmp = TempDir::new("outside");
        let lone = tmp.0.join("lone/pkg");
        // A package manifest and an xtask folder, but no [workspace] table.
        write(&lone.join("Cargo.toml"), "[package]\nname = \"lone\"\n");
        write(
            &lone.join("xtask/Cargo.toml"),
            "[package]\nname = \"xtask\"\n",
        );
        match find_root(&lone) {
            Err(RootError::NotFound { start }) => assert_eq!(start, lone),
            other => panic!("expected NotFound, got {other:?}"),
        }
        let message = find_root(&lone).unwrap_err().to_string();
        assert!(
            message.contains("must run inside the project checkout"),
            "{message}"
        );
    }

    #[test]
    fn only_the_workspace_table_counts() {
        assert!(has_workspace_table("[workspace]\nmembers = []"));
        assert!(has_workspace_table("  [workspace] # root\n"));
        assert!(!has_workspace_table("[workspace.package]\nversion = \"1\""));
        assert!(!has_workspace_table("# [workspace]\n[package]"));
    }
}
